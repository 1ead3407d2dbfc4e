# The default cluster sample (make sample): a scaled-down version of the paper's (Sect. 3) that
# finishes in <= 3 hours on a 2-core machine -- two parent DM boxes of 200 and 100 Mpc/h (the
# paper halves the box size from 1600 down to 200 Mpc/h) at 48^3, the 8 most massive haloes of
# each by M200 (16 clusters: 4 RX and 4 PT by the Pi3 quartiles), 24^3 zoom lattices (paper:
# 74^3), adiabatic and radiative ISPH (the paper's two halves; add adiabatic_std or radiative_std
# for the standard-SPH comparison), analysis at z = 0.12 and 0 on a 64^3 spectrum grid, and the
# cool-core cluster of Sect. 5.2 (its radiative_std run and a 30^3 radiative run, Figs. 13-16).
# Measured cost and per-stage table: docs/BENCHMARKS.md ("The cluster sample").
sample:
  name: default
  out_dir: out/sample_default
  isph: build/isph
  threads_per_job: 1          # 2 jobs at once on 2 cores beat 1 job with 2 threads (small zooms)
cosmology: {omega_m: 0.3, omega_lambda: 0.7, omega_b: 0.0486, hubble: 0.7, sigma8: 0.9, n_s: 1.0}
z_start: 49.0
boxes:
  - {name: L200, size: 200.0, n: 48, seed: 201, clusters: 8}
  - {name: L100, size: 100.0, n: 48, seed: 101, clusters: 8}
halos:
  b: 0.2
  min_members: 32
selection:
  rule: top_n
zoom:
  n_lattice: 24
  lc_factor: 1.5
run:
  dt_max: 0.0326
  theta: 0.5
physics: [adiabatic, radiative]
epochs: [0.0, 0.12]
analysis:
  grid: 64
  methods: [th1, tsc]
  weight: density
  bins: 20
dynamical_state:
  epoch: 0.0
  quantile: 0.25
coolcore:                     # Sect. 5.2 (on: physics has radiative): CR STD and a 30^3 CR HR of one cluster
  epochs: [0.0]
  hr_factor: 2.0

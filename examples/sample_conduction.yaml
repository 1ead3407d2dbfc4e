# The conduction comparison (docs/VALIDATION.md, session 21): the default sample's 16 adiabatic
# clusters (examples/sample_default.yaml: two 48^3 parents of 200 and 100 Mpc/h, 24^3 zooms) run
# twice, with the constant alpha^C of eq. (22) (`adiabatic`, the default) and with the per-particle
# alpha^C of Price (2008) / Valdarnini (2012) (`adiabatic_acswitch`: hydro.conduction_switch =
# "price2008"); ensemble.csv holds each variant's entropy profiles (prof_S_S500) and the S0 of
# every cluster. ~1 CPU hour: `bash scripts/run_sample.sh examples/sample_conduction.yaml 2`.
sample:
  name: conduction
  out_dir: out/sample_conduction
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
physics: [adiabatic, adiabatic_acswitch]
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

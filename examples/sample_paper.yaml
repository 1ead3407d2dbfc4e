# The paper's cluster sample (Valdarnini 2019, Sect. 3): four parent DM boxes of 1600, 800, 400
# and 200 Mpc/h, the N_m = {28, 10, 33, 120} most massive haloes by M200 (191 clusters), 74^3
# zoom lattices (gas + DM, boundary shell out to L_c), adiabatic ISPH and standard SPH, analysis
# at z = 0.12 and 0 on the paper's 128^3 spectrum grid with the Table-2 filters; `radiative`
# (and `radiative_std`) add the paper's cooling + star-formation + feedback runs (Sect. 2.4;
# examples/run_zoom_cluster_radiative.toml), at several times the cost of an adiabatic run.
# Parents at 512^3: the 1600 Mpc/h box's particle mass is 2.5e12 Msun/h, so a 1e15 Msun
# (7e14 Msun/h) cluster has ~280 particles inside r200 and the 200 Mpc/h box's least massive
# (1.8e13 Msun/h) ~3600 -- enough to trace each cluster's Lagrangian region for the zoom.
# Meant for a Slurm cluster (workflow/profiles/slurm; README); projected cost in
# docs/BENCHMARKS.md ("The cluster sample"): 6-10.5 CPU hours per 74^3 ISPH zoom run.
# The Biffi & Valdarnini (2015) rule instead of fixed N_m: selection.rule = biffi_valdarnini
# (N_m of the 200 Mpc/h box given; the larger boxes' N_m follow).
sample:
  name: paper
  out_dir: out/sample_paper
  isph: build/isph
  threads_per_job: 16
cosmology: {omega_m: 0.3, omega_lambda: 0.7, omega_b: 0.0486, hubble: 0.7, sigma8: 0.9, n_s: 1.0}
z_start: 49.0
boxes:
  - {name: L1600, size: 1600.0, n: 512, seed: 1601, clusters: 28, pm_grid: 1024}
  - {name: L800, size: 800.0, n: 512, seed: 801, clusters: 10, pm_grid: 1024}
  - {name: L400, size: 400.0, n: 512, seed: 401, clusters: 33, pm_grid: 1024}
  - {name: L200, size: 200.0, n: 512, seed: 201, clusters: 120, pm_grid: 1024}
halos:
  b: 0.2
  min_members: 32
selection:
  rule: top_n
zoom:
  n_lattice: 74
  lc_factor: 1.5
  max_memory_gb: 32.0
run:
  dt_max: 0.0326
  theta: 0.5
physics: [adiabatic, radiative, adiabatic_std]
epochs: [0.0, 0.12]
analysis:
  grid: 128
  methods: [th1, tsc, bspline-delta, bspline-eta, bspline-mw, th-ns]
  weight: density
  bins: 20
dynamical_state:
  epoch: 0.0
  quantile: 0.25
coolcore:                     # Sect. 5.2: on (physics has radiative); CR STD and CR HR (94^3) of one cluster
  epochs: [0.0]
  hr_factor: 2.0
  methods: [th1, bspline-delta, tsc]   # Fig. 15: eps_d of H_th1 and H_B^Delta, dv also with H_fix (tsc)
slurm:
  runtime_parent: 1440        # minutes (projected 105-210 CPU hours per 512^3 box: 7-13 h on 16 threads)
  runtime_zoom: 720           # minutes (projected 6-10.5 CPU hours per ISPH cluster, standard SPH 1.3x)
  mem_mb_parent: 128000
  mem_mb_zoom: 16000

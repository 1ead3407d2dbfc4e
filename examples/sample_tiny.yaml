# The tiny cluster sample (make sample-tiny; ctest test_sample_tiny): the whole chain of
# workflow/Snakefile in a few CPU minutes -- two 16^3 DM parent boxes, the 3 most massive haloes of
# each, 12^3 zoom lattices, adiabatic and radiative ISPH, analysis at z = 0.12 and 0, the ensemble,
# and the cool-core cluster of Sect. 5.2 (its CR STD run and a 16^3 CR HR run, Figs. 13-16).
# Far too coarse for physics (a cluster has ~100 gas particles inside r200, no cool core forms, so
# the cool-core stage takes its flagged fallback): it tests the workflow.
sample:
  name: tiny
  out_dir: out/sample_tiny
  isph: build/isph
  threads_per_job: 1          # one thread per job: results independent of the scheduling
boxes:
  - {name: L100, size: 100.0, n: 16, seed: 201, clusters: 3, pm_grid: 32, softening: 200.0}
  - {name: L100b, size: 100.0, n: 16, seed: 202, clusters: 3, pm_grid: 32, softening: 200.0}
halos:
  min_members: 16
selection:
  rule: top_n
zoom:
  n_lattice: 12
physics: [adiabatic, radiative]
epochs: [0.0, 0.12]
analysis:
  grid: 32
  methods: [th1, tsc]
  weight: density
coolcore:
  enabled: auto               # auto: on because physics has `radiative` (false switches the stage off)
  epochs: [0.0]
  hr_factor: 2.0              # CR HR: the even lattice nearest 2x the particles, 16^3 here

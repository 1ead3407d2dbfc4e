#!/usr/bin/env bash
# Benchmarks (docs/BENCHMARKS.md): per-particle costs measured in one run each.
set -euo pipefail
BUILD=${1:-build}
echo "== Sedov full steps (ISPH and standard, 1 and 2 threads)"
"$BUILD/bench/bench_sedov_step" 96 4
# Individual steps against full steps (the 1.5x target), with and without drift on demand, one
# after the other (docs/BENCHMARKS.md, session 19).
echo "== Sedov individual steps: drift on demand, then every particle drifted"
"$BUILD/bench/bench_sedov_step" indiv 48 0.01 2
"$BUILD/bench/bench_sedov_step" indiv 48 0.01 2 integrator.drift_on_demand=false
for b in bench_tree bench_hydro bench_analysis_spectrum bench_filters; do
  [ -x "$BUILD/bench/$b" ] && { echo "== $b"; "$BUILD/bench/$b" --benchmark_min_time=0.2 || true; }
done
[ -x "$BUILD/bench/bench_gravity" ] && { echo "== bench_gravity (tree on a Plummer sphere, TreePM on a periodic random set)"; "$BUILD/bench/bench_gravity" 100000 2; }
if [ -x "$BUILD/bench/bench_cooling" ]; then
  echo "== bench_cooling (radiative cooling: one particle update, hot ICM and dense cold gas)"
  ISPH_COOLING_DIR=${ISPH_COOLING_DIR:-$(dirname "$0")/../../shared/data/cooling/sutherland-dopita-1993} \
    "$BUILD/bench/bench_cooling" --benchmark_min_time=0.2 || true
fi
# A run's own snapshot (e.g. the 74^3 zoom's snapshot_003): gravity and neighbour searches on its
# particles and active sets (bench_gravity_zoom, bench_lists_zoom; docs/BENCHMARKS.md, sessions 17-18).
if [ -n "${ISPH_BENCH_SNAPSHOT:-}" ]; then
  echo "== bench_gravity_zoom $ISPH_BENCH_SNAPSHOT"
  "$BUILD/bench/bench_gravity_zoom" "$ISPH_BENCH_SNAPSHOT" 2
  echo "== bench_lists_zoom $ISPH_BENCH_SNAPSHOT"
  "$BUILD/bench/bench_lists_zoom" "$ISPH_BENCH_SNAPSHOT" 2
fi

#!/usr/bin/env bash
# The idealized NFW cluster with cooling at the example's resolution (make validate; numbers in
# docs/VALIDATION.md "Radiative cooling: the idealized cluster"): examples/cluster_cooling.toml
# (20000 gas, cooling only) and examples/cluster_cooling_sf.toml (+ star formation and feedback) to
# t = 0.75 (1.05 Gyr), each measured by scripts/cooling_flow.py --check (central t_cool falls, inflow
# inside r_cool, central density rises, Mdot within a factor 3 of 2 mu m_p L_cool / (5 k T),
# energy.csv `conserved` drift < 2% (SF: 3%) of the radiated energy). 190 and 157 CPU s (5 and 3 min wall
# at load 6-8 on the 2 cores; 25 min for the first at load 13).
# Usage: validate_cooling_cluster.sh ISPH_BINARY WORK_DIR SOURCE_DIR
set -u
ISPH=$1
W=$2/validate_cooling_cluster
SRC=$3
PY=/usr/bin/python3
rm -rf "$W" && mkdir -p "$W"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"
run_ok ics "$ISPH" ics cluster "$SRC/examples/cluster_demo_ics.toml" --set cluster.n_gas=20000 \
  --set turbulence.rms=0 --set cluster.rotation=0 --out "$W/ics.hdf5"
for v in cluster_cooling cluster_cooling_sf; do
  run_ok "${v}_run" /usr/bin/time -v "$ISPH" run "$SRC/examples/$v.toml" --quiet --set ics.file="$W/ics.hdf5" \
    --set output.dir="$W/$v"
  grep -E "User time|System time|Elapsed" "$W/${v}_run.log"
  grep -A14 "time per phase" "$W/$v/isph.log"
  drift=0.02; [ "$v" = cluster_cooling_sf ] && drift=0.03  # feedback: larger budget drift (VALIDATION.md)
  run_ok "${v}_check" $PY "$SRC/scripts/cooling_flow.py" "$W/$v" --window auto --check --drift-max $drift
  cat "$W/${v}_check.log"
done
echo "$fails failure(s)"
[ "$fails" -eq 0 ]

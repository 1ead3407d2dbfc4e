#!/usr/bin/env bash
# Radiative cooling through `isph run` (issue 10 item 5 and the "idealized NFW cluster with cooling"
# validation), small versions of examples/cooling_box.toml and examples/cluster_cooling.toml:
#  1. a uniform periodic box (8^3) cooling isochorically from 1e8 K: every particle's T against an
#     RK4 of the cooling law in Python (scripts/cooling_box_ics.py --expect: the Sutherland & Dopita
#     tables read independently of the C++ module), thermal + radiated = const in energy.csv;
#  2. the unstirred NFW cluster with 5000 gas particles over 1.4 Gyr (t = 1) (scripts/cooling_flow.py
#     --check): the central t_cool falls, the hot gas inside the cooling radius flows in, the
#     central density rises, the cold-gas deposition rate Mdot is within a factor 3 of the classical
#     2 mu m_p L_cool / (5 k T), and the energy.csv `conserved` drift is < 2% of the radiated energy;
#     the same with star formation and feedback (stars form; budget drift < 3%);
#  3. bad input: no snapshots, no tables, an adiabatic run (no cold gas: the Mdot check must fail).
# Usage: test_cli_cooling.sh ISPH_BINARY WORK_DIR SOURCE_DIR   (ISPH_COOLING_DIR: the tables)
set -u
ISPH=$1
W=$2/cli_cooling
SRC=$3
PY=/usr/bin/python3
rm -rf "$W" && mkdir -p "$W"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"  # pass, fail, run_ok, run_err
if [ -z "${ISPH_COOLING_DIR:-}" ] || [ ! -f "$ISPH_COOLING_DIR/mzero.cie" ]; then
  echo "ISPH_COOLING_DIR does not name the cooling tables: skipped"; exit 77
fi

# 1. the cooling box (8^3 in 333 kpc/h: the spacing of the example's 12^3 in 500 kpc/h)
run_ok box_ics $PY "$SRC/scripts/cooling_box_ics.py" --out "$W/box/ics.hdf5" --n 8 --box 333.3333
run_ok box_run "$ISPH" run "$SRC/examples/cooling_box.toml" --quiet --set ics.file="$W/box/ics.hdf5" \
  --set output.dir="$W/box" --set run.threads=1
run_ok box_expect $PY "$SRC/scripts/cooling_box_ics.py" --expect "$W/box"
grep -q " 10000 " "$W/box_expect.log" && pass "box reaches the 1e4 K floor" || fail "box never reaches the floor"
cat "$W/box_expect.log"

# 2. the cooling cluster (5000 gas; the onset of the deposition is at ~0.6 Gyr)
run_ok cluster_ics "$ISPH" ics cluster "$SRC/examples/cluster_demo_ics.toml" --set cluster.n_gas=5000 \
  --set turbulence.rms=0 --set cluster.rotation=0 --out "$W/cluster/ics.hdf5"
run_ok cluster_run "$ISPH" run "$SRC/examples/cluster_cooling.toml" --quiet --set ics.file="$W/cluster/ics.hdf5" \
  --set output.dir="$W/cluster" --set run.t_end=1.0 --set run.threads=1
run_ok cluster_check $PY "$SRC/scripts/cooling_flow.py" "$W/cluster" --window auto --check
cat "$W/cluster_check.log"
grep -A4 "time per phase" "$W/cluster/isph.log" | head -1
grep -E "^\[.*\]   sources" "$W/cluster/isph.log"

# 2b. the same with star formation and feedback: the cold gas turns into stars (SFR > 0, stars in
# M_cold); the budget drifts more with feedback (1.3e-2 of the radiated energy measured), hence 3%.
run_ok cluster_sf_run "$ISPH" run "$SRC/examples/cluster_cooling_sf.toml" --quiet --set ics.file="$W/cluster/ics.hdf5" \
  --set output.dir="$W/cluster_sf" --set run.t_end=1.0 --set run.threads=1
run_ok cluster_sf_check $PY "$SRC/scripts/cooling_flow.py" "$W/cluster_sf" --window auto --check --drift-max 0.03
cat "$W/cluster_sf_check.log"
if $PY -c "import json,sys; s=json.load(open(sys.argv[1])); sys.exit(not (s['m_stars_last_msun'] > 0 and s['sfr_mean_msun_yr'] > 0))" \
    "$W/cluster_sf/cooling_flow_summary.json"; then pass "stars form in the cooling flow"; else fail "no stars formed"; fi

# 3. bad input
mkdir -p "$W/empty"
run_err no_snapshots "empty: 0 snapshot_" $PY "$SRC/scripts/cooling_flow.py" "$W/empty"
run_err no_tables "no cooling tables" env ISPH_COOLING_DIR= $PY "$SRC/scripts/cooling_flow.py" "$W/cluster"
# An adiabatic copy of the cluster run (cooling off): nothing cools, the Mdot check fails (exit 1).
run_ok adiabatic_run "$ISPH" run "$SRC/examples/cluster_cooling.toml" --quiet --set ics.file="$W/cluster/ics.hdf5" \
  --set output.dir="$W/adiabatic" --set run.t_end=0.1 --set output.snapshot_interval=0.05 \
  --set cooling.enabled=false --set run.threads=1
$PY "$SRC/scripts/cooling_flow.py" "$W/adiabatic" --check >"$W/adiabatic_check.log" 2>&1
rc=$?
if [ $rc -eq 1 ] && grep -q "check FAIL: Mdot" "$W/adiabatic_check.log"; then pass "adiabatic run fails the cooling-flow check"
else fail "adiabatic run: cooling_flow.py --check exit $rc"; cat "$W/adiabatic_check.log"; fi

echo "$fails failure(s)"
[ "$fails" -eq 0 ]

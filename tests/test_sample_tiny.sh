#!/usr/bin/env bash
# The tiny cluster sample end to end through the Snakemake workflow (issue 11), as `make
# sample-tiny` runs it (scripts/run_sample.sh examples/sample_tiny.yaml): two 16^3 parent boxes,
# 3 clusters each, 12^3 zooms, adiabatic, analysis at z = 0.12 and 0, ensemble, figures.
#   A  one uninterrupted run;
#   C  (tests/test_sample_hardkill.sh) a copy of A with one zoom run removed, SIGKILLed with its
#      isph child in the middle of that run: no half-written snapshot is taken as finished, and
#      after --unlock the rerun redoes only that run and gives A's ensemble.csv;
#   B  the same sample in another folder, SIGTERM to snakemake as soon as the first zoom run has
#      finished (Snakemake then lets the jobs in flight finish and stops), then the same command
#      again: it must finish, not redo the zoom runs that had finished (their snapshots keep
#      their mtimes; the rerun's log has only the missing zoom runs), and give an ensemble.csv
#      and classification.csv identical to A's;
#   the Slurm profile: snakemake -n --profile workflow/profiles/slurm on the paper's configuration;
#   bad configurations (unknown key, unknown physics, out of range) stop with exit 2 naming the key.
# One thread per job (threads_per_job = 1), so the runs are deterministic. ~2 min on an idle
# 2-core machine (two full tiny samples).
# Usage: test_sample_tiny.sh ISPH_BINARY WORK_DIR [SOURCE_DIR]
set -u
ISPH=$(realpath "$1")
W=$2/sample_tiny
SRC=${3:-$(cd "$(dirname "$0")/.." && pwd)}
PY=/usr/bin/python3
rm -rf "$W" && mkdir -p "$W"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"  # pass, fail, run_ok, run_err
config() {  # config OUT_DIR FILE [key=value python statements]: the tiny sample with another out_dir / isph
  $PY - "$SRC/examples/sample_tiny.yaml" "$1" "$ISPH" "$2" "${3:-}" <<'PYEOF'
import sys, yaml
c = yaml.safe_load(open(sys.argv[1]))
c["sample"]["out_dir"], c["sample"]["isph"] = sys.argv[2], sys.argv[3]
if sys.argv[5]:
    exec(sys.argv[5])
yaml.safe_dump(c, open(sys.argv[4], "w"))
PYEOF
}
config "$W/a" "$W/a.yaml"
config "$W/b" "$W/b.yaml"

t0=$SECONDS
if "$SRC/scripts/run_sample.sh" "$W/a.yaml" 2 > "$W/a.log" 2>&1; then pass "run A, uninterrupted ($((SECONDS - t0)) s)"
else fail "run A (exit $?)"; tail -30 "$W/a.log"; fi
for f in ensemble/ensemble.csv ensemble/classification.csv ensemble/results.md ensemble/figures/fig01_entropy.png \
         ensemble/figures/fig11_enstrophy_sources.png ensemble/timing.csv clusters/L100_h000/adiabatic/ana_z0.12/profiles.csv; do
  [ -s "$W/a/$f" ] || fail "run A: $f missing"
done
grep -q "\[sample\] [0-9]*/[0-9]* jobs (.*ETA" "$W/a.log" && pass "progress lines with an ETA" || fail "no progress line"
# the z = 0.12 snapshot is at z = 0.12 (bin-0 step chosen by the timeline), the last at z = 0
if $PY - "$W/a" <<'PYEOF'; then pass "epochs: snapshots at z = 0.12 and 0"; else fail "epoch snapshots"; fi
import glob, sys, h5py
ok = True
for tag, z in (("z0.12", 0.12), ("z0.00", 0.0)):
    for p in glob.glob(f"{sys.argv[1]}/clusters/*/adiabatic/snap_{tag}.hdf5"):
        zz = 1 / float(h5py.File(p, "r")["Header"].attrs["Time"]) - 1
        if abs(zz - z) > 2e-4: print(" ", p, zz); ok = False
sys.exit(0 if ok else 1)
PYEOF

# ---------------- C: SIGKILL of snakemake and isph in the middle of a zoom run (a copy of A)
if bash "$SRC/tests/test_sample_hardkill.sh" "$W/a" "$W" "$SRC" > "$W/hardkill.log" 2>&1; then
  pass "hard kill mid zoom run: $(grep -c '^ok' "$W/hardkill.log") checks (no half-written snapshot taken, --unlock, only that run redone, ensemble identical)"
else fail "hard kill"; cat "$W/hardkill.log"; fi

# ---------------- B: SIGTERM after the first finished zoom run (Snakemake lets the jobs in flight finish), resume
t0=$SECONDS
"$SRC/scripts/run_sample.sh" "$W/b.yaml" 2 > "$W/b1.log" 2>&1 &
pid=$!
while kill -0 $pid 2>/dev/null; do
  if ls "$W"/b/clusters/*/adiabatic/snap_z0.00.hdf5 >/dev/null 2>&1; then kill -TERM $pid; break; fi
  sleep 0.5
done
wait $pid
rc=$?
n_done=$(ls "$W"/b/clusters/*/adiabatic/snap_z0.00.hdf5 2>/dev/null | wc -l)
if [ $rc -ne 0 ] && [ "$n_done" -ge 1 ] && [ ! -e "$W/b/ensemble/ensemble.csv" ]; then
  pass "run B killed (SIGTERM, exit $rc) after $n_done finished zoom run(s) ($((SECONDS - t0)) s)"
else fail "run B kill: exit $rc, $n_done zoom runs finished, ensemble exists: $([ -e "$W/b/ensemble/ensemble.csv" ] && echo yes || echo no)"; fi
# nothing half-written looks finished: every snap_z0.00 has its z = 0.12 sibling and is a valid HDF5
$PY - "$W/b" <<'PYEOF' && pass "after the kill: every finished-looking zoom output is complete" || fail "half-written output after the kill"
import glob, os, sys, h5py
for p in glob.glob(f"{sys.argv[1]}/clusters/*/adiabatic/snap_z*.hdf5"):
    h5py.File(p, "r")["Header"].attrs["Time"]
    d = os.path.dirname(p)
    assert os.path.exists(f"{d}/snap_z0.12.hdf5") and os.path.exists(f"{d}/snap_z0.00.hdf5"), d
PYEOF
declare -A before
for f in "$W"/b/clusters/*/adiabatic/snap_z0.00.hdf5; do [ -e "$f" ] && before[$f]=$(stat -c '%.9Y' "$f"); done
t0=$SECONDS
if "$SRC/scripts/run_sample.sh" "$W/b.yaml" 2 > "$W/b2.log" 2>&1; then pass "run B resumed to the end ($((SECONDS - t0)) s)"
else fail "run B resume (exit $?)"; tail -30 "$W/b2.log"; fi
same=0
for f in "${!before[@]}"; do [ "$(stat -c '%.9Y' "$f")" = "${before[$f]}" ] && same=$((same + 1)); done
n_total=$(ls "$W"/a/clusters/*/adiabatic/snap_z0.00.hdf5 | wc -l)
n_rerun=$(grep -c "^rule zoom_run:" "$W/b2.log")
if [ $same -eq ${#before[@]} ] && [ "$n_rerun" -eq $((n_total - n_done)) ]; then
  pass "resume: the $n_done finished zoom run(s) not redone (mtimes kept), $n_rerun of $n_total run in the resume"
else fail "resume: $same of ${#before[@]} finished snapshots kept, $n_rerun zoom runs in the resume (expected $((n_total - n_done)))"; fi
for f in ensemble.csv classification.csv; do
  if cmp -s "$W/a/ensemble/$f" "$W/b/ensemble/$f"; then pass "ensemble/$f identical: uninterrupted vs killed + resumed"
  else fail "ensemble/$f differs between A and B"; diff "$W/a/ensemble/$f" "$W/b/ensemble/$f" | head -5; fi
done
grep -q "RX" "$W/a/ensemble/classification.csv" && grep -q "PT" "$W/a/ensemble/classification.csv" && pass "RX and PT subsamples" || fail "classification"

# ---------------- the Slurm profile: dry run of the paper's sample
mkdir -p "$W/dry"
if (cd "$SRC" && snakemake -n --profile workflow/profiles/slurm -s workflow/Snakefile \
      --configfile examples/sample_paper.yaml --directory "$W/dry") > "$W/dry.log" 2>&1 \
   && grep -q "box_run *4" "$W/dry.log" && grep -q "slurm_partition" "$W/dry.log"; then
  pass "Slurm profile: dry run of the paper's sample (4 parent runs, Slurm resources)"
else fail "Slurm dry run"; tail -20 "$W/dry.log"; fi

# ---------------- bad configurations: exit 2 naming the key, nothing run
config "$W/bad1" "$W/bad1.yaml" 'c["zoom"]["n_latice"] = 12'
config "$W/bad2" "$W/bad2.yaml" 'c["physics"] = ["adiabatic", "mhd"]'
config "$W/bad3" "$W/bad3.yaml" 'c["boxes"][0]["n"] = 3'
for b in "bad1:zoom.n_latice: unknown key" "bad2:physics: 'mhd' is not one of" "bad3:boxes\[0\].n: 3 out of range"; do
  name=${b%%:*}; pat=${b#*:}
  "$SRC/scripts/run_sample.sh" "$W/$name.yaml" 1 > "$W/$name.out" 2> "$W/$name.err"
  rc=$?
  if [ $rc -eq 2 ] && grep -q "$pat" "$W/$name.err" && [ ! -e "$W/$name" ]; then pass "$name: exit 2: $(head -c 160 "$W/$name.err")"
  else fail "$name: exit $rc: $(head -c 300 "$W/$name.err")"; fi
done

echo "test_sample_tiny: $fails failure(s), $SECONDS s"
[ $fails -eq 0 ]

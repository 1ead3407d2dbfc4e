#!/usr/bin/env bash
# The tiny cluster sample end to end through the Snakemake workflow (issue 11), as `make
# sample-tiny` runs it (scripts/run_sample.sh examples/sample_tiny.yaml): two 16^3 parent boxes,
# 3 clusters each, 12^3 zooms, analysis at z = 0.12 and 0, ensemble, figures, the cool-core stage.
#   A  one uninterrupted run of its adiabatic half (physics = [adiabatic]: the cool-core stage off);
#   C  (tests/test_sample_hardkill.sh) a copy of A with one zoom run removed, SIGKILLed with its
#      isph child in the middle of that run: no half-written snapshot is taken as finished, and
#      after --unlock the rerun redoes only that run and gives A's ensemble.csv;
#   B  the same sample in another folder, SIGTERM to snakemake as soon as the first zoom run has
#      finished (Snakemake then lets the jobs in flight finish and stops), then the same command
#      again: it must finish, not redo the zoom runs that had finished (their snapshots keep
#      their mtimes; the rerun's log has only the missing zoom runs), and give an ensemble.csv
#      and classification.csv identical to A's;
#   D  examples/sample_tiny.yaml as it is (adiabatic + radiative, coolcore auto = on) on a copy of
#      A: the adiabatic runs are reused (not redone), the radiative runs, the cool-core checkpoint
#      and its CR STD and 16^3 CR HR runs of the chosen cluster run; the four analyses, Figs. 13-16,
#      coolcore/selection.csv (consistent with every cluster's S0 and Pi3, the fallback flagged),
#      the Sect. 5.2 rows of results.md (recomputed here from the CSVs), and a rerun that does nothing;
#   the Slurm profile: snakemake -n --profile workflow/profiles/slurm on the paper's configuration;
#   bad configurations (unknown key, unknown physics, out of range) stop with exit 2 naming the key.
# One thread per job (threads_per_job = 1), so the runs are deterministic. ~4 min on an idle
# 2-core machine (two adiabatic tiny samples, the radiative half and the cool-core stage).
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
config "$W/a" "$W/a.yaml" 'c["physics"] = ["adiabatic"]'
config "$W/b" "$W/b.yaml" 'c["physics"] = ["adiabatic"]'
config "$W/d" "$W/d.yaml"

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
setsid "$SRC/scripts/run_sample.sh" "$W/b.yaml" 2 > "$W/b1.log" 2>&1 &
pid=$!
while kill -0 $pid 2>/dev/null; do
  if ls "$W"/b/clusters/*/adiabatic/snap_z0.00.hdf5 >/dev/null 2>&1; then kill -TERM $pid; break; fi
  sleep 0.5
done
# Snakemake 7.21's SIGTERM handler (scheduler.exit_gracefully) takes the scheduler's
# threading.Lock, which is not re-entrant: a SIGTERM that arrives while the main thread holds it
# deadlocks Snakemake (seen once, session 9: all threads in futex waits, no job running). A user
# then kills it hard and unlocks (README); so does the test, and the resume checks are the same.
hung=no
for _ in $(seq 240); do kill -0 $pid 2>/dev/null || break; sleep 0.5; done
if kill -0 $pid 2>/dev/null; then hung=yes; kill -KILL -- -"$pid"; fi
wait $pid
rc=$?
if [ $hung = yes ]; then
  echo "note: snakemake hung 120 s after SIGTERM (the Snakemake 7.21 lock race); SIGKILLed and unlocked"
  "$SRC/scripts/run_sample.sh" "$W/b.yaml" 1 --unlock > "$W/b_unlock.log" 2>&1 || fail "--unlock after the SIGTERM hang"
fi
n_done=$(ls "$W"/b/clusters/*/adiabatic/snap_z0.00.hdf5 2>/dev/null | wc -l)
if [ $rc -ne 0 ] && [ "$n_done" -ge 1 ] && [ ! -e "$W/b/ensemble/ensemble.csv" ]; then
  pass "run B killed (SIGTERM, exit $rc, hung: $hung) after $n_done finished zoom run(s) ($((SECONDS - t0)) s)"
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

# ---------------- D: the whole tiny sample (radiative half + cool-core stage) on a copy of A
cp -a "$W/a" "$W/d"
rm -rf "$W/d/.snakemake/locks" "$W/d/.snakemake/incomplete"
declare -A ad_before
for f in "$W"/d/clusters/*/adiabatic/snap_z0.00.hdf5; do ad_before[$f]=$(stat -c '%.9Y' "$f"); done
t0=$SECONDS
if "$SRC/scripts/run_sample.sh" "$W/d.yaml" 2 > "$W/d.log" 2>&1; then pass "run D: radiative half and the cool-core stage ($((SECONDS - t0)) s)"
else fail "run D (exit $?)"; tail -30 "$W/d.log"; fi
same=0
for f in "${!ad_before[@]}"; do [ "$(stat -c '%.9Y' "$f")" = "${ad_before[$f]}" ] && same=$((same + 1)); done
n_zr=$(grep -c "^rule zoom_run:" "$W/d.log"); n_ccr=$(grep -c "^rule coolcore_run:" "$W/d.log")
n_rad=$(awk '/^rule zoom_run:/{f=1} f&&/wildcards:/{print; f=0} /^$/{f=0}' "$W/d.log" | grep -c "phys=radiative$")
if [ $same -eq ${#ad_before[@]} ] && [ "$n_zr" -eq 6 ] && [ "$n_rad" -eq 6 ] && [ "$n_ccr" -eq 2 ]; then
  pass "run D reuses the $same adiabatic runs (mtimes kept); ran 6 radiative zoom runs and 2 cool-core runs (CR STD, CR HR)"
else fail "run D: $same of ${#ad_before[@]} adiabatic snapshots kept, $n_zr zoom runs ($n_rad radiative), $n_ccr cool-core runs (expected 6, 6, 2)"; fi
CL=$($PY -c "import sys; sys.path.insert(0, '$SRC/scripts'); import sample_coolcore as s; print(s.read_choice('$W/d/coolcore/selection.csv')['cluster'])" 2>/dev/null)
missing=""
for f in coolcore/selection.csv coolcore/results.md coolcore/coolcore.csv results.md \
         coolcore/figures/fig13_enstrophy_structure_z0.00.png coolcore/figures/fig14_solenoidal_spectra_z0.00.png \
         coolcore/figures/fig15_eps_dv_z0.00.png coolcore/figures/fig16_timescales_z0.00.png; do
  [ -s "$W/d/$f" ] || missing="$missing $f"
done
for v in adiabatic radiative radiative_std radiative_hr; do
  for f in ana_z0.00/profiles.csv ana_z0.00/spectrum_v.csv ana_z0.00/structure_v.csv cc_z0.00/profiles_tsc.csv ana_z0.00/structure_v_volume.csv; do
    [ -s "$W/d/clusters/$CL/$v/$f" ] || missing="$missing clusters/$CL/$v/$f"
  done
done
[ -n "$CL" ] && [ -z "$missing" ] && pass "cool-core cluster $CL: the four runs' analyses, Figs. 13-16, selection, results" \
  || fail "cool-core outputs missing:$missing (cluster '$CL')"
# the choice follows the rule from every cluster's radiative S0 / Pi3 (frame.csv, power_ratios.csv), the
# HR zoom has ~2x the gas particles, and the Sect. 5.2 rows of results.md are the CSVs' numbers
if $PY - "$W/d" "$SRC" <<'PYEOF'; then pass "cool-core selection, HR particle ratio and the results.md rows check out"; else fail "cool-core selection / HR / results.md rows"; fi
import math, os, sys, h5py
import numpy as np
d, src = sys.argv[1], sys.argv[2]
sys.path.insert(0, os.path.join(src, "scripts"))
import sample_coolcore as scc
from figures import read_csv
rows, comments = scc.read_table(f"{d}/coolcore/selection.csv")
ch = scc.read_choice(f"{d}/coolcore/selection.csv")
cls, _ = scc.read_table(f"{d}/ensemble/classification.csv")
assert sorted(r["cluster"] for r in rows) == sorted(r["cluster"] for r in cls), "selection covers the sample"
ok = True
for r in rows:
    fr, _, _ = read_csv(f"{d}/clusters/{r['cluster']}/radiative/ana_z0.00/frame.csv")
    pr, _, _ = read_csv(f"{d}/clusters/{r['cluster']}/radiative/ana_z0.00/power_ratios.csv")
    ok &= abs(float(r["S0_radiative"]) - fr["S0"][0]) <= 1e-8 * abs(fr["S0"][0])
    ok &= abs(float(r["Pi3_radiative"]) - pr["Pi3"][pr["los"] == 3][0]) < 1e-8
assert ok, "S0 / Pi3 in selection.csv are the analyses' values"
cc = [r for r in rows if float(r["S0_radiative"]) < 60]
want = min(cc, key=lambda r: float(r["Pi3_radiative"])) if cc else min(rows, key=lambda r: float(r["Pi3_class"]))
assert ch["cluster"] == want["cluster"] and ch["rule"] == ("cool_core" if cc else "fallback"), (ch, want)
res = open(f"{d}/results.md").read()
assert ("FALLBACK: no cool core" in res) == (not cc), "the fallback is written into results.md"
assert res.index("# Results of the sample") < res.index("## The cool-core cluster"), "results.md = ensemble + cool-core"
print(f"  {ch['cluster']}: {ch['rule']}; S0 = " + ", ".join(f"{float(r['S0_radiative']):.3g}" for r in rows))
n = [h5py.File(f"{d}/clusters/{ch['cluster']}/{f}", "r")["Header"].attrs["NumPart_Total"][0] for f in ("ics.hdf5", "ics_hr.hdf5")]
assert 1.8 < n[1] / n[0] < 3.0, f"HR gas particles {n}"
print(f"  gas particles CR {n[0]}, CR HR {n[1]} ({n[1] / n[0]:.2f}x)")
table = {l.split(" | ")[0].lstrip("| "): l.split(" | ") for l in res.splitlines() if l.startswith("| ")}
def ours(prefix):
    k = [t for t in table if t.startswith(prefix)]
    assert len(k) == 1, (prefix, k)
    return table[k[0]][2]
def prof(v, col):
    p, _, _ = read_csv(f"{d}/clusters/{ch['cluster']}/{v}/ana_z0.00/profiles.csv")
    return p["r"], p[col]
for lab, v, x0 in (("eps^HR / eps^CR at 0.01", "radiative_hr", 0.01), ("eps^HR / eps^CR at 0.1 ", "radiative_hr", 0.1),
                   ("eps^STD / eps^CR at 0.01", "radiative_std", 0.01)):
    want = scc.value_at(*prof(v, "enstrophy"), x0) / scc.value_at(*prof("radiative", "enstrophy"), x0)
    got = ours("enstrophy " + lab)
    assert np.isfinite(want) and got == f"{want:.3g}", (lab, got, want)  # results.md: 3 significant digits
    print(f"  enstrophy {lab.strip()} r200: {got}")
s, _, _ = read_csv(f"{d}/clusters/{ch['cluster']}/radiative/ana_z0.00/spectrum_v.csv")
want = np.mean(s["Psi"][s["k_r"] >= 10])
assert ours("Psi(k~ >= 10) of v, CR,") == f"{want:.3g}", (ours("Psi(k~ >= 10) of v, CR,"), want)
r, fr = prof("radiative", "Fr")
got = ours("max Fr (local alpha_S) inside 0.1 r200")
m = (r <= 0.1) & np.isfinite(fr)
assert (got.startswith("nan") and not m.any()) or got == f"{fr[m].max():.3g}", (got, fr[m].max())
print(f"  Psi(k~ >= 10) of CR {want:.3g}, max Fr inside 0.1 r200 {got}")
PYEOF
t0=$SECONDS
"$SRC/scripts/run_sample.sh" "$W/d.yaml" 2 > "$W/d2.log" 2>&1
rc=$?
if [ $rc -eq 0 ] && grep -q "Nothing to be done" "$W/d2.log" && ! grep -q "^rule \|^localrule \|^checkpoint " "$W/d2.log"; then
  pass "run D again: nothing redone ($((SECONDS - t0)) s)"
else fail "run D again (exit $rc) ran jobs: $(grep '^rule \|^localrule \|^checkpoint ' "$W/d2.log" | sort | uniq -c | tr '\n' ' ')"; fi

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

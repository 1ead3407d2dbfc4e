#!/usr/bin/env bash
# `isph analyze` and `isph ics cluster` end to end: every analysis subcommand on the real GADGET-4
# snapshot (z = 0, 32768 gas; largest halo r200 ~ 1020 kpc) and on our own small cluster run
# (static NFW potential), output formats (CSV headers with units, provenance, HDF5 datasets),
# values (finite, Psi in [0, 1], r200 of the idealised cluster), and the error exits (status 2 and
# message) for a missing file, an unknown filter method, a snapshot lacking a field, NaN input and
# a dimensionless snapshot without --r200.
# Usage: test_cli_analyze.sh ISPH_BINARY WORK_DIR [SOURCE_DIR]
set -u
ISPH=$1
W=$2/cli_analyze
SRC=${3:-$(cd "$(dirname "$0")/.." && pwd)}
PY=/usr/bin/python3
G4=$SRC/../shared/data/snapshots/gadget4-lcdm-gas/snapshot_004.hdf5
rm -rf "$W" && mkdir -p "$W"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"  # pass, fail, run_ok, run_err

# check_csv FILE PYTHON-EXPR...: loads the CSV (comments '#', header 'name [unit]') as columns
# c['name'] (numpy arrays) and the provenance dict p; each expression must be true.
check_csv() {
  local f=$1; shift
  if $PY - "$f" "$@" <<'EOF'; then pass "csv $(basename "$f")"; else fail "csv $f"; fi
import sys, numpy as np
path, exprs = sys.argv[1], sys.argv[2:]
p, header, rows = {}, None, []
for line in open(path):
    line = line.rstrip("\n")
    if line.startswith("#"):
        if " = " in line: k, v = line[2:].split(" = ", 1); p[k] = v
        continue
    if header is None: header = line.split(","); continue
    rows.append([float(x) for x in line.split(",")])
names = [h.split(" [")[0] for h in header]
assert all(" [" in h and h.endswith("]") for h in header), header
a = np.array(rows)
c = {n: a[:, i] for i, n in enumerate(names)}
ok = True
for e in exprs:
    if not eval(e):
        print("  failed:", e, {n: c[n][:6] for n in names[:6]}); ok = False
sys.exit(0 if ok else 1)
EOF
}
check_h5() {  # check_h5 FILE PYTHON-EXPR... with f = h5py.File
  local f=$1; shift
  if $PY - "$f" "$@" <<'EOF'; then pass "hdf5 $(basename "$f")"; else fail "hdf5 $f"; fi
import sys, h5py, numpy as np
f = h5py.File(sys.argv[1], "r")
ok = True
for e in sys.argv[2:]:
    if not eval(e): print("  failed:", e); ok = False
sys.exit(0 if ok else 1)
EOF
}

# ---------------- GADGET-4 snapshot ----------------
run_ok g4_spectrum "$ISPH" analyze spectrum "$G4" --grid 32 --out "$W/g4_spec.csv" --threads 2
check_csv "$W/g4_spec.csv" "header[:7] == ['k_r [-]','k [1/kpc]','k_mean [1/kpc]','E [-]','E_s [-]','E_c [-]','Psi [-]']" \
  "len(c['k_r']) == 16" "np.all(np.isfinite(c['E'])) and np.all(c['E'] > 0)" \
  "np.all((c['Psi'] >= 0) & (c['Psi'] <= 1))" "np.allclose(c['E'], c['E_s'] + c['E_c'], rtol=1e-9)" \
  "abs(float(p['r200'].split()[0]) - 1024) < 50" "p['snapshot'].endswith('snapshot_004.hdf5')" "'centre' in p"
run_ok g4_spectrum_dv "$ISPH" analyze spectrum "$G4" --grid 32 --filter th1 --weight density --out "$W/g4_spec_dv.csv"
check_csv "$W/g4_spec_dv.csv" "np.all(np.isfinite(c['Psi']))" "'filter th1' in p['field']" "p['weight'].startswith('density')"
run_ok g4_override "$ISPH" analyze spectrum "$G4" --grid 32 --center 43296.3,27373.9,17269.2kpc --r200 900kpc --size 1800kpc --out "$W/g4_spec_ovr.csv"
check_csv "$W/g4_spec_ovr.csv" "p['r200'] == '900 kpc'" "p['size'] == '1800 kpc'" "p['centre_source'] == '--center'"
# Plain numbers are in the file's units: comoving kpc/h (h = 0.7, a = 1) for this GADGET-4 file.
run_ok g4_override_file_units "$ISPH" analyze spectrum "$G4" --grid 32 --center 30307.41,19161.73,12088.44 --r200 630 --size 0.63Mpc/h --out "$W/g4_spec_ovr2.csv"
check_csv "$W/g4_spec_ovr2.csv" "abs(float(p['r200'].split()[0]) - 900) < 0.01" "abs(float(p['size'].split()[0]) - 900) < 1e-6" \
  "abs(float(p['centre'].split(',')[0]) - 43296.3) < 0.01"
run_ok g4_structure "$ISPH" analyze structure "$G4" --bins 12 --out "$W/g4_sf.csv"
check_csv "$W/g4_sf.csv" "'S2 [(km/s)^2]' in header" "'within r200' in p['sample']" "len(c['S2']) == 12" "np.all(np.isfinite(c['S2'][c['n_pairs'] > 0]))" \
  "np.allclose((c['S2_par'] + c['S2_perp'])[c['n_pairs'] > 0], c['S2'][c['n_pairs'] > 0], rtol=1e-6)"
run_ok g4_filter "$ISPH" analyze filter "$G4" --method th1 --out "$W/g4_filter.h5"
check_h5 "$W/g4_filter.h5" "all(k in f for k in ['ParticleIDs','H','dv','vmean','iterations','converged'])" \
  "f['vmean'].shape == (f['H'].shape[0], 3)" "f.attrs['method'] == b'th1' or f.attrs['method'] == 'th1'" \
  "np.all(np.isfinite(f['dv'][:])) and np.all(f['H'][:] > 0)" "f['H'].attrs['units'] in (b'kpc', 'kpc')"
run_ok g4_shocks "$ISPH" analyze shocks "$G4" --out "$W/g4_shocks.h5"
check_h5 "$W/g4_shocks.h5" "f['Mach'].shape == (32768,)" "np.all(f['Mach'][:] >= 0)" "(f['Mach'][:] > 1.2).sum() > 0"
run_ok g4_profiles "$ISPH" analyze profiles "$G4" --bins 10 --out "$W/g4_prof.csv"
check_csv "$W/g4_prof.csv" "names[0] == 'r'" "len(c['r']) == 10" "np.all(np.isfinite(c['r']))" "p['filter'] == 'th1'"
run_ok g4_power "$ISPH" analyze power-ratios "$G4" --out "$W/g4_pr.csv"
check_csv "$W/g4_pr.csv" "np.all(np.isfinite(c['Pi3']))" "np.all(c['Pi3'] < 0)" "p['aperture_source'] == 'r500'" \
  "np.all(c['P1_P0'] < 1e-20)" "np.all(c['centroid_iterations'][:3] >= 1)" "'Sutherland' in p['weight']" \
  "header[-3:] == ['origin_X [kpc]', 'origin_Y [kpc]', 'centroid_iterations [-]']"
run_ok g4_cluster "$ISPH" analyze cluster "$G4" --grid 32 --methods th1,tsc,th-ns --out "$W/g4_cluster"
check_h5 "$W/g4_cluster/filter_th-ns.hdf5" "f['masked'][:].sum() == int(f.attrs['n_masked'])" \
  "np.all(f['H'][:][f['masked'][:] == 1] == 0)" "np.all(f['masked'][:] <= f['shock_limited'][:])"
check_h5 "$W/g4_cluster/filter_th1.hdf5" "f['masked'][:].sum() == 0"
for f in frame.csv shocks.hdf5 mach_histogram.csv filter_th1.hdf5 filter_th-ns.hdf5 filter_tsc_radial.csv \
         spectrum_v.csv spectrum_dv_th1.csv structure_v.csv structure_v_density.csv profiles.csv power_ratios.csv; do
  [ -s "$W/g4_cluster/$f" ] && pass "cluster output $f" || fail "cluster output $f missing"
done

# ---------------- our own idealised cluster run (static NFW potential) ----------------
run_ok ics_cluster "$ISPH" ics cluster "$SRC/examples/cluster_demo_ics.toml" --set cluster.n_gas=4000 --out "$W/ics.hdf5"
run_ok run_cluster "$ISPH" run "$SRC/examples/cluster_demo.toml" --set ics.file="$W/ics.hdf5" \
  --set output.dir="$W/run" --set run.t_end=0.01 --set output.snapshot_interval=0.01 --quiet
SNAP=$(ls "$W"/run/snapshot_*.hdf5 2>/dev/null | tail -1)
run_ok own_cluster "$ISPH" analyze cluster "$SNAP" --grid 32 --methods th1 --out "$W/own_cluster"
check_csv "$W/own_cluster/frame.csv" "abs(c['r200'][0] / 1078.35 - 1) < 0.01" "abs(c['sigma200'][0] / 754.85 - 1) < 0.01" \
  "p['centre_source'] == 'static potential centre'" "'nfw' in p['static_potential']"
check_csv "$W/own_cluster/spectrum_v.csv" "np.all((c['Psi'] >= 0) & (c['Psi'] <= 1))" "np.all(np.isfinite(c['E']))"
check_csv "$W/own_cluster/profiles.csv" "np.all(np.isfinite(c['r']))"
run_ok own_figures "$PY" "$SRC/scripts/figures.py" "$W/own_cluster"
[ "$(ls "$W"/own_cluster/figures/*.png 2>/dev/null | wc -l)" -ge 4 ] && pass "figures" || fail "figures: fewer than 4 PNGs"

# ---------------- errors ----------------
run_err err_missing "no such snapshot file" "$ISPH" analyze spectrum "$W/nope.hdf5" --out "$W/x.csv"
run_err err_method "unknown filter method 'bogus'" "$ISPH" analyze filter "$G4" --method bogus --out "$W/x.h5"
$PY - "$G4" "$W/no_u.hdf5" "$W/nan.hdf5" <<'EOF'
import sys, shutil, h5py, numpy as np
shutil.copy(sys.argv[1], sys.argv[2]); shutil.copy(sys.argv[1], sys.argv[3])
with h5py.File(sys.argv[2], "r+") as f: del f["PartType0/InternalEnergy"]
with h5py.File(sys.argv[3], "r+") as f:
    v = f["PartType0/Velocities"]; a = v[:]; a[7, 1] = np.nan; v[...] = a
EOF
run_err err_field "InternalEnergy" "$ISPH" analyze shocks "$W/no_u.hdf5" --out "$W/x.h5"
run_err err_nan "NaN\|nan\|finite" "$ISPH" analyze spectrum "$W/nan.hdf5" --out "$W/x.csv"
run_err err_center "--center expects" "$ISPH" analyze spectrum "$G4" --center 1,2 --out "$W/x.csv"
run_ok sedov_run "$ISPH" run "$SRC/examples/sedov.toml" --set ics.resolution=12 --set ics.arrangement=lattice \
  --set output.dir="$W/sedov" --set run.t_end=0.002 --set output.snapshot_interval=0 --quiet
SEDOV=$(ls "$W"/sedov/snapshot_*.hdf5 | tail -1)
run_err err_r200 "r200 not found" "$ISPH" analyze spectrum "$SEDOV" --out "$W/x.csv"
run_ok sedov_spectrum "$ISPH" analyze spectrum "$SEDOV" --center 0.5,0.5,0.5 --r200 0.4 --grid 16 --out "$W/sedov_spec.csv"
check_csv "$W/sedov_spec.csv" "header[1] == 'k [1/code length]'" "np.all(np.isfinite(c['E']))"
[ -e "$W/x.csv" ] && fail "a failed command left an output file" || pass "no partial outputs"

echo "test_cli_analyze: $fails failure(s)"
[ $fails -eq 0 ]

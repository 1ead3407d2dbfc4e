#!/usr/bin/env bash
# `isph analyze summary` / `profiles` on our own radiative-style snapshot (issue 10 item 6): the
# idealised cluster of `isph ics cluster` (gas in a static NFW potential) plus 200 star particles
# given in the ICs, run briefly with cooling on (gas Metallicity written). Checks against the
# snapshot itself (h5py direct sums, independent of the analysis): the static potential is still
# added as mass tracers when the snapshot has stars (r200 as for the gas-only cluster, 1078 kpc), the
# stars keep their positions and masses (M_star within r500 = the direct sum), the gas mass within
# r500 and the frame.csv summary columns; profiles.csv has Gamma_c_cgs, t_cool_Gyr, S; the
# provenance names the per-particle metallicity; a file without Metallicity uses --metallicity.
# Usage: test_cli_radiative_summary.sh ISPH_BINARY WORK_DIR [SOURCE_DIR]
set -u
ISPH=$1
W=$2/cli_radiative_summary
SRC=${3:-$(cd "$(dirname "$0")/.." && pwd)}
PY=/usr/bin/python3
rm -rf "$W" && mkdir -p "$W"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"  # pass, fail, run_ok, run_err

run_ok ics "$ISPH" ics cluster "$SRC/examples/cluster_demo_ics.toml" --set cluster.n_gas=3000 --out "$W/ics_gas.hdf5"
# Add 200 stars (GADGET units: kpc/h, 1e10 Msun/h): 150 within 100 kpc/h of the centre, 50 at
# 2000-2500 kpc/h (outside r500); 0.05 (5e8 Msun/h) each.
$PY - "$W/ics_gas.hdf5" "$W/ics.hdf5" <<'EOF'
import sys, shutil, h5py, numpy as np
src, dst = sys.argv[1:3]
shutil.copy(src, dst)
rng = np.random.default_rng(3)
n_in, n_out = 150, 50
d = rng.normal(size=(n_in + n_out, 3)); d /= np.linalg.norm(d, axis=1)[:, None]
r = np.concatenate([rng.uniform(5, 100, n_in), rng.uniform(2000, 2500, n_out)])
with h5py.File(dst, "r+") as f:
    ng = int(f["Header"].attrs["NumPart_Total"][0])
    n = np.array(f["Header"].attrs["NumPart_Total"]); n[4] = n_in + n_out
    f["Header"].attrs["NumPart_Total"] = n; f["Header"].attrs["NumPart_ThisFile"] = n
    g = f.create_group("PartType4")
    g["Coordinates"] = d * r[:, None]; g["Velocities"] = np.zeros((n_in + n_out, 3))
    g["Masses"] = np.full(n_in + n_out, 0.05)
    g["ParticleIDs"] = np.arange(10**6, 10**6 + n_in + n_out, dtype=np.uint64)
    g["StellarFormationTime"] = np.full(n_in + n_out, -0.5); g["Metallicity"] = np.full(n_in + n_out, 0.02)
    f["PartType0/Metallicity"] = np.full(ng, 0.006)
EOF
run_ok run "$ISPH" run "$SRC/examples/cluster_demo.toml" --set ics.file="$W/ics.hdf5" --set output.dir="$W/run" \
  --set run.t_end=0.01 --set output.snapshot_interval=0.01 --set run.threads=1 --set cooling.enabled=true \
  --set cooling.solar_metallicity=0.006 --quiet
SNAP=$(ls "$W"/run/snapshot_*.hdf5 2>/dev/null | tail -1)
run_ok summary "$ISPH" analyze summary "$SNAP" --out "$W/summary.csv" --threads 1
grep -q "static nfw potential of the run added" "$W/summary.log" && pass "static potential added with stars present" \
  || fail "static potential not added: $(grep -i potential "$W/summary.log")"
run_ok profiles "$ISPH" analyze profiles "$SNAP" --filter tsc --bins 10 --out "$W/profiles.csv" --threads 1
# No gas metallicity: --metallicity gives Z (provenance), and the cooling rate changes with it.
$PY -c "
import h5py, shutil; shutil.copy('$SNAP', '$W/noz.hdf5')
with h5py.File('$W/noz.hdf5', 'r+') as f: del f['PartType0/Metallicity']"
run_ok profiles_noz "$ISPH" analyze profiles "$W/noz.hdf5" --filter tsc --bins 10 --metallicity 0.006 --out "$W/profiles_noz.csv" --threads 1
run_ok profiles_noz0 "$ISPH" analyze profiles "$W/noz.hdf5" --filter tsc --bins 10 --out "$W/profiles_noz0.csv" --threads 1
# The run's Z_sun (0.006: the gas is solar) is the analysis' too; the same snapshot with
# cooling.solar_metallicity = 0.02 in its used parameters (the gas 0.3 solar) cools less.
$PY - "$SNAP" "$W/g4.hdf5" <<'EOF'
import sys, h5py, shutil, numpy as np
src, dst = sys.argv[1:3]
shutil.copy(src, dst)
with h5py.File(dst, "r+") as f:
    a = f["Parameters"].attrs
    t = a["used_parameters_toml"]
    t = t.decode() if isinstance(t, bytes) else str(t)
    assert "solar_metallicity = 0.006" in t, "no solar_metallicity = 0.006 in the used parameters"
    a["used_parameters_toml"] = np.bytes_(t.replace("solar_metallicity = 0.006", "solar_metallicity = 0.02"))
EOF
run_ok profiles_zsun "$ISPH" analyze profiles "$SNAP" --filter tsc --bins 10 --center 0,0,0kpc --r200 1078kpc --out "$W/profiles_zsun.csv" --threads 1
run_ok profiles_g4 "$ISPH" analyze profiles "$W/g4.hdf5" --filter tsc --bins 10 --center 0,0,0kpc --r200 1078kpc --out "$W/profiles_g4.csv" --threads 1
run_err bad_metallicity "metallicity" "$ISPH" analyze summary "$SNAP" --metallicity 1.5 --out "$W/x.csv"
run_err bad_cold_t "cold-temperature" "$ISPH" analyze summary "$SNAP" --cold-temperature -3 --out "$W/x.csv"

$PY - "$W" "$SNAP" <<'EOF' || fails=$((fails + 1))
import sys, h5py, numpy as np
W, snap = sys.argv[1:3]
def csv(path):
    p, head, rows = {}, None, []
    for line in open(path):
        line = line.rstrip("\n")
        if line.startswith("#"):
            if " = " in line: k, v = line[2:].split(" = ", 1); p[k] = v
            continue
        if head is None: head = [h.split(" [")[0] for h in line.split(",")]; continue
        rows.append([float(x) for x in line.split(",")])
    a = np.array(rows)
    return {n: a[:, i] for i, n in enumerate(head)}, p
bad = 0
def check(ok, what):
    global bad
    print(("ok   " if ok else "FAIL ") + what); bad += not ok
s, ps = csv(W + "/summary.csv")
f = h5py.File(snap, "r")
h = float(f["Parameters"].attrs.get("HubbleParam", 0.7)) if "HubbleParam" in f["Parameters"].attrs else 0.7
h = 0.7  # run.hubble of examples/cluster_demo.toml (kpc/h, 1e10 Msun/h)
xs, ms = f["PartType4/Coordinates"][:] / h, f["PartType4/Masses"][:] * 1e10 / h
xg, mg = f["PartType0/Coordinates"][:] / h, f["PartType0/Masses"][:] * 1e10 / h
c = np.array([s["centre_x"][0], s["centre_y"][0], s["centre_z"][0]])
r500 = s["r500"][0]
ins = np.linalg.norm(xs - c, axis=1) < r500
check(abs(s["r200"][0] / 1078.35 - 1) < 0.01, "r200 = %.2f kpc (gas-only cluster: 1078.35; the NFW tracers are in M200)" % s["r200"][0])
check(s["n_star_500"][0] == ins.sum() and 140 <= ins.sum() <= 150, "stars within r500: %d (direct %d)" % (s["n_star_500"][0], ins.sum()))
check(abs(s["m_star_500"][0] / ms[ins].sum() - 1) < 1e-6, "M_star(<r500) %.6g = direct sum %.6g Msun" % (s["m_star_500"][0], ms[ins].sum()))
gin = np.linalg.norm(xg - c, axis=1) < r500
check(abs(s["m_gas_500"][0] / mg[gin].sum() - 1) < 1e-6, "M_gas(<r500) %.6g = direct sum %.6g Msun" % (s["m_gas_500"][0], mg[gin].sum()))
check(abs(s["f_star_500"][0] - ms[ins].sum() / s["m500"][0]) < 1e-9, "f_star_500 = M_star / M500 = %.4g" % s["f_star_500"][0])
check(np.isfinite(s["S0"][0]) and s["S0"][0] > 0 and s["cool_core"][0] == (1 if s["S0"][0] < 60 else 0),
      "S0 = %.4g keV cm^2, cool_core = %d" % (s["S0"][0], s["cool_core"][0]))
check(ps["metallicity"].startswith("the file's per-particle"), "provenance metallicity: " + ps["metallicity"])
p, pp = csv(W + "/profiles.csv")
check(all(k in p for k in ("Gamma_c_cgs", "t_cool_Gyr", "S")), "profiles.csv has Gamma_c_cgs, t_cool_Gyr, S")
check(np.all(p["Gamma_c_cgs"][:5] > 0) and np.all(np.isfinite(p["t_cool_Gyr"][:5])), "inner Gamma_c > 0, t_cool finite")
q, pq = csv(W + "/profiles_noz.csv"); q0, pq0 = csv(W + "/profiles_noz0.csv")
check(pq["metallicity"].startswith("no gas metallicity in the file: Z = 0.006"), "provenance: " + pq["metallicity"])
check(np.allclose(q["Gamma_c_cgs"], p["Gamma_c_cgs"], rtol=1e-9), "Z = 0.006 for all = the file's Z = 0.006: same Gamma_c")
check(np.all(q0["Gamma_c_cgs"][:5] < q["Gamma_c_cgs"][:5]), "primordial default (Z = 0) cools less than Z = 0.006")
a, pa = csv(W + "/profiles_zsun.csv"); b, pb = csv(W + "/profiles_g4.csv")
check("Z_sun = 0.006" in pa["cooling"] and "Z_sun = 0.02" in pb["cooling"], "Z_sun: the run's 0.006, 0.02 in the copy")
check(np.allclose(a["rho"], b["rho"], rtol=1e-9), "same gas in both files")
rat = a["Gamma_c_cgs"][:5] / b["Gamma_c_cgs"][:5]
check(np.all(rat > 1.1), "solar vs 0.3 solar: Gamma_c ratio %s" % np.round(rat, 3))
sys.exit(1 if bad else 0)
EOF
[ $fails -eq 0 ] && echo "test_cli_radiative_summary: all checks passed" || { echo "test_cli_radiative_summary: $fails failure(s)"; exit 1; }

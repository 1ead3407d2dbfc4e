#!/usr/bin/env bash
# Star particles and gas metallicity through `isph run` (issue 10, storage side): GADGET-layout ICs
# with PartType4 (StellarFormationTime, Metallicity; InitialMass absent -> Masses) and a gas
# Metallicity run with self-gravity; the snapshots keep every star and gas field, and a restart
# from the middle snapshot writes a final snapshot equal to the continuous run's, dataset by
# dataset (bit for bit); a negative gas Metallicity in the ICs is an error naming the dataset.
# Usage: test_cli_stars.sh ISPH_BINARY WORK_DIR [SOURCE_DIR]
set -u
ISPH=$1
W=$2/cli_stars
PY=/usr/bin/python3
rm -rf "$W" && mkdir -p "$W"
source "$(dirname "${BASH_SOURCE[0]}")/cli_checks.sh"  # pass, fail, run_ok, run_err
# ICs: a Gaussian ball of 512 gas, 256 DM and 64 star particles (G = 1 units).
make_ics() {  # make_ics PATH GAS_Z
  $PY - "$1" "$2" <<'EOF2'
import sys, h5py, numpy as np
path, z = sys.argv[1], float(sys.argv[2])
rng = np.random.default_rng(1)
counts = {0: 512, 1: 256, 4: 64}
with h5py.File(path, "w") as f:
    h = f.create_group("Header")
    n = np.array([counts.get(k, 0) for k in range(6)], dtype=np.uint64)
    h.attrs["NumPart_ThisFile"] = n; h.attrs["NumPart_Total"] = n
    h.attrs["MassTable"] = np.zeros(6); h.attrs["BoxSize"] = 0.0; h.attrs["Time"] = 0.0
    h.attrs["NumFilesPerSnapshot"] = 1
    pid = 1
    for k, nk in counts.items():
        g = f.create_group(f"PartType{k}")
        g["Coordinates"] = rng.normal(size=(nk, 3)); g["Velocities"] = 0.1 * rng.normal(size=(nk, 3))
        g["Masses"] = np.full(nk, 1.0 / 832); g["ParticleIDs"] = np.arange(pid, pid + nk, dtype=np.uint64); pid += nk
        if k == 0:
            g["InternalEnergy"] = np.full(nk, 0.05); g["Metallicity"] = np.full(nk, z)
        if k == 4:
            g["StellarFormationTime"] = -rng.uniform(size=nk); g["Metallicity"] = np.full(nk, 0.02)
EOF2
}
make_ics "$W/ics.hdf5" 0.01
cat > "$W/run.toml" <<EOF2
[run]
t_end = 0.2
[ics]
file = "$W/ics.hdf5"
[gravity]
enabled = true
softening = "fixed"
softening_length = 0.05
[integrator]
dt_max = 0.05
[output]
dir = "$W/run"
snapshot_interval = 0.1
EOF2
run_ok run "$ISPH" run "$W/run.toml" --quiet
run_ok restart "$ISPH" run "$W/run.toml" --quiet --restart "$W/run/snapshot_001.hdf5" --set output.dir="$W/restart"
if $PY - "$W" <<'EOF2'; then pass "star and gas radiative fields kept; restart bit-identical"; else fail "fields or restart"; fi
import sys, h5py, numpy as np
W = sys.argv[1]
ics = h5py.File(f"{W}/ics.hdf5", "r")
a = h5py.File(f"{W}/run/snapshot_002.hdf5", "r"); b = h5py.File(f"{W}/restart/snapshot_002.hdf5", "r")
s4 = np.argsort(a["PartType4/ParticleIDs"][()])
assert np.array_equal(a["PartType4/StellarFormationTime"][()][s4], ics["PartType4/StellarFormationTime"][()])
assert np.all(a["PartType4/Metallicity"][()] == 0.02) and np.all(a["PartType0/Metallicity"][()] == 0.01)
assert np.all(a["PartType4/InitialMass"][()] == 1.0 / 832)  # default: Masses
assert a["Header"].attrs["Flag_StellarAge"] == 1
diff = [f"{g}/{k}" for g in ("PartType0", "PartType1", "PartType4") for k in a[g]
        if not np.array_equal(a[g][k][()], b[g][k][()])]
assert not diff, diff
assert set(a["PartType4"].keys()) == set(b["PartType4"].keys())
print(f"{len(a['PartType4/Masses'])} stars, {sum(len(a[g]) for g in ('PartType0', 'PartType1', 'PartType4'))} datasets equal after the restart")
EOF2
make_ics "$W/bad.hdf5" -0.5
run_err bad_metallicity "PartType0/Metallicity" "$ISPH" run "$W/run.toml" --quiet --set ics.file="$W/bad.hdf5" --set output.dir="$W/bad"
[ "$fails" -eq 0 ] && echo "all passed" || { echo "$fails failed"; exit 1; }

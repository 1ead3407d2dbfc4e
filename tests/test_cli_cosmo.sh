#!/bin/bash
# `isph ics box` and `isph zoom` end to end: a small box from an example config, a bad --set
# (exit 2, message naming the key), and a zoom of the test_zoom fixture's parent and halo.
set -euo pipefail
isph=$1; bin=$2; src=$3
out=$bin/test_cli_cosmo
rm -rf "$out"; mkdir -p "$out"
"$isph" ics box "$src/examples/box_400.toml" --set box.n=16 --set box.gas=true --out "$out/box.hdf5" | tee "$out/box.log"
grep -q "16^3 gas + DM" "$out/box.log"
test -s "$out/box.hdf5"
set +e
"$isph" ics box "$src/examples/box_400.toml" --set box.lpt=3 --out "$out/bad.hdf5" 2> "$out/bad.err"
rc=$?
set -e
test $rc -eq 2
grep -q "box.lpt" "$out/bad.err"
test ! -e "$out/bad.hdf5"
z=$bin/test_zoom_fixture
cat > "$out/zoom.toml" <<EOT
[zoom]
parent_ics = "$z/parent_ics.hdf5"
parent_snapshot = "$z/parent_z0.hdf5"
halos = "$z/halos.hdf5"
n_lattice = 16
EOT
"$isph" zoom "$out/zoom.toml" --halo 0 --out "$out/zoom.hdf5" | tee "$out/zoom.log"
grep -q "N_L = 16" "$out/zoom.log"
test -s "$out/zoom.hdf5"
set +e
"$isph" zoom "$out/zoom.toml" --halo 7 --out "$out/zoom7.hdf5" 2> "$out/zoom7.err"
rc=$?
set -e
test $rc -ne 0
grep -q "halo index 7 does not exist" "$out/zoom7.err"
echo "test_cli_cosmo: ok"

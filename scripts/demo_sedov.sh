#!/usr/bin/env bash
# The Sedov-Taylor blast with ISPH, then its measured shock radius against the Sedov-Taylor value.
set -euo pipefail
BUILD=${1:-build}
OUT=out/demo-sedov
"$BUILD/isph" run examples/sedov.toml --set output.dir=$OUT --set output.log_interval=100 --set ics.resolution=48
/usr/bin/python3 scripts/sedov_report.py $OUT

#!/usr/bin/env bash
# The default main job (README): until the analysis demo exists, the Sedov blast.
set -euo pipefail
BUILD=${1:-build}
"$BUILD/isph" run examples/sedov.toml --set output.dir=out/demo-sedov

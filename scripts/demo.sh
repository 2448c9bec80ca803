#!/bin/sh
# The main job: install what is missing, build, and sweep the paper's second
# example (paper2) into a hex mesh with its quality report:
#   $SWEEPLS_DEMO_DIR (default build/demo)/paper2.vol           the volume
#   $SWEEPLS_DEMO_DIR/paper2.vtk           the mesh (f_shape, shape as cell data)
#   $SWEEPLS_DEMO_DIR/paper2-quality.json  the quality summary
# Extra arguments go to `sweepls sweep` (e.g. --functional F, --mode advancing).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${SWEEPLS_BUILD_DIR:-$ROOT/build}
OUT=${SWEEPLS_DEMO_DIR:-$BUILD/demo}
"$ROOT/scripts/setup.sh" >&2
"$ROOT/scripts/build.sh" >&2
"$BUILD/sweepls" devices >&2 || true
mkdir -p "$OUT"
"$BUILD/sweepls" gen paper2 -o "$OUT/paper2.vol"
"$BUILD/sweepls" sweep "$OUT/paper2.vol" -o "$OUT/paper2.vtk" --quality-json "$OUT/paper2-quality.json" "$@"
echo "demo: wrote $OUT/paper2.vtk and $OUT/paper2-quality.json" >&2

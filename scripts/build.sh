#!/bin/sh
# Configures and builds sweepls (Release) in $SWEEPLS_BUILD_DIR (default build/).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${SWEEPLS_BUILD_DIR:-$ROOT/build}
JOBS=${SWEEPLS_JOBS:-$(nproc 2>/dev/null || echo 2)}
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release
cmake --build "$BUILD" -j "$JOBS"

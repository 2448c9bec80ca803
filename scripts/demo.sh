#!/bin/sh
# The main job: install what is missing, build, and run `sweepls project` on
# the built-in sample batch (JSON Lines on stdout).
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${SWEEPLS_BUILD_DIR:-$ROOT/build}
"$ROOT/scripts/setup.sh" >&2
"$ROOT/scripts/build.sh" >&2
"$BUILD/sweepls" devices >&2 || true
exec "$BUILD/sweepls" project "$@"

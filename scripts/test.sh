#!/bin/sh
# Installs what is missing, builds, and runs the whole ctest suite.
# Exits non-zero when any test fails.  Under CI (CI=true) an OpenCL device
# is required and no test labelled opencl may be skipped.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD=${SWEEPLS_BUILD_DIR:-$ROOT/build}
JOBS=${SWEEPLS_JOBS:-$(nproc 2>/dev/null || echo 2)}
# The tests also cross-check against other programs: meshio, VTK's
# vtkMeshQuality (Verdict) and gmsh read what sweepls writes.
"$ROOT/scripts/setup.sh" python3-numpy python3-meshio python3-vtk9 gmsh
"$ROOT/scripts/build.sh"
if [ "${CI:-}" = "true" ]; then
  ndev=$(clinfo -l 2>/dev/null | grep -c 'Device #' || true)
  if [ "$ndev" -eq 0 ]; then
    echo "test: CI=true but clinfo shows no OpenCL device; the opencl tests would be skipped" >&2
    clinfo -l >&2 || true
    exit 1
  fi
  echo "test: $ndev OpenCL device(s)"
fi
LOG="$BUILD/ctest-output.log"
RCFILE="$BUILD/ctest-rc"
rm -f "$RCFILE"
# POSIX sh has no pipefail: ctest's status goes through a file.
{
  set +e
  (cd "$BUILD" && ctest --output-on-failure -j "$JOBS" "$@")
  echo $? >"$RCFILE"
} 2>&1 | tee "$LOG"
rc=$(cat "$RCFILE" 2>/dev/null || echo 1)
if [ "$rc" -ne 0 ]; then
  echo "test: ctest failed (exit $rc)" >&2
  exit "$rc"
fi
if [ "${CI:-}" = "true" ]; then
  # The opencl-labelled tests exit 77 (skipped) without a device: in CI they must have run.
  skipped=""
  for t in $(cd "$BUILD" && ctest -N -L opencl | sed -n 's/^ *Test *#[0-9]*: *//p'); do
    if grep -q " $t \.* *\*\*\*Skipped" "$LOG"; then
      skipped="$skipped $t"
    fi
  done
  if [ -n "$skipped" ]; then
    echo "test: CI=true but these OpenCL tests were skipped:$skipped" >&2
    exit 1
  fi
fi
if grep -q 'No tests were found' "$LOG"; then
  echo "test: no tests found" >&2
  exit 1
fi
echo "test: all tests passed"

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
# Hardening (issue 4): clang + compiler-rt for the libFuzzer targets,
# valgrind for the memcheck test; oclgrind (issue 9) for the kernels under
# a strict OpenCL simulator.
# The Python package's tests (tests/python): pytest, matplotlib for the
# report's pictures, chromium to look at the report, python3-venv and git
# for the pip install from a clean clone (scikit-build-core from PyPI);
# python3-gmsh builds the models of tests/model and test_sweep_models.py.
# MPI (issue 10): Open MPI's compiler wrappers and mpirun, so that the CLI
# is built with MPI (SWEEPLS_MPI=AUTO finds it) and test_mpi runs.
# clang-format (14 in bookworm) checks the sources' format (test_format).
"$ROOT/scripts/setup.sh" python3-numpy python3-meshio python3-vtk9 gmsh clang libclang-rt-14-dev valgrind oclgrind \
  python3-pytest python3-matplotlib python3-venv git chromium python3-gmsh openmpi-bin libopenmpi-dev clang-format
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
  # The opencl-labelled tests exit 77 (skipped) without a device, the
  # mpi-labelled ones without MPI (a CLI built without it, no mpirun), the
  # format check without clang-format 14: in CI they must have run.
  for label in opencl mpi format; do
    skipped=""
    for t in $(cd "$BUILD" && ctest -N -L "$label" | sed -n 's/^ *Test *#[0-9]*: *//p'); do
      if grep -q " $t \.* *\*\*\*Skipped" "$LOG"; then
        skipped="$skipped $t"
      fi
    done
    if [ -n "$skipped" ]; then
      echo "test: CI=true but these $label tests were skipped:$skipped" >&2
      exit 1
    fi
  done
  if grep -q " test_valgrind \.* *\*\*\*Skipped" "$LOG"; then
    echo "test: CI=true but test_valgrind was skipped (no valgrind?)" >&2
    exit 1
  fi
fi
if grep -q 'No tests were found' "$LOG"; then
  echo "test: no tests found" >&2
  exit 1
fi

# ---- hardening: ASan + UBSan suite, short fuzz runs (README "Hardening") ----
# SWEEPLS_HARDENING=0 skips this part; it is skipped too when ctest was
# given arguments (a selection of tests).
if [ "${SWEEPLS_HARDENING:-1}" != 0 ] && [ $# -eq 0 ]; then
  ASAN_BUILD=${SWEEPLS_ASAN_BUILD_DIR:-$BUILD-asan}
  FUZZ_BUILD=${SWEEPLS_FUZZ_BUILD_DIR:-$BUILD-fuzz}
  FUZZ_SECONDS=${SWEEPLS_FUZZ_SECONDS:-30}
  echo "test: ASan + UBSan build of the library, CLI and tests in $ASAN_BUILD"
  cmake -S "$ROOT" -B "$ASAN_BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSWEEPLS_SANITIZE=ON \
    -DSWEEPLS_BUILD_BENCH=OFF -DSWEEPLS_BUILD_SHARED=OFF >/dev/null
  cmake --build "$ASAN_BUILD" -j "$JOBS" >"$ASAN_BUILD/build.log" 2>&1 || {
    tail -40 "$ASAN_BUILD/build.log" >&2; echo "test: the sanitizer build failed" >&2; exit 1; }
  # PoCL runs under ASan, so the opencl tests run in this build too: the
  # whole suite but test_valgrind (not built here) and test_install (an
  # outside consumer of the installed library, not built with -fsanitize;
  # the main suite runs it).  Leak detection is on; the suppressions cover
  # only LLVM's and PoCL's own allocations (the kernel compiler in-process).
  (cd "$ASAN_BUILD" && ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} \
    LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$ROOT/tests/sanitizers/lsan.supp:print_suppressions=0} \
    UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1} \
    ctest --output-on-failure -j "$JOBS" -E '^test_install$') || { echo "test: the sanitizer suite failed" >&2; exit 1; }
  echo "test: libFuzzer targets (clang) in $FUZZ_BUILD, ${FUZZ_SECONDS}s each"
  cmake -S "$ROOT" -B "$FUZZ_BUILD" -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSWEEPLS_FUZZ=ON \
    -DSWEEPLS_BUILD_TESTS=OFF -DSWEEPLS_BUILD_BENCH=OFF -DSWEEPLS_BUILD_SHARED=OFF >/dev/null
  cmake --build "$FUZZ_BUILD" -j "$JOBS" --target fuzz_batch fuzz_volume fuzz_vtk fuzz_msh \
    >"$FUZZ_BUILD/build.log" 2>&1 || { tail -40 "$FUZZ_BUILD/build.log" >&2; echo "test: the fuzz build failed" >&2; exit 1; }
  for t in batch volume vtk msh; do
    work="$FUZZ_BUILD/run-$t"
    rm -rf "$work" && mkdir -p "$work/corpus"
    # new inputs go to the scratch corpus, tests/corpus/ is only read;
    # a header trusted for an allocation shows as a malloc over 256 MB.
    if ! (cd "$work" && "$FUZZ_BUILD/fuzz_$t" -max_total_time="$FUZZ_SECONDS" -malloc_limit_mb=256 \
          -dict="$ROOT/tests/fuzz/$t.dict" \
          -rss_limit_mb=1024 -print_final_stats=1 corpus "$ROOT/tests/corpus/$t" >"$work/log" 2>&1); then
      tail -60 "$work/log" >&2
      echo "test: fuzz_$t found a crash (inputs in $work: crash-*, leak-*, oom-*)" >&2
      exit 1
    fi
    echo "test: fuzz_$t: $(sed -n 's/^stat::number_of_executed_units: *//p' "$work/log") executions, no crash"
  done
  # every kernel under oclgrind --check-api --data-races: any report fails
  echo "test: the OpenCL paths of the CLI under oclgrind (tests/oclgrind/run_oclgrind.sh)"
  set +e
  sh "$ROOT/tests/oclgrind/run_oclgrind.sh" "$BUILD/sweepls" "$ROOT/tests/data" "$BUILD/oclgrind_work"
  rc=$?
  set -e
  if [ "$rc" -eq 77 ] && [ "${CI:-}" != "true" ]; then
    echo "test: no oclgrind: the simulator stage was skipped" >&2
  elif [ "$rc" -ne 0 ]; then
    echo "test: the oclgrind stage failed (logs in $BUILD/oclgrind_work)" >&2
    exit 1
  fi
fi
echo "test: all tests passed"

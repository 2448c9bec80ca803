#!/bin/sh
# The float fallback on a device without cl_khr_fp64 (SWEEPLS_NO_FP64=1
# makes the device count as one): double is asked for, float runs, and it
# is said exactly once, for project/check and for sweep (whose projector,
# sweep kernel and quality kernel all fall back).
# Usage: test_no_fp64.sh SWEEPLS_CLI SAMPLE_BATCH WORKDIR
set -u
CLI=$1
SAMPLE=$2
WORK=$3
rm -rf "$WORK" && mkdir -p "$WORK" || exit 1
"$CLI" devices >/dev/null 2>&1 || { echo "no OpenCL device: skipping"; exit 77; }
fail=0
export SWEEPLS_NO_FP64=1
"$CLI" check "$SAMPLE" >"$WORK/check.out" 2>"$WORK/check.err"
rc=$?
[ "$rc" -eq 0 ] || { echo "check exited $rc"; cat "$WORK/check.out" "$WORK/check.err"; fail=1; }
grep -q "(float) against the reference" "$WORK/check.out" || { echo "check did not run in float"; fail=1; }
n=$(grep -c "no cl_khr_fp64" "$WORK/check.err")
[ "$n" -eq 1 ] || { echo "check: the fallback was said $n times, not once"; cat "$WORK/check.err"; fail=1; }
"$CLI" sweep --backend opencl --gen paper2 -o "$WORK/p2.vtk" >"$WORK/sweep.out" 2>"$WORK/sweep.err"
rc=$?
[ "$rc" -eq 0 ] || { echo "sweep exited $rc"; cat "$WORK/sweep.err"; fail=1; }
grep -q "backend opencl (float)" "$WORK/sweep.out" || { echo "sweep did not run in float"; fail=1; }
grep -q "inverted (f_shape = 0) 0" "$WORK/sweep.out" || { echo "sweep in float inverted hexes"; fail=1; }
n=$(grep -c "no cl_khr_fp64" "$WORK/sweep.err")
[ "$n" -eq 1 ] || { echo "sweep: the fallback was said $n times, not once"; cat "$WORK/sweep.err"; fail=1; }
[ -s "$WORK/p2.vtk" ] || { echo "sweep wrote no mesh"; fail=1; }
[ "$fail" -eq 0 ] && echo "no-fp64 fallback: ok"
exit "$fail"

#!/bin/sh
# CLI tests that need an OpenCL device: exit 77 (skipped) when there is none.
# usage: test_cli_opencl.sh SWEEPLS JSONL_LINT DATA_DIR WORK_DIR
set -u
. "$(dirname "$0")/cli_lib.sh"

if ! "$SWEEPLS" devices >"$WORK/devices" 2>&1; then
  echo "no OpenCL device: skipped"
  cat "$WORK/devices"
  exit 77
fi
cat "$WORK/devices"
contains "$WORK/devices" '^index'
contains "$WORK/devices" '^0 '
contains "$WORK/devices" 'GiB'

# project on the OpenCL backend: same problems, same cases as the reference
run 0 "$SWEEPLS" project --backend reference && cp "$WORK/out" "$WORK/ref.jsonl"
if run 0 "$SWEEPLS" project --backend opencl; then
  "$LINT" --lines 5 <"$WORK/out" || fail "opencl output is not 5 JSON lines"
  for p in square-lift:3b saddle-rigid:3a square-hole:3b flatten:3b far-hexagon:3b; do
    contains "$WORK/out" "^{\"problem\":\"${p%%:*}\",\"status\":\"ok\",\"case\":\"${p##*:}\","
  done
fi
run 0 "$SWEEPLS" project --backend opencl --device 0 --precision float &&
  { "$LINT" --lines 5 <"$WORK/out" || fail "float output is not 5 JSON lines"; }
run 1 "$SWEEPLS" project --backend opencl "$DATA/statuses.batch" &&
  { cmp -s "$WORK/out" /dev/null && fail "no output for statuses.batch"; }
run 2 "$SWEEPLS" project --backend opencl --device 9999

# kernels that do not build: auto falls back with exactly one warning
mkdir -p "$WORK/nokernels"
if run 0 env SWEEPLS_KERNEL_DIR="$WORK/nokernels" "$SWEEPLS" project; then
  cmp -s "$WORK/out" "$WORK/ref.jsonl" || fail "fallback output differs from the reference"
  [ "$(wc -l <"$WORK/err")" -eq 1 ] || fail "fallback: expected one stderr line, got: $(cat "$WORK/err")"
  contains "$WORK/err" '^sweepls: warning: OpenCL backend unavailable (the kernels did not build'
fi
run 2 env SWEEPLS_KERNEL_DIR="$WORK/nokernels" "$SWEEPLS" project --backend opencl -o "$WORK/x.jsonl"
[ -e "$WORK/x.jsonl" ] && fail "-o created its file although the kernels did not build"

# check: both backends agree within the documented tolerances
for fn in H F G H-user; do
  run 0 "$SWEEPLS" check --functional "$fn" && contains "$WORK/out" '^result: PASS'
done
run 0 "$SWEEPLS" check --precision float && contains "$WORK/out" '^result: PASS'
# near-planar caps, w3/w1 down to 1e-5: still within the double tolerance
for fn in H F G H-user; do
  run 0 "$SWEEPLS" check --functional "$fn" "$DATA/near_planar.batch" && contains "$WORK/out" '^result: PASS'
done
run 0 "$SWEEPLS" check "$DATA/statuses.batch" && contains "$WORK/out" '^status mismatches: 0'
cat "$WORK/out"
# an impossible tolerance must fail (the check can fail)
run 1 "$SWEEPLS" check --tol 1e-300 && contains "$WORK/out" '^result: FAIL'

if [ "$fails" -ne 0 ]; then
  echo "$fails CLI OpenCL check(s) failed" >&2
  exit 1
fi
echo "test_cli_opencl: all checks passed"
exit 0

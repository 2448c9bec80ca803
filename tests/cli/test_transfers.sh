#!/bin/sh
# The projector's transfer paths and segment shapes against the reference
# (issue 9): pipelined chunks (two buffer sets, three queues, pinned
# staging, the float shift on the host) and zero-copy (the caller's arrays
# in place, float shifted on the device), the smallest and largest
# segments (problems spanning several work-groups, the clamped tail
# kernels), and a memory cap that makes several chunks; every combination
# must pass `sweepls check` on a batch of every kind (tests/oclgrind/
# make_mix.py), and in double the chunked pipeline must give the same bits
# as one zero-copy chunk (chunks do not change per-problem arithmetic).
# Usage: test_transfers.sh SWEEPLS_CLI MAKE_MIX WORKDIR
set -u
CLI=$1 MIX=$2 WORK=$3
rm -rf "$WORK" && mkdir -p "$WORK" || exit 1
"$CLI" devices 2>/dev/null | grep -q '^[0-9]' || { echo "no OpenCL device: skipping"; exit 77; }
/usr/bin/python3 "$MIX" "$WORK/mix.batch" || exit 1
fail=0 n=0
for tr in pipeline zero-copy; do
  for lanes in 8 64; do
    for cap in "" 160k; do
      for prec in double float; do
        for fn in H G H-user; do
          n=$((n + 1))
          if ! env SWEEPLS_TRANSFER=$tr SWEEPLS_SEG_LANES=$lanes SWEEPLS_DEVICE_MEM_CAP=$cap \
               "$CLI" check --functional $fn --precision $prec "$WORK/mix.batch" >"$WORK/check.out" 2>&1; then
            echo "FAIL: check $fn $prec, SWEEPLS_TRANSFER=$tr SWEEPLS_SEG_LANES=$lanes SWEEPLS_DEVICE_MEM_CAP=$cap"
            tail -5 "$WORK/check.out"
            fail=1
          fi
        done
      done
    done
  done
done
SWEEPLS_TRANSFER=zero-copy "$CLI" project --backend opencl -o "$WORK/zc.jsonl" "$WORK/mix.batch" 2>/dev/null
SWEEPLS_TRANSFER=pipeline SWEEPLS_DEVICE_MEM_CAP=120k SWEEPLS_VERBOSE=1 \
  "$CLI" project --backend opencl -o "$WORK/pl.jsonl" "$WORK/mix.batch" 2>"$WORK/pl.err"
grep -q "chunks (budget .*pipelined)" "$WORK/pl.err" || { echo "FAIL: the capped pipeline made one chunk"; fail=1; }
cmp -s "$WORK/zc.jsonl" "$WORK/pl.jsonl" || { echo "FAIL: pipelined chunks differ from one zero-copy chunk"; fail=1; }
[ "$fail" -eq 0 ] && echo "transfers: $n checks against the reference passed; pipelined chunks = zero-copy, bit for bit"
exit "$fail"

#!/bin/sh
# Every kernel under a strict OpenCL simulator (issue 9): the CLI's OpenCL
# paths run under Debian's oclgrind with --check-api --data-races, and any
# report (an invalid access, a race, an API error) fails the run.
# (--uninitialized crashes oclgrind 21.10 itself, so it is left out.)
# usage: run_oclgrind.sh SWEEPLS DATA_DIR WORK_DIR
#   project: a batch of every kind (tests/oclgrind/make_mix.py: m from 3 to
#   300 around the segment sizes, holes, planar, far from the origin, bad
#   values) with every functional, double and float, both transfer paths
#   (pipelined chunks and zero-copy; the simulator's device has its own
#   memory, so the default is the pipeline), the smallest segments (so that
#   problems span several work-groups and the clamped tail kernels run) and
#   a memory cap that makes several chunks; sweep: paper2 and a bulk set,
#   caps and advancing, with and without correction, double and float (the
#   sweep and quality kernels).
# Exit 77 without oclgrind; 0 when every run is clean.
set -u
SWEEPLS=$1 DATA=$2 WORK=$3
HERE=$(cd "$(dirname "$0")" && pwd)
if ! command -v oclgrind >/dev/null 2>&1; then
  echo "run_oclgrind: no oclgrind (Debian package oclgrind)"
  exit 77
fi
rm -rf "$WORK" && mkdir -p "$WORK" || exit 1
/usr/bin/python3 "$HERE/make_mix.py" "$WORK/mix.batch" || exit 1
"$SWEEPLS" gen bulk --count 3 --res 3 --layers 3 -o "$WORK/bulk.vol" || exit 1
runs=0 fails=0
# og NAME WANT_RC [VAR=VALUE ...] -- SWEEPLS_ARGS...
og() {
  name=$1 want=$2
  shift 2
  set -- "$@"
  envs=""
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do
    envs="$envs $1"
    shift
  done
  shift
  runs=$((runs + 1))
  # shellcheck disable=SC2086
  env $envs oclgrind --check-api --data-races --log "$WORK/$name.log" "$SWEEPLS" "$@" >"$WORK/$name.out" 2>"$WORK/$name.err"
  rc=$?
  if [ "$rc" -ne "$want" ]; then
    echo "FAIL: $name: exit $rc, expected $want ($envs sweepls $*)"
    sed 's/^/  | /' "$WORK/$name.err" | head -5
    fails=$((fails + 1))
  elif [ -s "$WORK/$name.log" ]; then
    echo "FAIL: $name: oclgrind reported ($envs sweepls $*):"
    sed 's/^/  | /' "$WORK/$name.log" | head -20
    fails=$((fails + 1))
  fi
}
for fn in H F G H-user; do
  for prec in double float; do
    for tr in pipeline zero-copy; do
      og "project-$fn-$prec-$tr" 1 SWEEPLS_TRANSFER=$tr SWEEPLS_SEG_LANES=8 -- \
        project --backend opencl --functional "$fn" --precision "$prec" -o "$WORK/p.jsonl" "$WORK/mix.batch"
    done
  done
done
og project-chunks 1 SWEEPLS_DEVICE_MEM_CAP=160k -- project --backend opencl -o "$WORK/p.jsonl" "$WORK/mix.batch"
og project-sample 0 -- project --backend opencl -o "$WORK/p.jsonl" "$DATA/sample.batch"
for mode in caps advancing; do
  for corr in on off; do
    for prec in double float; do
      og "sweep-$mode-$corr-$prec" 0 -- sweep --backend opencl --gen paper2 --mode "$mode" --correction "$corr" \
        --precision "$prec" -o "$WORK/s.vtk"
    done
  done
  og "sweep-bulk-$mode" 0 SWEEPLS_DEVICE_MEM_CAP=256k -- sweep --backend opencl --mode "$mode" -o "$WORK/b.msh" "$WORK/bulk.vol"
done
echo "run_oclgrind: $runs runs under oclgrind --check-api --data-races, $fails failure(s)"
[ "$fails" -eq 0 ]

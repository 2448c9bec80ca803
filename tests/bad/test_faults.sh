#!/bin/sh
# Nothing lost, and OpenCL faults (issue 4).
# usage: test_faults.sh SWEEPLS BAD_DIR KERNEL_DIR WORK_DIR
# 1. Nothing lost: ten_one_bad.batch (problem p6 has a NaN) gives exit 1,
#    p6 bad_value, and the nine good maps, equal to the same problems run
#    alone and to the exact rigid maps they were made with; both backends.
# 2. OpenCL faults, for project and sweep: no platform (the ocl-icd loader
#    pointed at an empty vendor folder), kernels that do not build
#    (SWEEPLS_KERNEL_DIR with a broken copy), a device memory cap too small
#    for one problem (SWEEPLS_DEVICE_MEM_CAP=1k).  --backend auto: a warning
#    and output identical to --backend reference; --backend opencl: exit 2
#    and nothing under the -o name.
# 3. A moderate cap (64k) makes a big batch and a bulk sweep run in chunks,
#    with the same output as without the cap.
# The parts that need a device exit 77 when there is none (after part 1's
# reference half and the no-platform checks have run).
set -u
SWEEPLS=$1 BAD=$2 KDIR=$3 WORK=$4
rm -rf "$WORK"
mkdir -p "$WORK/o" "$WORK/novendors" "$WORK/badk" || exit 1
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
have_device=0
"$SWEEPLS" devices 2>/dev/null | grep -q '^[0-9]' && have_device=1
# run WANT_RC OUT CMD...: stdout to $WORK/stdout, stderr to $WORK/stderr
run() {
  want=$1; shift
  "$@" >"$WORK/stdout" 2>"$WORK/stderr"
  got=$?
  if [ "$got" -ne "$want" ]; then
    fail "'$*' exited $got, expected $want"; sed 's/^/  | /' "$WORK/stderr" | grep -v 'prof:' | head -5
    return 1
  fi
  return 0
}
has() { grep -qF -- "$2" "$1" || { fail "$1 lacks \"$2\""; sed 's/^/  | /' "$1" | head -5; }; }
empty_o() { [ -z "$(ls -A "$WORK/o")" ] || fail "$1: files left under -o: $(ls -A "$WORK/o")"; rm -f "$WORK/o"/*; }

# ---- 1. nothing lost --------------------------------------------------
alone() { # BACKEND: each good problem alone, concatenated
  for p in p0 p1 p2 p3 p4 p5 p7 p8 p9; do
    awk -v p="$p" 'NR == 1 { print; next } $1 == "problem" { on = ($2 == p) } on' "$BAD/ten_one_bad.batch" >"$WORK/one.batch"
    "$SWEEPLS" project --backend "$1" "$WORK/one.batch" 2>/dev/null || return 1
  done
}
for be in reference opencl; do
  [ $be = opencl ] && [ $have_device -eq 0 ] && continue
  run 1 "$SWEEPLS" project --backend $be -o "$WORK/o/ten.jsonl" "$BAD/ten_one_bad.batch" || continue
  [ "$(wc -l <"$WORK/o/ten.jsonl")" -eq 10 ] || fail "$be: ten problems gave $(wc -l <"$WORK/o/ten.jsonl") lines"
  [ "$(grep -c '"status":"ok"' "$WORK/o/ten.jsonl")" -eq 9 ] || fail "$be: not nine ok lines"
  grep -q '^{"problem":"p6","status":"bad_value"' "$WORK/o/ten.jsonl" || fail "$be: p6 is not bad_value"
  alone $be >"$WORK/alone.jsonl" || fail "$be: a good problem alone failed"
  grep -v '"p6"' "$WORK/o/ten.jsonl" | cmp -s - "$WORK/alone.jsonl" ||
    fail "$be: the nine good maps differ from the same problems run alone"
  # problem p was made with y = R(0.3 p) x + (p, 0, 2), R about z, on a
  # non-planar x: H reproduces a rigid map (case 3a); 1e-12 covers the
  # rounding of O(1) data through the SVDs.
  grep -v '"p6"' "$WORK/o/ten.jsonl" | sed 's/.*"problem":"p\([0-9]\)".*"A":\[\[\([^]]*\)\],\[\([^]]*\)\],\[\([^]]*\)\]\],"t":\[\([^]]*\)\].*/\1,\2,\3,\4,\5/' |
    awk -F, -v be=$be '{ c = cos(0.3 * $1); s = sin(0.3 * $1)
      e[1] = c; e[2] = -s; e[3] = 0; e[4] = s; e[5] = c; e[6] = 0
      e[7] = 0; e[8] = 0; e[9] = 1; e[10] = $1; e[11] = 0; e[12] = 2
      for (i = 1; i <= 12; i++) { d = $(i + 1) - e[i]; if (d < 0) d = -d; if (d > m) m = d }
      n++ }
      END { printf "nothing lost (%s): %d good maps, largest difference from the exact rigid map %.3g (atol 1e-12)\n", be, n, m
            exit !(n == 9 && m <= 1e-12) }' || fail "$be: the good maps are not the rigid maps"
  rm -f "$WORK/o"/*
done

# ---- 2. faults --------------------------------------------------------
# reference outputs to compare with
"$SWEEPLS" project --backend reference -o "$WORK/ref.jsonl" "$BAD/ten_one_bad.batch" 2>/dev/null
"$SWEEPLS" sweep --backend reference --gen paper2 -o "$WORK/ref.vtk" --quality-json "$WORK/ref.q.json" >/dev/null 2>&1 ||
  fail "reference sweep of paper2"
cp "$KDIR"/*.cl "$KDIR"/*.h "$WORK/badk/" && echo 'this is not OpenCL C;' >>"$WORK/badk/common.cl"
fault() { # NAME ENV... : project and sweep under the fault
  name=$1; shift
  run 1 env "$@" "$SWEEPLS" project --backend auto -o "$WORK/o/p.jsonl" "$BAD/ten_one_bad.batch" &&
    { has "$WORK/stderr" "using the reference backend"; cmp -s "$WORK/o/p.jsonl" "$WORK/ref.jsonl" || fail "$name: project auto differs from reference"; }
  rm -f "$WORK/o"/*
  run 0 env "$@" "$SWEEPLS" sweep --backend auto --gen paper2 -o "$WORK/o/s.vtk" --quality-json "$WORK/o/s.q.json" &&
    { has "$WORK/stderr" "using the reference backend"
      cmp -s "$WORK/o/s.vtk" "$WORK/ref.vtk" || fail "$name: sweep auto mesh differs from reference"
      cmp -s "$WORK/o/s.q.json" "$WORK/ref.q.json" || fail "$name: sweep auto quality differs from reference"; }
  rm -f "$WORK/o"/*
  run 2 env "$@" "$SWEEPLS" project --backend opencl -o "$WORK/o/p.jsonl" "$BAD/ten_one_bad.batch" && has "$WORK/stderr" "$msg"
  empty_o "$name: project --backend opencl"
  run 2 env "$@" "$SWEEPLS" sweep --backend opencl --gen paper2 -o "$WORK/o/s.vtk" --quality-json "$WORK/o/s.q.json" && has "$WORK/stderr" "$msg"
  empty_o "$name: sweep --backend opencl"
  echo "fault '$name': checked"
}
msg="no OpenCL platform"
fault no-platform OCL_ICD_VENDORS="$WORK/novendors" OCL_ICD_FILENAMES=
if [ $have_device -eq 0 ]; then
  echo "no OpenCL device: the kernel-build and memory faults are skipped ($fails failure(s) so far)"
  [ "$fails" -eq 0 ] && exit 77
  exit 1
fi
msg="common.cl:$(($(wc -l <"$KDIR/common.cl") + 1)):1"
fault kernel-build SWEEPLS_KERNEL_DIR="$WORK/badk"
msg="does not fit the device memory budget of 1024 bytes"
fault memory-1k SWEEPLS_DEVICE_MEM_CAP=1k

# ---- 3. chunking under a 64k cap ---------------------------------------
awk 'NR == 1 { print; next } { b = b $0 "\n" } END { for (k = 0; k < 300; k++) { x = b; gsub(/problem p/, "problem c" k "p", x); printf "%s", x } }' \
  "$BAD/ten_one_bad.batch" >"$WORK/big.batch"
run 1 "$SWEEPLS" project --backend opencl -o "$WORK/big0.jsonl" "$WORK/big.batch"
run 1 env SWEEPLS_DEVICE_MEM_CAP=64k "$SWEEPLS" project --backend opencl -o "$WORK/big64.jsonl" "$WORK/big.batch" &&
  { cmp -s "$WORK/big0.jsonl" "$WORK/big64.jsonl" || fail "project: a 64k cap changed the results of 3000 problems"; }
"$SWEEPLS" gen bulk --count 12 --res 4 -o "$WORK/bulk.vol" || fail "gen bulk"
run 0 "$SWEEPLS" sweep --backend opencl -o "$WORK/bulk0.vtk" "$WORK/bulk.vol"
run 0 env SWEEPLS_DEVICE_MEM_CAP=64k "$SWEEPLS" sweep --backend opencl -o "$WORK/bulk64.vtk" "$WORK/bulk.vol" &&
  { cmp -s "$WORK/bulk0.vtk" "$WORK/bulk64.vtk" || fail "sweep: a 64k cap changed the bulk mesh"; }
echo "chunking under SWEEPLS_DEVICE_MEM_CAP=64k: $(grep -c . "$WORK/big64.jsonl") problems, bulk sweep of $(sed -n 's/^CELLS \([0-9]*\).*/\1/p' "$WORK/bulk64.vtk") hexes: checked"
echo "test_faults: $fails failure(s)"
[ "$fails" -eq 0 ]

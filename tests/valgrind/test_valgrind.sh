#!/bin/sh
# valgrind memcheck of the CLI (reference backend; PoCL under valgrind is
# noisy): the sample batch, a small generated volume swept to a .vtk and a
# .msh, those meshes read back by `sweepls quality`, and gmsh models (matched
# and made targets, binary, mixed with a volume file, bad ones).  Each run must
# have 0 errors and 0 bytes definitely lost.  Exit 77 without valgrind.
# usage: test_valgrind.sh SWEEPLS DATA_DIR WORK_DIR
set -u
SWEEPLS=$1 DATA=$2 WORK=$3
command -v valgrind >/dev/null 2>&1 || { echo "valgrind not installed: skipped"; exit 77; }
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
fails=0 n=0
vg() { # WANT_RC LABEL ARGS...
  want=$1 label=$2; shift 2
  n=$((n + 1))
  log=$WORK/vg$n.log
  valgrind --tool=memcheck --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite \
    --log-file="$log" "$SWEEPLS" "$@" >"$WORK/out$n" 2>"$WORK/err$n"
  rc=$?
  errs=$(sed -n 's/.*ERROR SUMMARY: \([0-9]*\) errors.*/\1/p' "$log" | tail -1)
  if grep -q 'All heap blocks were freed' "$log"; then lost=0
  else lost=$(sed -n 's/.*definitely lost: \([0-9,]*\) bytes.*/\1/p' "$log" | tr -d , | tail -1); fi
  echo "$label: exit $rc, ${errs:-?} errors, ${lost:-?} bytes definitely lost"
  if [ "$rc" -ne "$want" ] || [ "${errs:-x}" != 0 ] || [ "${lost:-x}" != 0 ]; then
    echo "FAIL: $label"; sed 's/^/  | /' "$log" | tail -30; sed 's/^/  | /' "$WORK/err$n" | tail -5
    fails=$((fails + 1))
  fi
}
vg 0 "project sample.batch" project --backend reference "$DATA/sample.batch"
vg 1 "project statuses.batch" project --backend reference "$DATA/statuses.batch"
vg 0 "project built-in sample" project --backend reference -o "$WORK/sample.jsonl"
"$SWEEPLS" gen paper2 --res 6 --layers 4 -o "$WORK/p2.vol" || { echo "FAIL: gen"; exit 1; }
vg 0 "sweep paper2 (res 6) to .vtk" sweep --backend reference -o "$WORK/p2.vtk" --quality-json "$WORK/q.json" "$WORK/p2.vol"
vg 0 "sweep --gen paper2 to .msh" sweep --backend reference --gen paper2 -o "$WORK/p2.msh"
# bounded memory: groups of one volume, spilled and written back, each format
"$SWEEPLS" gen bulk --count 3 --res 4 --layers 3 -o "$WORK/b3.vol" || { echo "FAIL: gen bulk"; exit 1; }
for ext in vtk pvtu msh; do
  vg 0 "sweep 3 volumes --memory 1k to .$ext" sweep --backend reference --memory 1k -o "$WORK/b3.$ext" "$WORK/b3.vol"
done
vg 0 "quality .vtk" quality "$WORK/p2.vtk"
vg 0 "quality .msh" quality "$WORK/p2.msh"
vg 2 "sweep bad input" sweep --backend reference "$DATA/../bad/vol_nonmanifold.vol"
# gmsh models: matched target (ASCII and binary), a made target, a mix with a volume file, a bad model
vg 0 "sweep model box.msh to .msh" sweep --backend reference -o "$WORK/box.msh" "$DATA/models/box.msh"
vg 0 "sweep model box_bin.msh + volume file to .vtu" sweep --backend reference -o "$WORK/mix.vtu" \
  "$DATA/models/box_bin.msh" "$WORK/p2.vol"
vg 0 "sweep model box_tri.msh (made cap) to .vtk" sweep --backend reference -o "$WORK/tri.vtk" "$DATA/models/box_tri.msh"
vg 0 "convert model box_tri.msh" convert --backend reference -o "$WORK/tri.vol" "$DATA/models/box_tri.msh"
vg 1 "sweep non-manifold model" sweep --backend reference "$DATA/../bad/model_nonmanifold.msh"
vg 2 "sweep truncated binary model" sweep --backend reference "$DATA/../bad/model_bin_truncated.msh"
echo "test_valgrind: $n runs, $fails failure(s)"
[ "$fails" -eq 0 ]

#!/bin/sh
# Drives tests/bad/TABLE.tsv: runs every file through its command with the
# given backend, checks the exit code and the message, checks that an
# input error (exit 2) left nothing under the -o name, and compares the
# 1e6-offset inputs against the same inputs at the origin.
# usage: run_table.sh SWEEPLS BAD_DIR WORK_DIR BACKEND
# BACKEND opencl exits 77 when there is no OpenCL device.
set -u
SWEEPLS=$1 BAD=$2 WORK=$3 BACKEND=$4
rm -rf "$WORK"
mkdir -p "$WORK/o" "$WORK/keep" || exit 1
if [ "$BACKEND" = opencl ] && ! "$SWEEPLS" devices 2>/dev/null | grep -q '^ *\[\?[0-9]'; then
  echo "no OpenCL device: skipped"
  exit 77
fi
fails=0 rows=0
tab=$(printf '\t')
while IFS="$tab" read -r file cmd want msg; do
  case $file in '#'* | '') continue ;; esac
  rows=$((rows + 1))
  case $cmd in
  project) out=$WORK/o/out.jsonl; set -- project --backend "$BACKEND" -o "$out" ;;
  sweep) out=$WORK/o/out.vtk; set -- sweep --backend "$BACKEND" -o "$out" ;;
  quality) out=$WORK/o/out.json; set -- quality --json "$out" ;;
  *) echo "FAIL: $file: unknown command '$cmd'"; fails=$((fails + 1)); continue ;;
  esac
  rm -f "$out"
  "$SWEEPLS" "$@" "$BAD/$file" >"$WORK/stdout" 2>"$WORK/stderr"
  got=$?
  [ -f "$out" ] && cat "$out" >>"$WORK/stdout"
  if [ "$got" -ne "$want" ]; then
    echo "FAIL: $file ($cmd): exit $got, expected $want"; sed 's/^/  | /' "$WORK/stderr" | head -5
    fails=$((fails + 1))
  elif ! grep -qF -- "$msg" "$WORK/stdout" "$WORK/stderr"; then
    echo "FAIL: $file ($cmd): message lacks \"$msg\""; head -c 600 "$WORK/stderr" "$WORK/stdout" | sed 's/^/  | /'
    fails=$((fails + 1))
  elif [ "$want" -eq 2 ] && [ -n "$(ls -A "$WORK/o")" ]; then
    echo "FAIL: $file ($cmd): files left after an input error: $(ls -A "$WORK/o")"
    fails=$((fails + 1))
  fi
  # keep the valid outputs the offset comparison needs
  case $file in *offset*) cp "$out" "$WORK/keep/$file.out" ;; esac
  rm -f "$out"
done <"$BAD/TABLE.tsv"
# 1e6 offsets, 1e-3 features: the same maps as at the origin.  Input
# coordinates near 1e6 are rounded to 1.2e-10 (half an ulp); over 1e-3
# features that is a relative change of ~1e-7 in the fitted linear part
# (well-conditioned data): atol 1e-6 on A.  Mapped points and nodes carry
# the same ~1e-10 absolute rounding: atol 1e-9 (8e-11 measured).
sh "$BAD/offset_compare.sh" jsonl "$WORK/keep/batch_offset0.batch.out" "$WORK/keep/batch_offset1e6.batch.out" 1e6 1e-6 1e-9 ||
  { echo "FAIL: batch offset comparison"; fails=$((fails + 1)); }
sh "$BAD/offset_compare.sh" vtk "$WORK/keep/vol_offset0.vol.out" "$WORK/keep/vol_offset1e6.vol.out" 1e6 1e-6 1e-9 ||
  { echo "FAIL: volume offset comparison"; fails=$((fails + 1)); }
echo "run_table ($BACKEND): $rows rows, $fails failure(s)"
[ "$fails" -eq 0 ]

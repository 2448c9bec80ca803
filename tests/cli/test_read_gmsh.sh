#!/bin/sh
# `sweepls quality` on meshes another program wrote: gmsh extrudes the
# benchmark's rotated volume (bench/peers/rotated.geo) to .msh 4.1, .msh 2.2
# and legacy .vtk; sweepls must read each with the right counts, and give
# the same summary as its own sweep of the same volume (`gen rotated`).
# Usage: test_read_gmsh.sh SWEEPLS_CLI GEO_FILE WORKDIR
set -u
CLI=$1
GEO=$2
WORK=$3
command -v gmsh >/dev/null 2>&1 || { echo "gmsh not installed: skipping"; exit 77; }
rm -rf "$WORK" && mkdir -p "$WORK" || exit 1
R=6
L=5
N=$(( (R + 1) * (R + 1) * (L + 1) ))
H=$(( R * R * L ))
fail=0
"$CLI" gen rotated --res $R --layers $L -o "$WORK/rot.vol" || exit 1
"$CLI" sweep --backend reference "$WORK/rot.vol" >"$WORK/ours.txt" 2>&1 || { echo "our sweep failed"; cat "$WORK/ours.txt"; exit 1; }
for fmt in msh41 msh22 vtk; do
  case $fmt in vtk) out="$WORK/g.vtk" ;; *) out="$WORK/g_$fmt.msh" ;; esac
  gmsh "$GEO" -3 -format $fmt -o "$out" -setnumber res $R -setnumber layers $L >"$WORK/gmsh_$fmt.log" 2>&1 ||
    { echo "gmsh failed for $fmt"; cat "$WORK/gmsh_$fmt.log"; fail=1; continue; }
  "$CLI" quality "$out" >"$WORK/q_$fmt.txt" 2>&1 || { echo "quality failed on gmsh's $fmt"; cat "$WORK/q_$fmt.txt"; fail=1; continue; }
  grep -q ": $N nodes, $H hexes" "$WORK/q_$fmt.txt" ||
    { echo "gmsh's $fmt: expected $N nodes, $H hexes"; head -2 "$WORK/q_$fmt.txt"; fail=1; }
  # the same mesh: the f_shape line of the summary agrees with our sweep's
  want=$(grep '^f_shape  min' "$WORK/ours.txt")
  got=$(grep '^f_shape  min' "$WORK/q_$fmt.txt")
  [ "$want" = "$got" ] || { echo "gmsh's $fmt: '$got', our sweep: '$want'"; fail=1; }
done
[ "$fail" -eq 0 ] && echo "gmsh-written meshes read: ok"
exit "$fail"

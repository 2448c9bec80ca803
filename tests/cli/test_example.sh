#!/bin/sh
# The README's gmsh example: examples/loft.py writes a boundary mesh and
# `sweepls sweep` fills it; the hex count is the source quads times the
# layers, and the output opens in gmsh with nothing wrong.
# usage: test_example.sh SWEEPLS EXAMPLES_DIR WORK_DIR
set -u
SWEEPLS=$1 EX=$2 WORK=$3
/usr/bin/python3 -c "import gmsh" 2>/dev/null || { echo "no python3-gmsh: skipped"; exit 77; }
rm -rf "$WORK" && mkdir -p "$WORK" || exit 1
/usr/bin/python3 "$EX/loft.py" "$WORK/loft.msh" || { echo "FAIL: examples/loft.py"; exit 1; }
"$SWEEPLS" sweep "$WORK/loft.msh" -o "$WORK/loft_hex.msh" >"$WORK/out" || { echo "FAIL: sweep"; cat "$WORK/out"; exit 1; }
hexes=$(sed -n 's/^elements \([0-9]*\),.*/\1/p' "$WORK/out")
quads=$(/usr/bin/python3 -c "
import gmsh; gmsh.initialize(['gmsh','-v','0']); gmsh.open('$WORK/loft.msh')
g = [p for d, p in gmsh.model.getPhysicalGroups(2) if gmsh.model.getPhysicalName(2, p) == 'source'][0]
s = gmsh.model.getEntitiesForPhysicalGroup(2, g)[0]
print(len(gmsh.model.mesh.getElementsByType(3, s)[0]))")
[ "$hexes" = $((quads * 8)) ] || { echo "FAIL: $hexes hexes, expected $quads x 8"; exit 1; }
if gmsh "$WORK/loft_hex.msh" -check 2>&1 | grep -E '^(Error|Warning)' | grep -v 'ANN support'; then
  echo "FAIL: gmsh -check complains"; exit 1
fi
echo "ok: examples/loft.py swept into $hexes hexes"

#!/usr/bin/python3
"""A gmsh model for `sweepls sweep`: a loft from a disk to a turned,
shifted ellipse, meshed on its boundary only.

    /usr/bin/python3 examples/loft.py loft.msh      # gmsh meshes the boundary
    build/sweepls sweep loft.msh -o loft_hex.msh     # sweepls fills it with hexes

What sweepls needs from the model:
  - the source face in the physical group "source", meshed with quads
    (any quad mesh: here gmsh's unstructured quads);
  - the target face in "target": meshed like the source (setPeriodic
    below), meshed otherwise (sweepls then makes the cap on it), or not
    meshed at all when it is planar;
  - the other faces of the volume (the linking sides) meshed with
    structured quads: transfinite and recombined;
  - every element in the file: Mesh.SaveAll = 1 (gmsh writes only the
    physical groups' elements otherwise).
A physical volume name ("loft") names the volume in messages and in the
output; a face two volumes share goes in "target:A" and "source:B".
"""
import math
import sys

import gmsh

out = sys.argv[1] if len(sys.argv) > 1 else "loft.msh"
layers, ncap = 8, 9

gmsh.initialize()
gmsh.option.setNumber("General.Terminal", 0)
gmsh.model.add("loft")
occ = gmsh.model.occ

# the source: a unit disk bounded by four arcs, so that each side face is four-sided
centre = occ.addPoint(0, 0, 0)
pts = [occ.addPoint(math.cos(k * math.pi / 2), math.sin(k * math.pi / 2), 0) for k in range(4)]
arcs = [occ.addCircleArc(pts[k], centre, pts[(k + 1) % 4]) for k in range(4)]
occ.remove([(0, centre)])
disk = occ.addPlaneSurface([occ.addCurveLoop(arcs)])

# the target: the disk scaled to an ellipse (1.4 x 0.8), turned by 30 degrees, 2 up
a = math.radians(30)
A = [[1.4 * math.cos(a), -0.8 * math.sin(a), 0], [1.4 * math.sin(a), 0.8 * math.cos(a), 0], [0, 0, 1]]
shift = [0.3, 0.2, 2.0]
affine = [A[0][0], A[0][1], A[0][2], shift[0], A[1][0], A[1][1], A[1][2], shift[1],
          A[2][0], A[2][1], A[2][2], shift[2], 0, 0, 0, 1]
top = occ.copy([(2, disk)])[0][1]
occ.affineTransform([(2, top)], affine[:12])
occ.synchronize()
wires = [occ.addWire([abs(t) for _, t in gmsh.model.getBoundary([(2, f)], oriented=True)]) for f in (disk, top)]
vol = occ.addThruSections(wires, makeSolid=True, makeRuled=True)[0][1]
occ.remove([(2, disk), (2, top)], recursive=True)  # the helper faces; the loft has its own
occ.synchronize()

faces = [t for _, t in gmsh.model.getBoundary([(3, vol)], oriented=False)]
source = [f for f in faces if abs(occ.getCenterOfMass(2, f)[2]) < 1e-9][0]
target = [f for f in faces if abs(occ.getCenterOfMass(2, f)[2] - 2) < 1e-9][0]
sides = [f for f in faces if f not in (source, target)]

# meshing: ncap nodes along the cap curves, layers + 1 along the rulings
cap_curves = {abs(t) for f in (source, target) for _, t in gmsh.model.getBoundary([(2, f)], oriented=False)}
for _, c in gmsh.model.getEntities(1):
    gmsh.model.mesh.setTransfiniteCurve(c, ncap if c in cap_curves else layers + 1)
for f in sides:
    gmsh.model.mesh.setTransfiniteSurface(f)
    gmsh.model.mesh.setRecombine(2, f)
gmsh.model.mesh.setRecombine(2, source)
gmsh.model.mesh.setPeriodic(2, [target], [source], affine)  # the target meshed like the source
gmsh.model.mesh.setRecombine(2, target)

for dim, tags, name in ((2, [source], "source"), (2, [target], "target"), (3, [vol], "loft")):
    gmsh.model.setPhysicalName(dim, gmsh.model.addPhysicalGroup(dim, tags), name)

gmsh.model.mesh.generate(2)  # the boundary only: the volume is sweepls's job
gmsh.option.setNumber("Mesh.SaveAll", 1)
gmsh.write(out)
gmsh.finalize()
print("wrote %s: sweep it with  sweepls sweep %s -o loft_hex.msh" % (out, out))

#!/usr/bin/python3
"""Cross-checks of sweepls' mesh files with other programs' readers.

usage: mesh_crosscheck.py meshio|vtk|gmsh EXPORT_TOOL WORKDIR

meshio: meshio reads our .vtk, .vtu and .msh with the same node and hex
        counts and the same coordinates (to 1e-12: the text is %.17g).
vtk:    vtkMeshQuality's hex Shape (Verdict) matches our `shape` cell data
        on every hex (to 1e-9: Verdict and our reference are two codes for
        the same closed form in double).
gmsh:   gmsh reads our .msh and legacy .vtk (`gmsh FILE -check`) and counts
        the same number of elements.
Exits 77 when the module (or the gmsh program) is not installed.
"""
import os
import subprocess
import sys

mode, tool, work = sys.argv[1], sys.argv[2], sys.argv[3]
try:
    if mode == "gmsh":
        import shutil
        if not shutil.which("gmsh"):
            raise ImportError("no gmsh program")
    elif mode == "meshio":
        import meshio
    else:
        import vtk  # noqa: F401
        from vtk.util.numpy_support import vtk_to_numpy
    import numpy as np
except ImportError as e:
    print("skipping: %s" % e)
    sys.exit(77)

os.makedirs(work, exist_ok=True)
prefix = os.path.join(work, "cross")
out = subprocess.run([tool, prefix], check=True, capture_output=True, text=True).stdout.split()
nnodes, nhex = int(out[0]), int(out[1])
fail = 0

if mode == "meshio":
    ref = meshio.read(prefix + ".vtu")
    for ext in (".vtk", ".vtu", ".msh"):
        m = meshio.read(prefix + ext)
        hexes = sum(len(c.data) for c in m.cells if c.type == "hexahedron")
        if m.points.shape[0] != nnodes or hexes != nhex:
            print("%s: %d nodes %d hexes, expected %d %d" % (ext, m.points.shape[0], hexes, nnodes, nhex))
            fail = 1
        elif np.max(np.abs(m.points - ref.points)) > 1e-12:
            print("%s: coordinates differ" % ext)
            fail = 1
        else:
            print("%s: %d nodes, %d hexes: ok" % (ext, nnodes, hexes))
elif mode == "gmsh":
    import re
    for ext in (".msh", ".vtk"):
        p = subprocess.run(["gmsh", prefix + ext, "-check"], capture_output=True, text=True, timeout=60)
        m = re.search(r"Checking mesh coherence \((\d+) elements\)", p.stdout + p.stderr)
        if p.returncode != 0 or not m or int(m.group(1)) != nhex:
            print("%s: gmsh rc %d, %s" % (ext, p.returncode, m.group(0) if m else "no element count"))
            fail = 1
        else:
            print("%s: gmsh reads %s elements: ok" % (ext, m.group(1)))
else:
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(prefix + ".vtu")
    r.Update()
    grid = r.GetOutput()
    q = vtk.vtkMeshQuality()
    q.SetInputData(grid)
    q.SetHexQualityMeasureToShape()
    q.Update()
    theirs = vtk_to_numpy(q.GetOutput().GetCellData().GetArray("Quality"))
    ours = vtk_to_numpy(grid.GetCellData().GetArray("shape"))
    if theirs.shape[0] != nhex or ours.shape[0] != nhex:
        print("counts: %d %d, expected %d" % (theirs.shape[0], ours.shape[0], nhex))
        fail = 1
    else:
        d = np.max(np.abs(theirs - ours))
        print("vtkMeshQuality Shape vs ours on %d hexes: max |d| = %.3g (range %.3f .. %.3f)"
              % (nhex, d, ours.min(), ours.max()))
        if not d <= 1e-9:
            fail = 1
        if ours.max() - ours.min() < 0.1:
            print("qualities not spread: the check would mean little")
            fail = 1
    # the legacy .vtk too, via vtk's own legacy reader
    lr = vtk.vtkUnstructuredGridReader()
    lr.SetFileName(prefix + ".vtk")
    lr.Update()
    if lr.GetOutput().GetNumberOfCells() != nhex or lr.GetOutput().GetNumberOfPoints() != nnodes:
        print("legacy .vtk read by VTK: wrong counts")
        fail = 1
sys.exit(fail)

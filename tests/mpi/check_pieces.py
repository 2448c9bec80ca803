"""Checks that the pieces of an MPI sweep are the single-process mesh.

  check_pieces.py pvtu SINGLE.vtu INDEX.pvtu
      VTK's own readers: vtkXMLPUnstructuredGridReader on the index (what
      ParaView opens), vtkXMLUnstructuredGridReader on the single file; the
      points, the connectivity, the cell types and f_shape and shape must be
      equal value for value (the pieces in order are the whole mesh).
  check_pieces.py msh SINGLE.msh PIECE_1.msh ... PIECE_R.msh
      gmsh's Python API merges the pieces as a partitioned mesh: R partition
      volumes, each a child of volume 1 on its own partition; every node tag
      with the same coordinates and every hex tag with the same nodes as in
      the single file.

Exit 0 when equal, 1 (with what differs) when not.
"""
import sys

import numpy as np


def vtk_grid(path, parallel):
    import vtk

    r = vtk.vtkXMLPUnstructuredGridReader() if parallel else vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    return r.GetOutput()


def check_pvtu(single, index):
    from vtk.util.numpy_support import vtk_to_numpy as v2n

    a, b = vtk_grid(single, False), vtk_grid(index, True)
    bad = []
    if (a.GetNumberOfPoints(), a.GetNumberOfCells()) != (b.GetNumberOfPoints(), b.GetNumberOfCells()):
        bad.append("sizes %s vs %s" % ((a.GetNumberOfPoints(), a.GetNumberOfCells()),
                                       (b.GetNumberOfPoints(), b.GetNumberOfCells())))
    else:
        if not np.array_equal(v2n(a.GetPoints().GetData()), v2n(b.GetPoints().GetData())):
            bad.append("points")
        if not np.array_equal(v2n(a.GetCells().GetConnectivityArray()), v2n(b.GetCells().GetConnectivityArray())):
            bad.append("connectivity")
        if not np.array_equal(v2n(a.GetCellTypesArray()), v2n(b.GetCellTypesArray())):
            bad.append("cell types")
        for name in ("f_shape", "shape"):
            x, y = a.GetCellData().GetArray(name), b.GetCellData().GetArray(name)
            if x is None or y is None or not np.array_equal(v2n(x), v2n(y)):
                bad.append(name)
    print("pvtu: %d points, %d hexes; %s" % (b.GetNumberOfPoints(), b.GetNumberOfCells(),
                                             "equal" if not bad else "DIFFERENT: " + ", ".join(bad)))
    return not bad


def gmsh_mesh(paths):
    import gmsh

    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        for p in paths:
            gmsh.merge(p)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        nodes = dict(zip(tags.tolist(), xyz.reshape(-1, 3).tolist()))
        hexes = {}
        for d, t in gmsh.model.getEntities(3):
            types, etags, enodes = gmsh.model.mesh.getElements(d, t)
            for ty, et, en in zip(types, etags, enodes):
                if ty == 5:
                    hexes.update(zip(et.tolist(), map(tuple, en.reshape(-1, 8).tolist())))
        parts = [(t, gmsh.model.getParent(d, t), list(gmsh.model.getPartitions(d, t)))
                 for d, t in gmsh.model.getEntities(3) if len(gmsh.model.getPartitions(d, t))]
    finally:
        gmsh.finalize()
    return nodes, hexes, parts


def check_msh(single, pieces):
    n1, h1, _ = gmsh_mesh([single])
    n2, h2, parts = gmsh_mesh(pieces)
    bad = []
    if n1 != n2:
        bad.append("nodes (%d vs %d)" % (len(n1), len(n2)))
    if h1 != h2:
        bad.append("hexes (%d vs %d)" % (len(h1), len(h2)))
    want = list(range(1, len(pieces) + 1))
    if sorted(p[2][0] for p in parts) != want or any(p[1] != (3, 1) or len(p[2]) != 1 for p in parts):
        bad.append("partitions %s, expected one child of volume 1 on each of %s" % (parts, want))
    print("msh: %d pieces, %d nodes, %d hexes; %s" % (len(pieces), len(n2), len(h2),
                                                      "equal" if not bad else "DIFFERENT: " + ", ".join(bad)))
    return not bad


def main():
    ok = check_pvtu(sys.argv[2], sys.argv[3]) if sys.argv[1] == "pvtu" else check_msh(sys.argv[2], sys.argv[3:])
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()

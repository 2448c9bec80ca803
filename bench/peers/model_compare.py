#!/usr/bin/python3
"""sweepls against what a gmsh user gets otherwise, on the same gmsh
models (tests/model/models.py): sweepls with H, F and G; gmsh's own
transfinite volume where gmsh can make one (the block); gmsh's tetrahedra
split into hexahedra (Mesh.SubdivisionAlgorithm = 2) at the sweep's
element size.  Quality from `sweepls quality` (Knupp's f_shape); times are
wall seconds, median of --reps runs, each a whole program run (sweepls: read,
sweep, write .msh; gmsh: generate(3) and write, in this process).

    /usr/bin/python3 bench/peers/model_compare.py build/sweepls [--reps 3] [--out TABLE.md]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tests", "model"))
import gmsh  # noqa: E402
import models  # noqa: E402


def quality(sweepls, mesh, work):
    q = os.path.join(work, "q.json")
    subprocess.run([sweepls, "quality", "--json", q, mesh], check=True, capture_output=True)
    return json.load(open(q))


def sweep_row(sweepls, path, functional, work, reps):
    out = os.path.join(work, "out_%s.msh" % functional)
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        subprocess.run([sweepls, "sweep", "--functional", functional, path, "-o", out], capture_output=True)
        times.append(time.perf_counter() - t0)
    return quality(sweepls, out, work), statistics.median(times)


def gmsh_row(build, work, reps, sweepls, subdivide):
    """gmsh's own volume mesh of the model build() makes: its transfinite
    volume, or tetrahedra split into hexahedra at the boundary's size."""
    times = []
    out = os.path.join(work, "gmsh3d.msh")
    for _ in range(reps):
        info = build()
        if subdivide:
            brep = os.path.join(work, "geom.brep")
            gmsh.write(brep)
            h = info["h"]
            gmsh.clear()
            gmsh.model.add("tets")
            gmsh.model.occ.importShapes(brep)
            gmsh.model.occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
            gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 2)
        t0 = time.perf_counter()
        gmsh.model.mesh.generate(3)
        gmsh.write(out)
        times.append(time.perf_counter() - t0)
        gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0)
    return quality(sweepls, out, work), statistics.median(times)


def cell_size(path):
    """Mean edge length of the source cap's quads (the size the tets get)."""
    gmsh.clear()
    gmsh.open(path)
    import numpy as np
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    pos = dict(zip(tags.tolist(), xyz.reshape(-1, 3)))
    g = [p for d, p in gmsh.model.getPhysicalGroups(2) if gmsh.model.getPhysicalName(2, p).startswith("source")][0]
    s = gmsh.model.getEntitiesForPhysicalGroup(2, g)[0]
    q = gmsh.model.mesh.getElementsByType(3, s)[1].reshape(-1, 4)
    e = [np.linalg.norm(pos[a] - pos[b]) for quad in q for a, b in zip(quad, np.roll(quad, -1))]
    return float(np.mean(e))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sweepls")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--out")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="sls_model_compare_")
    gmsh.initialize(["gmsh", "-v", "0"])
    names = ["loft", "pipe", "holes", "plate", "block", "stack", "side"]
    rows = []
    for n in names:
        info = models.MODELS[n](work)
        h = cell_size(info["path"])
        for f in ("H", "F", "G"):
            q, t = sweep_row(a.sweepls, info["path"], f, work, a.reps)
            rows.append((n, "sweepls " + f, q, t))

        def build(n=n, h=h):
            info = models.MODELS[n](work)
            info["h"] = h
            return info
        if n == "block":
            q, t = gmsh_row(lambda: _tfv(work), work, a.reps, a.sweepls, subdivide=False)
            rows.append((n, "gmsh transfinite", q, t))
        q, t = gmsh_row(build, work, a.reps, a.sweepls, subdivide=True)
        rows.append((n, "gmsh tets split", q, t))
        print(n, "done", file=sys.stderr)
    gmsh.finalize()
    lines = ["| model | mesher | hexes | inverted | min f_shape | mean f_shape | time (s) |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for n, m, q, t in rows:
        lines.append("| %s | %s | %d | %d | %.4f | %.4f | %.3f |" %
                     (n, m, q["elements"], q["inverted"], q["f_shape"]["min"], q["f_shape"]["mean"], t))
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        open(a.out, "w").write(text)


def _tfv(work):
    """The block with gmsh's transfinite volume prepared (not meshed yet)."""
    models._start("block_tfv")
    info = models.block(work, transfinite_volume=False, name="block_tfv")
    gmsh.model.mesh.clear()
    gmsh.model.mesh.setTransfiniteVolume(gmsh.model.getEntities(3)[0][1])
    return info


if __name__ == "__main__":
    main()

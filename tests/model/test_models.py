"""sweepls sweep on gmsh models (issue 8), checked against what the
models are: run as
    /usr/bin/python3 test_models.py SWEEPLS WORKDIR BACKEND
with BACKEND reference or opencl.  Builds the models of models.py with
gmsh's API, sweeps them, and checks:
  - exit codes and the messages of the error models;
  - the hex count (source quads times L, summed over the volumes) and the
    physical groups, read back by gmsh's API, and `gmsh OUT.msh -check`
    finding nothing wrong;
  - every input node kept with its tag and coordinates bit for bit, new
    nodes tagged above the input's largest, shared faces' nodes once;
  - where every layer is an affine image of the source cap, H reproduces
    it to 1e-12 of the size; where gmsh extrudes or revolves the same cap,
    sweepls gives gmsh's nodes to 1e-12 of the size;
  - F folds the thin plate and H does not;
  - a model converted to sweepls-volume 1 and swept gives the same nodes;
  - the .vtk carries f_shape, shape and volume (the entity tags).
Exit 0 when every check passes, 1 otherwise, 77 without gmsh's Python API.
"""
import os
import subprocess
import sys

try:
    import gmsh
    import numpy as np
except ImportError as e:  # the set-up installs python3-gmsh and python3-numpy
    print("skip: %s" % e)
    sys.exit(77)

sys.dont_write_bytecode = True  # nothing written into the source tree
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import models  # noqa: E402

# 1e-12 of the size: the bound for exact reproduction.  Both
# routes are double precision with O(100) operations per node, so
# rounding stays near 1e-15 of the size; 1e-12 leaves room and still
# catches any wrong weight, map or node (those are 1e-3 and more).
EXACT = 1e-12

SWEEPLS, WORK, BACKEND = sys.argv[1], sys.argv[2], sys.argv[3]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL: " + what)
    return cond


def run(args, expect=0, name=""):
    p = subprocess.run([SWEEPLS] + args, capture_output=True, text=True)
    check(p.returncode == expect, "%s: sweepls %s exited %d, expected %d\n%s" %
          (name, " ".join(args), p.returncode, expect, p.stderr[-2000:]))
    return p


def sweep(info, out, extra=(), expect=0):
    return run(["sweep", "--backend", BACKEND, info["path"], "-o", out] + list(extra), expect, info["name"])


def read_msh(path):
    """Nodes (tag -> xyz), elements by type, physical names per dimension,
    and the physical groups of each volume entity, through gmsh's API."""
    gmsh.clear()
    gmsh.open(path)
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    nodes = dict(zip(tags.tolist(), xyz.reshape(-1, 3)))
    elems = {}
    for t in (3, 5):
        et, en = gmsh.model.mesh.getElementsByType(t)
        elems[t] = en.reshape(-1, 4 if t == 3 else 8)
    phys = {d: set(gmsh.model.getPhysicalName(d, p) for _, p in gmsh.model.getPhysicalGroups(d)) for d in (2, 3)}
    volphys = {}
    for d, v in gmsh.model.getEntities(3):
        volphys[v] = set(gmsh.model.getPhysicalName(3, p) for p in gmsh.model.getPhysicalGroupsForEntity(3, v))
    return {"nodes": nodes, "elems": elems, "phys": phys, "volphys": volphys}


def gmsh_check(path, name):
    p = subprocess.run(["gmsh", path, "-check"], capture_output=True, text=True)
    bad = [l for l in (p.stdout + p.stderr).splitlines()
           if (l.startswith("Error") or l.startswith("Warning")) and "ANN support" not in l]
    check(p.returncode == 0 and not bad, "%s: gmsh -check on %s: %s" % (name, path, bad[:3]))


def size_of(pts):
    pts = np.asarray(pts)
    return float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))


def nearest(a, b):
    """For each point of a, the distance to the nearest point of b."""
    a, b = np.asarray(a), np.asarray(b)
    out = np.empty(len(a))
    for i in range(0, len(a), 256):
        d = ((a[i:i + 256, None, :] - b[None, :, :]) ** 2).sum(axis=2)
        out[i:i + 256] = np.sqrt(d.min(axis=1))
    return out


def read_volume_file(path):
    """The volumes of a sweepls-volume file: source, quads, target, L and
    the inner layers' boundary positions."""
    vols, lines = [], [l.split("#")[0].split() for l in open(path)]
    lines = [l for l in lines if l]
    i = 0
    while i < len(lines):
        assert lines[i][0] == "sweepls-volume"
        n = int(lines[i + 1][1])
        src = np.array(lines[i + 2:i + 2 + n], float)
        i += 2 + n
        f = int(lines[i][1])
        quads = np.array(lines[i + 1:i + 1 + f], int)
        i += 1 + f
        tgt = np.array(lines[i + 1:i + 1 + n], float)
        i += 1 + n
        L = int(lines[i][1])
        i += 1
        layers = []
        while lines[i][0] == "layer":
            j = i + 1
            while lines[j][0] not in ("layer", "end"):
                j += 1
            layers.append(np.array(lines[i + 1:j], float))
            i = j
        i += 1  # end
        vols.append({"source": src, "quads": quads, "target": tgt, "L": L, "layers": layers})
    return vols


def affine_fit(x, y):
    """The least-squares affine map x -> y, as a function."""
    X = np.hstack([x, np.ones((len(x), 1))])
    M, *_ = np.linalg.lstsq(X, y, rcond=None)
    return lambda z: np.hstack([z, np.ones((len(z), 1))]) @ M


def check_affine(info, vtk, vol):
    """Every layer of the swept volume (nodes k N + j in the .vtk of its
    sweepls-volume form) is the affine image of the source cap fitted
    from the layer's boundary."""
    import meshio
    m = meshio.read(vtk)
    N, L = len(vol["source"]), vol["L"]
    pts = m.points.reshape(L + 1, N, 3)
    size = size_of(m.points)
    src = pts[0]
    # the boundary nodes: those on an edge used by one quad
    edges = {}
    for q in vol["quads"]:
        for k in range(4):
            e = tuple(sorted((q[k], q[(k + 1) % 4])))
            edges[e] = edges.get(e, 0) + 1
    bnd = sorted(set(n for e, c in edges.items() if c == 1 for n in e))
    worst = bworst = 0.0
    for k in range(1, L + 1):
        phi = affine_fit(src[bnd], pts[k][bnd])
        bworst = max(bworst, float(np.abs(phi(src[bnd]) - pts[k][bnd]).max()) / size)
        worst = max(worst, float(np.abs(phi(src) - pts[k]).max()) / size)
    # The inner nodes follow the boundary: a boundary off an affine image
    # by d moves the fit and the correction by at most about d, so H must
    # be within EXACT + 2 d; gmsh's own extrusions are exact (d ~ 1e-16),
    # OCC's ruled lofts and pipes carry its 1e-9 geometric tolerance.
    if info.get("exact"):
        check(bworst <= 1e-14, "%s: the sides' layers are not affine images (%.3g of the size)" %
              (info["name"], bworst))
    check(worst <= EXACT + 2 * bworst, "%s: H's layers are off the affine images of the source cap by %.3g of the "
          "size (the sides' own layers by %.3g)" % (info["name"], worst, bworst))
    info["boundary_err"] = bworst
    return worst


def common_checks(info, inp, out, expect_hexes):
    """Hexes, groups, tags and coordinates, shared nodes."""
    name = info["name"]
    check(len(out["elems"][5]) == expect_hexes,
          "%s: %d hexes, expected %d" % (name, len(out["elems"][5]), expect_hexes))
    check(inp["phys"][2] <= out["phys"][2] and inp["phys"][3] <= out["phys"][3],
          "%s: physical groups %s -> %s" % (name, inp["phys"], out["phys"]))
    for v in info["volumes"]:
        check(any(v in g for g in out["volphys"].values()), "%s: no volume entity carries group '%s'" % (name, v))
    kept = [t for t in inp["nodes"] if t in out["nodes"]]
    same = all(np.array_equal(inp["nodes"][t], out["nodes"][t]) for t in kept)
    check(same, "%s: an input node's coordinates changed" % name)
    used = set(out["elems"][5].ravel().tolist()) | set(out["elems"][3].ravel().tolist())
    lost = [t for t in inp["nodes"] if t not in out["nodes"] and t in set(inp["elems"][3].ravel().tolist())]
    if not info.get("made"):
        check(not lost, "%s: %d input nodes of quads lost" % (name, len(lost)))
    new = [t for t in out["nodes"] if t not in inp["nodes"]]
    check(not new or min(new) > max(inp["nodes"]), "%s: a new node tag is not above the input's" % name)
    check(used <= set(out["nodes"]), "%s: an element uses a node the file lacks" % name)
    pts = np.array([out["nodes"][t] for t in sorted(used)])
    d = nearest(pts, pts[::-1]) if len(pts) < 2 else None
    # shared faces: no two distinct nodes at one place
    order = np.lexsort(pts.T)
    diffs = np.linalg.norm(np.diff(pts[order], axis=0), axis=1)
    dup = int((diffs <= EXACT * size_of(pts)).sum())
    check(dup == 0, "%s: %d nodes appear twice (a shared face not shared?)" % (name, dup))
    return pts


def quality(p_stdout):
    """min and mean f_shape and the inverted count from the sweep summary."""
    mn = mean = inv = None
    for l in p_stdout.splitlines():
        w = l.split()
        if l.startswith("f_shape  min"):
            mn, mean = float(w[2]), float(w[6])
        if l.startswith("elements"):
            inv = int(w[-1])
    return mn, mean, inv


def good_model(info, affine=False):
    name = info["name"]
    out = os.path.join(WORK, name + ".out.msh")
    p = sweep(info, out)
    if p.returncode != 0:
        return
    gmsh_check(out, name)
    inp, res = read_msh(info["path"]), read_msh(out)
    hexes = info.get("hexes")
    if hexes is None:
        hexes = len(inp["elems"][3])
    common_checks(info, inp, res, hexes)
    mn, mean, inv = quality(p.stdout)
    check(inv == 0, "%s: H inverted %s hexes" % (name, inv))
    # the same volumes as sweepls-volume 1: the same nodes
    vfile = os.path.join(WORK, name + ".vol")
    vtk = os.path.join(WORK, name + ".vol.vtk")
    if run(["convert", "--backend", BACKEND, info["path"], "-o", vfile], 0, name).returncode == 0 and \
            run(["sweep", "--backend", BACKEND, vfile, "-o", vtk], 0, name).returncode == 0:
        import meshio
        a = np.unique(meshio.read(vtk).points, axis=0)
        used = set(res["elems"][5].ravel().tolist())
        b = np.unique(np.array([res["nodes"][t] for t in used]), axis=0)
        check(a.shape == b.shape and np.array_equal(a, b),
              "%s: the model swept and its volume file swept differ in their nodes" % name)
        if affine:
            info["affine_err"] = check_affine(info, vtk, read_volume_file(vfile)[0])
    # the VTK formats carry the volume of each hex
    vtk2 = os.path.join(WORK, name + ".out.vtk")
    if sweep(info, vtk2).returncode == 0:
        import meshio
        m = meshio.read(vtk2)
        cd = {k: np.concatenate([np.ravel(a) for a in v]) for k, v in m.cell_data.items()}
        check({"f_shape", "shape", "volume"} <= set(cd), "%s: .vtk cell data %s" % (name, sorted(cd)))
        check(len(set(cd.get("volume", np.array([])).tolist())) == len(info["volumes"]),
              "%s: .vtk 'volume' holds %s" % (name, set(cd.get("volume", np.array([])).tolist())))
    print("ok: %s (%d hexes, min f_shape %.4f, mean %.4f%s)" %
          (name, hexes, mn, mean, ", affine to %.1e (sides %.1e)" % (info["affine_err"], info["boundary_err"])
           if "affine_err" in info else ""))
    return res


def main():
    if BACKEND == "opencl" and subprocess.run([SWEEPLS, "devices"], capture_output=True).returncode != 0:
        print("no OpenCL device: skipped")
        return 77
    os.makedirs(WORK, exist_ok=True)
    gmsh.initialize(["gmsh", "-v", "0"])
    built = {}
    for n, fn in models.MODELS.items():
        info = fn(WORK)
        info["name"] = n
        built[n] = info

    built["pipe"]["exact"] = True  # OCC's pipe along a circle is a torus: exact
    for n in ("holes", "pipe"):
        good_model(built[n], affine=True)
    for n in ("loft", "loft_made", "loft_binary", "loft_v22", "plate", "block", "stack", "side"):
        good_model(built[n])
    check(built["loft_made"]["made"], "loft_made should make its cap")

    # gmsh's own extrusion and revolution: the same nodes
    for n in ("extruded", "revolved"):
        info = built[n]
        info["exact"] = True
        res = good_model(info, affine=True)
        if res is not None:
            ref = read_msh(info["reference"])
            ours = np.array([res["nodes"][t] for t in set(res["elems"][5].ravel().tolist())])
            theirs = np.array([ref["nodes"][t] for t in set(ref["elems"][5].ravel().tolist())])
            err = float(nearest(ours, theirs).max()) / size_of(theirs)
            check(len(ours) == len(theirs) and err <= EXACT,
                  "%s: %d nodes against gmsh's %d, off by %.3g of the size" % (n, len(ours), len(theirs), err))
            print("ok: %s matches gmsh's nodes to %.2e of the size" % (n, err))

    # F folds the thin plate, H keeps it
    pf = sweep(built["plate"], os.path.join(WORK, "plate_F.vtk"), ["--functional", "F"])
    mn, mean, inv = quality(pf.stdout)
    check(inv is not None and inv > 0, "plate: F should fold some hexes (inverted %s)" % inv)

    # the stack's middle face: made once, shared by both volumes
    st = read_msh(os.path.join(WORK, "stack.out.msh"))
    mid = built["stack"]["shared"]
    gmsh.clear()
    gmsh.open(os.path.join(WORK, "stack.out.msh"))
    t3, _ = gmsh.model.mesh.getElementsByType(3, mid)
    check(len(t3) > 0, "stack: the made middle face has no quads in the output")

    # errors: a named reason, exit 1, the other volumes written
    errors = [
        ("holes_layers", "different layer counts", 0),
        ("notch", "would tangle", 0),
        ("loft_tri_source", "not quads", 0),
        ("loft_saveall0", "Mesh.SaveAll", 0),
        ("side_notarget", "no target surface", built["side"]["hexes"] // 2),
        ("side_tri", "not quads", built["side"]["hexes"] // 2),
        ("block_no_shape", "not planar", 0),
    ]
    for n, msg, hexes in errors:
        info = built[n]
        out = os.path.join(WORK, n + ".out.msh")
        p = sweep(info, out, expect=1)
        check(msg in p.stderr and "volume left out" in p.stderr, "%s: expected '%s' in\n%s" % (n, msg, p.stderr))
        if os.path.exists(out):
            r = read_msh(out)
            check(len(r["elems"][5]) == hexes, "%s: %d hexes written, expected %d" % (n, len(r["elems"][5]), hexes))
        print("ok: %s fails with '%s'" % (n, msg))

    if BACKEND == "opencl":
        for n in ("loft_made", "stack"):
            run(["check", built[n]["path"]], 0, n)

    gmsh.finalize()
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all model checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())

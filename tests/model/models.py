"""Gmsh models for the model-input tests (issue 8), built with gmsh's
Python API at small sizes.  Each builder writes NAME.msh (the boundary
mesh sweepls reads) into a folder and returns a dict of facts the tests
check (expected hex count, whether every layer is an affine image of the
source, which volumes...).  Run directly: python3 models.py OUTDIR [NAMES].
"""
import math
import os
import sys

import gmsh


def _start(name):
    gmsh.clear()
    gmsh.model.add(name)
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("Mesh.SaveAll", 1)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeMax", 1e22)  # options outlive gmsh.clear()


def _phys(dim, tags, name):
    p = gmsh.model.addPhysicalGroup(dim, list(tags))
    gmsh.model.setPhysicalName(dim, p, name)
    return p


def _com(dim, tag):
    return gmsh.model.occ.getCenterOfMass(dim, tag)


def _transfinite_sides(sides, layers, ncap=None):
    """Structured quads on the side faces: every curve of a side gets
    layers + 1 nodes when it runs along the sweep, ncap nodes otherwise
    (when given)."""
    for s in sides:
        gmsh.model.mesh.setTransfiniteSurface(s)
        gmsh.model.mesh.setRecombine(2, s)


def _write(out, name, binary=False, version=4.1):
    gmsh.option.setNumber("Mesh.Binary", 1 if binary else 0)
    gmsh.option.setNumber("Mesh.MshFileVersion", version)
    path = os.path.join(out, name)
    gmsh.write(path)
    gmsh.option.setNumber("Mesh.Binary", 0)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    return path


def _curve_length(c):
    b = gmsh.model.getBoundary([(1, c)], oriented=False)
    return gmsh.model.occ.getMass(1, c)


def _cap_curves(surf):
    return [abs(t) for d, t in gmsh.model.getBoundary([(2, surf)], oriented=False)]


def _sweep_setup(vol, source, target, layers, ncap, periodic=None, recombine_source=True, tri_side=None):
    """Transfinite counts: the source/target curves get ncap nodes, the
    other curves of the volume (the rulings) layers + 1; sides transfinite
    and recombined (but tri_side(s) true: left to triangles); the source
    recombined; target periodic when asked."""
    gmsh.model.occ.synchronize()
    surfs = [t for d, t in gmsh.model.getBoundary([(3, vol)], oriented=False)]
    cap_curves = set(_cap_curves(source)) | set(_cap_curves(target))
    curves = set()
    for s in surfs:
        curves |= set(_cap_curves(s))
    for c in curves:
        gmsh.model.mesh.setTransfiniteCurve(c, ncap if c in cap_curves else layers + 1)
    sides = [s for s in surfs if s not in (source, target)]
    _transfinite_sides([s for s in sides if not (tri_side and tri_side(s))], layers)
    if recombine_source:
        gmsh.model.mesh.setRecombine(2, source)
    if periodic is not None:
        gmsh.model.mesh.setPeriodic(2, [target], [source], periodic)
        gmsh.model.mesh.setRecombine(2, target)
    return sides


def _affine(A, t):
    return [A[0][0], A[0][1], A[0][2], t[0], A[1][0], A[1][1], A[1][2], t[1],
            A[2][0], A[2][1], A[2][2], t[2], 0, 0, 0, 1]


def _rot_z(a, sx=1.0, sy=1.0):
    c, s = math.cos(a), math.sin(a)
    return [[c * sx, -s * sy, 0], [s * sx, c * sy, 0], [0, 0, 1]]


def loft(out, made=False, name=None, source_quads=True, save_all=True, version=4.1, binary=False):
    """A loft between a circle (z = 0, r = 1) and an ellipse (semi-axes
    1.4, 0.8) turned by 30 degrees and shifted by (0.3, 0.2, 2).  The
    circle and the ellipse are four arcs each, so that the loft has four
    side faces, each four-sided.  The ellipse is an affine image of the
    circle and the loft is ruled, so every layer is an affine image of the
    source cap.  made=True: the target meshed with triangles (sweepls
    makes the cap).  Error cases: source_quads=False leaves the source in
    triangles; save_all=False writes only the physical groups' elements
    (gmsh's default), so the sides have none.  version, binary: the file's
    format."""
    name = name or ("loft_made" if made else "loft")
    _start(name)
    occ = gmsh.model.occ
    L, ncap = 6, 7
    ang = math.radians(30)
    A = _rot_z(ang, 1.4, 0.8)
    # the ellipse is the circle through the affine map: the loft joins each
    # circle point to its image (a ruled, untwisted loft)
    vols = _ruled_loft(_arcs(occ, 0, 0, 0, 1, 4), _affine(A, [0.3, 0.2, 2])[:12])
    _keep_only_volumes()
    vol = vols[0][1]
    surfs = [t for d, t in gmsh.model.getBoundary([(3, vol)], oriented=False)]
    src = [s for s in surfs if abs(_com(2, s)[2]) < 1e-9][0]
    tgt = [s for s in surfs if abs(_com(2, s)[2] - 2) < 1e-9][0]
    _sweep_setup(vol, src, tgt, L, ncap, periodic=None if made else _affine(A, [0.3, 0.2, 2]),
                 recombine_source=source_quads)
    _phys(2, [src], "source")
    _phys(2, [tgt], "target")
    _phys(3, [vol], "loft")
    if version < 3:  # MSH 2.2 keeps physical tags only without SaveAll: the sides get a group
        _phys(2, [t for t in surfs if t not in (src, tgt)], "sides")
        save_all = False
    gmsh.model.mesh.generate(2)
    gmsh.option.setNumber("Mesh.SaveAll", 1 if save_all else 0)
    path = _write(out, name + ".msh", binary=binary, version=version)
    nq = len(gmsh.model.mesh.getElementsByType(3, src)[0])
    return {"path": path, "hexes": nq * L, "affine": True, "made": made, "layers": L, "volumes": ["loft"]}


def pipe(out):
    """A disk (r = 0.3, four arcs) swept along a quarter circle of radius 2
    (addPipe): a rigid sweep, so every layer is a rigid image of the
    source cap."""
    _start("pipe")
    occ = gmsh.model.occ
    L, ncap = 16, 5
    arcs = _arcs(occ, 2, 0, 0, 0.3, 4)
    w = occ.addCurveLoop(arcs)
    disk = occ.addPlaneSurface([w])
    occ.rotate([(2, disk)], 2, 0, 0, 1, 0, 0, math.pi / 2)  # into the plane y = 0
    path_c = occ.addCircle(0, 0, 0, 2, angle1=0, angle2=math.pi / 2)
    wire = occ.addWire([path_c])
    out_dt = occ.addPipe([(2, disk)], wire)
    _keep_only_volumes()
    vol = [t for d, t in out_dt if d == 3][0]
    surfs = [t for d, t in gmsh.model.getBoundary([(3, vol)], oriented=False)]
    src = [s for s in surfs if abs(_com(2, s)[1]) < 1e-9 and abs(_com(2, s)[0] - 2) < 1e-6][0]
    tgt = [s for s in surfs if abs(_com(2, s)[0]) < 1e-9][0]
    # the end disk is the start disk turned by 90 degrees about z
    A = _rot_z(math.pi / 2)
    _sweep_setup(vol, src, tgt, L, ncap, periodic=_affine(A, [0, 0, 0]))
    _phys(2, [src], "source")
    _phys(2, [tgt], "target")
    _phys(3, [vol], "pipe")
    gmsh.model.mesh.generate(2)
    p = _write(out, "pipe.msh")
    nq = len(gmsh.model.mesh.getElementsByType(3, src)[0])
    return {"path": p, "hexes": nq * L, "affine": True, "rigid": True, "layers": L, "volumes": ["pipe"]}


def _arcs(occ, cx, cy, cz, r, n):
    """A circle of n arcs that share their end points (OCC joins them into
    one closed wire without gaps)."""
    c = occ.addPoint(cx, cy, cz)
    p = [occ.addPoint(cx + r * math.cos(2 * math.pi * k / n), cy + r * math.sin(2 * math.pi * k / n), cz)
         for k in range(n)]
    arcs = [occ.addCircleArc(p[k], c, p[(k + 1) % n]) for k in range(n)]
    occ.remove([(0, c)])  # the centre is no part of the model
    return arcs


def _keep_only_volumes():
    """Drop the construction entities (wires, copies, centres) that are no
    part of a volume: gmsh would mesh them as extra, duplicate entities."""
    occ = gmsh.model.occ
    occ.synchronize()
    keep = set(gmsh.model.getEntities(3))
    for d in (3, 2, 1):
        b = gmsh.model.getBoundary([e for e in keep if e[0] == d], combined=False, oriented=False)
        keep |= set((bd, abs(bt)) for bd, bt in b)
    drop = [e for d in (2, 1, 0) for e in gmsh.model.getEntities(d) if e not in keep]
    if drop:
        occ.remove(drop)
    occ.synchronize()


def _ruled_loft(curves, T):
    """The ruled loft between the face bounded by curves and its copy
    through the affine map T (12 numbers): the copy keeps the face's
    topology, so the loft joins each point to its image without gaps."""
    occ = gmsh.model.occ
    f0 = occ.addPlaneSurface([occ.addCurveLoop(curves)])
    f1 = occ.copy([(2, f0)])[0][1]
    occ.affineTransform([(2, f1)], T)
    occ.synchronize()
    w = [occ.addWire([abs(t) for d, t in gmsh.model.getBoundary([(2, f)], oriented=True)]) for f in (f0, f1)]
    return occ.addThruSections(w, makeSolid=True, makeRuled=True)


def _by_z(surfs, z):
    return [t for t in surfs if abs(_com(2, t)[2] - z) < 1e-9]


def holes(out, hole_layers=None, name="holes"):
    """The square [-1, 1]^2 with two round holes (r 0.3 at (+-0.45, 0))
    lofted to its copy scaled by 0.7, turned by 20 degrees and shifted by
    (0.2, 0.1, 1.5): a ruled loft between affine images, so every layer is
    an affine image of the source cap.  hole_layers: a different layer
    count on the holes' sides (an error case)."""
    _start(name)
    occ = gmsh.model.occ
    L, ncap = 5, 7
    A = _rot_z(math.radians(20), 0.7, 0.7)
    T = _affine(A, [0.2, 0.1, 1.5])[:12]

    def tr(x, y):
        return [sum(A[i][j] * v for j, v in enumerate((x, y, 0))) + (0.2, 0.1, 1.5)[i] for i in range(3)]

    def loft_of(pts, centre=None):
        """Ruled loft from the closed polygon (or circle about centre)
        through pts at z = 0 to its image (A is a similarity: circles stay
        circles), with shared points so that the wires have no gaps."""
        wires = []
        for z in (0, 1):
            q = [occ.addPoint(*(tr(x, y) if z else (x, y, 0))) for x, y in pts]
            if centre:
                c = occ.addPoint(*(tr(*centre) if z else (centre[0], centre[1], 0)))
                cur = [occ.addCircleArc(q[i], c, q[(i + 1) % len(q)]) for i in range(len(q))]
                occ.remove([(0, c)])
            else:
                cur = [occ.addLine(q[i], q[(i + 1) % len(q)]) for i in range(len(q))]
            wires.append(occ.addWire(cur))
        return occ.addThruSections(wires, makeSolid=True, makeRuled=True)

    outer = loft_of([(-1, -1), (1, -1), (1, 1), (-1, 1)])
    cut = []
    for cx in (-0.45, 0.45):
        cut += loft_of([(cx + 0.3 * math.cos(k * math.pi / 2), 0.3 * math.sin(k * math.pi / 2)) for k in range(4)],
                       centre=(cx, 0))
    res, _ = occ.cut(outer, cut)
    _keep_only_volumes()
    vol = res[0][1]
    surfs = [t for d, t in gmsh.model.getBoundary([(3, vol)], oriented=False)]
    src, tgt = _by_z(surfs, 0)[0], _by_z(surfs, 1.5)[0]
    # no periodic copy here (gmsh 4.8 does not pair the holes' curves after
    # the cut): the target is left unmeshed and sweepls makes it on its plane
    sides = _sweep_setup(vol, src, tgt, L, ncap)
    if hole_layers:
        for s in sides:
            bb = gmsh.model.getBoundingBox(2, s)
            if max(abs(v) for v in bb[:2] + bb[3:5]) < 0.95:  # a hole's side: inside the square
                for cc in _cap_curves(s):
                    if cc not in set(_cap_curves(src)) | set(_cap_curves(tgt)):
                        gmsh.model.mesh.setTransfiniteCurve(cc, hole_layers + 1)
    _phys(2, [src], "source")
    _phys(2, [tgt], "target")
    _phys(3, [vol], "holes")
    gmsh.model.mesh.generate(2)
    gmsh.model.mesh.clear([(2, tgt)])
    path = _write(out, name + ".msh")
    nq = len(gmsh.model.mesh.getElementsByType(3, src)[0])
    return {"path": path, "hexes": nq * L, "affine": True, "layers": L, "volumes": ["holes"], "made": True}


def plate(out):
    """A thin curved plate (paper's example 2): the rectangle [-1, 1] x
    [-0.6, 0.6] with a planar boundary and an inside that bulges up by 0.25
    (a filling surface through a raised centre point), and its copy 0.1
    higher; four planar sides, three layers.  The inner layers' boundaries
    are planar, so F flattens the bulge and folds the hexes; H keeps it."""
    _start("plate")
    occ = gmsh.model.occ
    L, ncap = 3, 11
    corners = [(-1, -0.6), (1, -0.6), (1, 0.6), (-1, 0.6)]
    caps, rims = [], []
    for z in (0, 0.1):
        p = [occ.addPoint(x, y, z) for x, y in corners]
        rim = [occ.addLine(p[i], p[(i + 1) % 4]) for i in range(4)]
        c = occ.addPoint(0, 0, z + 0.25)
        caps.append(occ.addSurfaceFilling(occ.addCurveLoop(rim), pointTags=[c]))
        occ.remove([(0, c)])
        rims.append((p, rim))
    sides = []
    for i in range(4):
        (p0, r0), (p1, r1) = rims
        v0 = occ.addLine(p0[i], p1[i])
        v1 = occ.addLine(p0[(i + 1) % 4], p1[(i + 1) % 4])
        sides.append((v0, v1))
    faces = []
    for i in range(4):
        (p0, r0), (p1, r1) = rims
        loop = occ.addCurveLoop([r0[i], sides[i][1], r1[i], sides[i][0]])
        faces.append(occ.addPlaneSurface([loop]))
    occ.removeAllDuplicates()
    occ.synchronize()
    vol = occ.addVolume([occ.addSurfaceLoop(caps + faces)])
    _keep_only_volumes()
    src, tgt = caps
    _sweep_setup(vol, src, tgt, L, ncap, periodic=_affine([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 0.1]))
    gmsh.model.mesh.setTransfiniteSurface(src)
    _phys(2, [src], "source")
    _phys(2, [tgt], "target")
    _phys(3, [vol], "plate")
    gmsh.model.mesh.generate(2)
    path = _write(out, "plate.msh")
    nq = len(gmsh.model.mesh.getElementsByType(3, src)[0])
    return {"path": path, "hexes": nq * L, "layers": L, "volumes": ["plate"]}


def block(out, transfinite_volume=False, name="block", clear_target=False):
    """The unit cube with its top face bulging up (four splines through
    points 0.25 above the edges' middles, a filling surface between them),
    every surface transfinite.  transfinite_volume: gmsh's transfinite
    volume (its hexes are the peer to compare with).  clear_target (an
    error case): the curved top left unmeshed, so there is no shape to make
    a cap on."""
    _start(name)
    occ = gmsh.model.occ
    n, L = 9, 8
    P = [occ.addPoint(x, y, z) for z in (0, 1) for x, y in [(0, 0), (1, 0), (1, 1), (0, 1)]]
    mids = [occ.addPoint(x, y, 1.25) for x, y in [(0.5, 0), (1, 0.5), (0.5, 1), (0, 0.5)]]
    bot = [occ.addLine(P[i], P[(i + 1) % 4]) for i in range(4)]
    top = [occ.addSpline([P[4 + i], mids[i], P[4 + (i + 1) % 4]]) for i in range(4)]
    occ.remove([(0, m) for m in mids])
    ver = [occ.addLine(P[i], P[4 + i]) for i in range(4)]
    sb = occ.addPlaneSurface([occ.addCurveLoop(bot)])
    st = occ.addSurfaceFilling(occ.addCurveLoop(top))
    sides = [occ.addSurfaceFilling(occ.addCurveLoop([bot[i], ver[(i + 1) % 4], top[i], ver[i]])) for i in range(4)]
    vol = occ.addVolume([occ.addSurfaceLoop([sb, st] + sides)])
    _keep_only_volumes()
    for c in bot + top:
        gmsh.model.mesh.setTransfiniteCurve(c, n)
    for c in ver:
        gmsh.model.mesh.setTransfiniteCurve(c, L + 1)
    for s in [sb, st] + sides:
        gmsh.model.mesh.setTransfiniteSurface(s)
        gmsh.model.mesh.setRecombine(2, s)
    _phys(2, [sb], "source")
    _phys(2, [st], "target")
    _phys(3, [vol], "block")
    if transfinite_volume:
        gmsh.model.mesh.setTransfiniteVolume(vol)
        gmsh.model.mesh.generate(3)
    else:
        gmsh.model.mesh.generate(2)
    if clear_target:
        gmsh.model.mesh.clear([(2, st)])
    path = _write(out, name + ".msh")
    return {"path": path, "hexes": (n - 1) ** 2 * L, "layers": L, "volumes": ["block"]}


def _disk_extrusion(occ, r, n_arc):
    return occ.addPlaneSurface([occ.addCurveLoop(_arcs(occ, 0, 0, 0, r, 4))])


def stack(out):
    """Two volumes stacked on a shared face: a disk (four arcs) extruded
    by 1 (volume A) and A's top extruded by 1 again (volume B), without
    gmsh's extrusion layers.  The middle face is target:A and source:B and
    is meshed with triangles, so sweepls makes it; the top face is a
    periodic copy of the bottom, so B's target matches the made cap."""
    _start("stack")
    occ = gmsh.model.occ
    L, ncap = 4, 6
    d0 = _disk_extrusion(occ, 1, ncap)
    e1 = occ.extrude([(2, d0)], 0, 0, 1)
    mid = e1[0][1]
    va = e1[1][1]
    e2 = occ.extrude([(2, mid)], 0, 0, 1)
    top, vb = e2[0][1], e2[1][1]
    _keep_only_volumes()
    _sweep_setup(va, d0, mid, L, ncap)
    _sweep_setup(vb, mid, top, L, ncap, recombine_source=False)  # the middle stays triangles
    gmsh.model.mesh.setPeriodic(2, [top], [d0], _affine([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 2]))
    gmsh.model.mesh.setRecombine(2, top)
    _phys(2, [d0], "source:A")
    _phys(2, [mid], "target:A")
    _phys(2, [mid], "source:B")
    _phys(2, [top], "target:B")
    _phys(3, [va], "A")
    _phys(3, [vb], "B")
    gmsh.model.mesh.generate(2)
    path = _write(out, "stack.msh")
    nq = len(gmsh.model.mesh.getElementsByType(3, d0)[0])
    return {"path": path, "hexes": 2 * nq * L, "layers": L, "volumes": ["A", "B"], "made": True,
            "shared": mid}


def side(out, drop_target_of=None, name="side", tri_side_of=None):
    """Two boxes side by side, [0,1]^3 and [1,2] x [0,1]^2, sharing the
    face x = 1 (a linking side of both); bottoms "source", tops "target"
    (periodic copies).  Error cases, where the other volume must still be
    swept: drop_target_of leaves that volume's top out of "target";
    tri_side_of meshes that volume's side y = 0 with triangles."""
    _start(name)
    occ = gmsh.model.occ
    L, ncap = 4, 6
    a = occ.addBox(0, 0, 0, 1, 1, 1)
    b = occ.addBox(1, 0, 0, 1, 1, 1)
    res, _ = occ.fragment([(3, a)], [(3, b)])
    occ.synchronize()
    vols = [t for d, t in res if d == 3]
    names = {}
    tops, bots = [], []
    for vol in vols:
        surfs = [t for d, t in gmsh.model.getBoundary([(3, vol)], oriented=False)]
        s0, s1 = _by_z(surfs, 0)[0], _by_z(surfs, 1)[0]
        nm = "left" if _com(3, vol)[0] < 1 else "right"
        tri = (lambda t: abs(_com(2, t)[1]) < 1e-9) if nm == tri_side_of else None
        _sweep_setup(vol, s0, s1, L, ncap, tri_side=tri)
        gmsh.model.mesh.setPeriodic(2, [s1], [s0], _affine([[1, 0, 0], [0, 1, 0], [0, 0, 1]], [0, 0, 1]))
        gmsh.model.mesh.setRecombine(2, s1)
        names[vol] = nm
        bots.append(s0)
        if nm != drop_target_of:
            tops.append(s1)
    _phys(2, bots, "source")
    _phys(2, tops, "target")
    for vol in vols:
        _phys(3, [vol], names[vol])
    gmsh.model.mesh.generate(2)
    path = _write(out, name + ".msh")
    nq = sum(len(gmsh.model.mesh.getElementsByType(3, s)[0]) for s in bots)
    return {"path": path, "hexes": nq * L, "layers": L, "volumes": ["left", "right"]}


def _cap_for_extrusion(occ):
    """A rounded cap: the rectangle [0,1] x [0,0.6] with a half disk on its
    right side, meshed with unstructured quads."""
    r = occ.addRectangle(0, 0, 0, 1, 0.6)
    d = occ.addDisk(1, 0.3, 0, 0.3, 0.3)
    res, _ = occ.fuse([(2, r)], [(2, d)])
    return res[0][1]


def extruded(out, revolve=False):
    """gmsh extrudes (translation by (0.2, 0.1, 1.2)) or revolves (60
    degrees about the y axis through x = -0.5) a rounded cap with its
    extrusion layers; the boundary mesh goes to sweepls, the volume mesh
    gmsh made is the reference: every layer is an affine image of the cap,
    so H must give gmsh's nodes."""
    name = "revolved" if revolve else "extruded"
    _start(name)
    occ = gmsh.model.occ
    L = 6
    cap = _cap_for_extrusion(occ)
    if revolve:
        ex = occ.revolve([(2, cap)], -0.5, 0, 0, 0, 1, 0, math.pi / 3, numElements=[L], recombine=True)
    else:
        ex = occ.extrude([(2, cap)], 0.2, 0.1, 1.2, numElements=[L], recombine=True)
    occ.synchronize()
    top, vol = ex[0][1], ex[1][1]
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.12)
    gmsh.model.mesh.setRecombine(2, cap)
    _phys(2, [cap], "source")
    _phys(2, [top], "target")
    _phys(3, [vol], name)
    gmsh.model.mesh.generate(2)
    path = _write(out, name + ".msh")
    nq = len(gmsh.model.mesh.getElementsByType(3, cap)[0])
    gmsh.model.mesh.generate(3)
    ref = _write(out, name + "_gmsh3d.msh")
    return {"path": path, "reference": ref, "hexes": nq * L, "layers": L, "affine": True, "volumes": [name]}


def notch(out):
    """The unit square (z = 0, its top edge in two) swept to a polygon
    whose top edge dips to a notch at (0.5, 0.1) (z = 1), five ruled sides,
    the target left unmeshed: the projection cannot follow the notch and
    the made cap folds, which sweepls must report."""
    _start("notch")
    geo = gmsh.model.geo
    L = 4
    bot = [(0, 0), (1, 0), (1, 1), (0.5, 1), (0, 1)]
    top = [(0, 0), (1, 0), (1, 1), (0.5, 0.1), (0, 1)]
    pb = [geo.addPoint(x, y, 0) for x, y in bot]
    pt = [geo.addPoint(x, y, 1) for x, y in top]
    lb = [geo.addLine(pb[i], pb[(i + 1) % 5]) for i in range(5)]
    lt = [geo.addLine(pt[i], pt[(i + 1) % 5]) for i in range(5)]
    lv = [geo.addLine(pb[i], pt[i]) for i in range(5)]
    sb = geo.addPlaneSurface([geo.addCurveLoop(lb)])
    st = geo.addPlaneSurface([geo.addCurveLoop(lt)])
    sides = [geo.addSurfaceFilling([geo.addCurveLoop([lb[i], lv[(i + 1) % 5], -lt[i], -lv[i]])]) for i in range(5)]
    vol = geo.addVolume([geo.addSurfaceLoop([sb, st] + sides)])
    geo.synchronize()
    for i in range(5):  # 24 boundary edges: an even count, all quads
        gmsh.model.mesh.setTransfiniteCurve(lb[i], 4 if i in (2, 3) else 7)
        gmsh.model.mesh.setTransfiniteCurve(lt[i], 4 if i in (2, 3) else 7)
    for c in lv:
        gmsh.model.mesh.setTransfiniteCurve(c, L + 1)
    for s in sides:
        gmsh.model.mesh.setTransfiniteSurface(s)
        gmsh.model.mesh.setRecombine(2, s)
    gmsh.model.mesh.setRecombine(2, sb)
    _phys(2, [sb], "source")
    _phys(2, [st], "target")
    _phys(3, [vol], "notch")
    gmsh.model.mesh.generate(2)
    gmsh.model.mesh.clear([(2, st)])
    path = _write(out, "notch.msh")
    return {"path": path, "volumes": ["notch"], "fails": "would tangle"}


MODELS = {
    "loft": loft,
    "loft_made": lambda out: loft(out, made=True),
    "pipe": pipe,
    "holes": holes,
    "holes_layers": lambda out: holes(out, hole_layers=7, name="holes_layers"),
    "plate": plate,
    "block": block,
    "block_gmsh3d": lambda out: block(out, transfinite_volume=True, name="block_gmsh3d"),
    "stack": stack,
    "side": side,
    "side_notarget": lambda out: side(out, drop_target_of="right", name="side_notarget"),
    "extruded": extruded,
    "revolved": lambda out: extruded(out, revolve=True),
    "notch": notch,
    "loft_binary": lambda out: loft(out, name="loft_binary", binary=True),
    "loft_v22": lambda out: loft(out, name="loft_v22", version=2.2),
    "loft_tri_source": lambda out: loft(out, name="loft_tri_source", source_quads=False),
    "loft_saveall0": lambda out: loft(out, name="loft_saveall0", save_all=False),
    "side_tri": lambda out: side(out, tri_side_of="left", name="side_tri"),
    "block_no_shape": lambda out: block(out, name="block_no_shape", clear_target=True),
}
if __name__ == "__main__":
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    names = sys.argv[2:] or list(MODELS)
    gmsh.initialize(["gmsh", "-v", "0"])
    for n in names:
        print(n, MODELS[n](out))
    gmsh.finalize()

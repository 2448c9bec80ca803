#!/usr/bin/python3
"""Writes the bad-input files of tests/bad/ (run once; the files are kept
in the repository, TABLE.tsv says what each must give)."""
import math

def w(name, text):
    with open(name, "w") as f:
        f.write(text)

H = "sweepls-batch 1\n"
TRI = "0 0 0  0 0 1\n1 0 0  1 0 1\n0 1 0  0 1 1\n"
SQ = "0 0 0  0 0 1\n1 0 0  1 0 1\n1 1 0  1 1 1\n0 1 0  0 1 1\n"
def prob(name, pairs, n=None, inner=""):
    lines = pairs.strip("\n").split("\n")
    return "problem %s\nloop %d\n%s\n%send\n" % (name, len(lines) if n is None else n, "\n".join(lines), inner)

# ---- batch: format errors (exit 2) ----
w("batch_truncated.batch", H + "problem p\nloop 3\n0 0 0  0 0 1\n1 0 0  1 0 1\n")
w("batch_magic.batch", "sweepls-bitch 1\n" + prob("p", TRI))
w("batch_version.batch", "sweepls-batch 7\n" + prob("p", TRI))
w("batch_count_more.batch", H + prob("p", TRI, n=4))
w("batch_count_less.batch", H + "problem p\nloop 2\n" + TRI + "end\n")
w("batch_count_sizemax.batch", H + "problem p\nloop 18446744073709551615\n" + TRI + "end\n")
w("batch_count_sizemax1.batch", H + "problem p\nloop 18446744073709551616\n" + TRI + "end\n")
w("batch_count_negative.batch", H + "problem p\nloop -3\n" + TRI + "end\n")
w("batch_inner_count.batch", H + prob("p", TRI, inner="inner 2\n0.2 0.2 0\n"))
w("batch_short_line.batch", H + "problem p\nloop 3\n0 0 0  0 0 1\n1 0 0  1 0\n0 1 0  0 1 1\nend\n")
w("batch_10gb.batch", H + "problem p\nloop 999999999\n" + TRI + "end\n")
# ---- batch: per-problem bad values (exit 1, the JSON line has the status) ----
w("batch_nan.batch", H + prob("p", "0 0 0  0 0 1\n1 0 nan  1 0 1\n0 1 0  0 1 1\n"))
w("batch_inf.batch", H + prob("p", "0 0 0  0 0 1\n1 0 0  1 0 1\n0 1 0  0 -inf 1\n"))
w("batch_two_points.batch", H + prob("p", "0 0 0  0 0 1\n1 0 0  1 0 1\n"))
w("batch_coincident.batch", H + prob("p", "1 2 3  4 5 6\n1 2 3  4 5 6\n1 2 3  4 5 6\n1 2 3  4 5 6\n"))
w("batch_collinear.batch", H + prob("p", "0 0 0  0 0 1\n1 1 1  1 1 2\n2 2 2  2 2 3\n3 3 3  3 3 4\n"))
# figure-eight: two lobes run in opposite senses, the pseudo-area cancels
w("batch_figure_eight.batch", H + prob("p", "0 0 0  0 0 5\n1 1 0  1 1 5\n1 0 0  1 0 5\n0 0 0  0 0 5\n-1 0 0  -1 0 5\n-1 -1 0  -1 -1 5\n"))
# ---- batch: huge but valid: 1e6 offsets, 1e-3 features ----
def feature_problem(o, name):
    import random
    rnd = random.Random(4)
    pts = []
    for i in range(12):
        a = 2 * math.pi * i / 12
        x = (1e-3 * math.cos(a), 1e-3 * math.sin(a), 2e-4 * math.sin(3 * a))
        # an affine map with a rotation about z, a stretch and a shift of 2e-3
        y = (0.8 * x[0] - 0.6 * x[1] + 2e-3, 0.6 * x[0] + 0.8 * x[1], 1.5 * x[2] + 1e-3)
        pts.append((x, y))
    inner = [(2e-4, 1e-4, 0.0), (-3e-4, 2e-4, 1e-5), (0.0, 0.0, 0.0)]
    s = "problem %s\nloop %d\n" % (name, len(pts))
    for x, y in pts:
        s += "%.17g %.17g %.17g  %.17g %.17g %.17g\n" % tuple([c + o for c in x] + [c + o for c in y])
    s += "inner %d\n" % len(inner)
    for z in inner:
        s += "%.17g %.17g %.17g\n" % tuple(c + o for c in z)
    return s + "end\n"
w("batch_offset0.batch", H + feature_problem(0.0, "features"))
w("batch_offset1e6.batch", H + feature_problem(1e6, "features"))

# ---- volumes: a 2x2 quad square cap, 3 element layers ----
def volume(nodes=None, quads=None, target=None, layers=3, blocks=None, header="sweepls-volume 1 v",
           ncount=None, qcount=None, offset=0.0, tail="end\n"):
    if nodes is None:
        nodes = [(i * 1e-3 * 0.5, j * 1e-3 * 0.5, 0.0) for j in range(3) for i in range(3)]
    if quads is None:
        quads = [(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 8, 7)]
    if target is None:
        target = [(x, y, z + 3e-3) for x, y, z in nodes]
    bnd = [0, 1, 2, 3, 5, 6, 7, 8]
    if blocks is None:
        blocks = [[(nodes[b][0], nodes[b][1], nodes[b][2] + 1e-3 * k) for b in bnd] for k in range(1, layers)]
    f = lambda p: "%.17g %.17g %.17g\n" % tuple(c + offset for c in p)
    s = header + "\nnodes %s\n" % (len(nodes) if ncount is None else ncount)
    s += "".join(f(p) for p in nodes)
    s += "quads %s\n" % (len(quads) if qcount is None else qcount)
    s += "".join("%d %d %d %d\n" % q for q in quads)
    s += "target\n" + "".join(f(p) for p in target)
    s += "layers %d\n" % layers
    for b in blocks:
        s += "layer\n" + "".join(f(p) for p in b)
    return s + tail
good = volume()
w("vol_good.vol", good)
w("vol_truncated.vol", good[: len(good) // 2])
w("vol_magic.vol", volume(header="sweepls-valume 1 v"))
w("vol_version.vol", volume(header="sweepls-volume 9 v"))
w("vol_count_nodes.vol", volume(ncount=10))
w("vol_count_sizemax.vol", volume(ncount="18446744073709551615"))
w("vol_count_negative.vol", volume(qcount="-4"))
w("vol_10gb.vol", volume(ncount="400000000"))
w("vol_index_range.vol", volume(quads=[(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 9, 7)]))
nan_nodes = [(i * 5e-4, j * 5e-4, 0.0) for j in range(3) for i in range(3)]
nan_nodes[4] = (float("nan"), 5e-4, 0.0)
w("vol_nan.vol", volume(nodes=nan_nodes, target=[(5e-4 * (k % 3), 5e-4 * (k // 3), 3e-3) for k in range(9)]))
inf_t = [(5e-4 * (k % 3), 5e-4 * (k // 3), 3e-3) for k in range(9)]
inf_t[4] = (5e-4, 5e-4, float("inf"))
w("vol_inf.vol", volume(target=inf_t))
# a third quad on the edge 1-4 (a fin): non-manifold
fin_nodes = [(i * 5e-4, j * 5e-4, 0.0) for j in range(3) for i in range(3)] + [(5e-4, 0, 5e-4), (5e-4, 5e-4, 5e-4)]
w("vol_nonmanifold.vol", volume(nodes=fin_nodes, quads=[(0, 1, 4, 3), (1, 2, 5, 4), (3, 4, 7, 6), (4, 5, 8, 7), (1, 4, 10, 9)],
                                target=[(x, y, z + 3e-3) for x, y, z in fin_nodes], layers=1, blocks=[]))
# two quads that share only node 4 (a bow tie): the boundary passes node 4
# twice and does not close into simple loops
bt = [(0, 0, 0), (5e-4, 0, 0), (0, 5e-4, 0), (5e-4, 5e-4, 0), (1e-3, 5e-4, 0), (5e-4, 1e-3, 0), (1e-3, 1e-3, 0)]
w("vol_open_boundary.vol", volume(nodes=bt, quads=[(0, 1, 3, 2), (3, 4, 6, 5)],
                                  target=[(x, y, 3e-3) for x, y, z in bt], layers=1, blocks=[]))
# target cap squashed onto a line: zero vector area, it cannot fit its boundary
w("vol_target_misfit.vol", volume(target=[(i * 5e-4 + j * 1e-4, 0.0, 3e-3) for j in range(3) for i in range(3)]))
w("vol_zero_layers.vol", volume(layers=0, blocks=[]))
w("vol_layer_lines.vol", volume(blocks=[[(0, 0, 1e-3)] * 7, [(0, 0, 2e-3)] * 8]))
w("vol_unused_node.vol", volume(nodes=[(i * 5e-4, j * 5e-4, 0.0) for j in range(3) for i in range(3)] + [(9, 9, 9)],
                                target=[(i * 5e-4, j * 5e-4, 3e-3) for j in range(3) for i in range(3)] + [(9, 9, 9)]))
w("vol_offset0.vol", volume(nodes=[(i * 5e-4, j * 5e-4, 1e-4 * ((i * j) % 2)) for j in range(3) for i in range(3)]))
w("vol_offset1e6.vol", volume(nodes=[(i * 5e-4, j * 5e-4, 1e-4 * ((i * j) % 2)) for j in range(3) for i in range(3)], offset=1e6))

# ---- meshes (sweepls quality) ----
VTK = "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n"
CUBE = "0 0 0 1 0 0 1 1 0 0 1 0\n0 0 1 1 0 1 1 1 1 0 1 1\n"
w("mesh_truncated.vtk", VTK + "POINTS 8 double\n0 0 0 1 0 0 1 1 0\n")
w("mesh_magic.vtk", "# vtk DataFile Vers 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n" + CUBE)
w("mesh_10gb.vtk", VTK + "POINTS 500000000 double\n" + CUBE)
w("mesh_count_sizemax.vtk", VTK + "POINTS 8 double\n" + CUBE + "CELLS 18446744073709551615 9\n8 0 1 2 3 4 5 6 7\nCELL_TYPES 1\n12\n")
w("mesh_index_range.vtk", VTK + "POINTS 8 double\n" + CUBE + "CELLS 1 9\n8 0 1 2 3 4 5 6 8\nCELL_TYPES 1\n12\n")
w("mesh_nan.vtk", VTK + "POINTS 8 double\n" + CUBE.replace("1 1 1", "1 nan 1") + "CELLS 1 9\n8 0 1 2 3 4 5 6 7\nCELL_TYPES 1\n12\n")
MSH = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n8\n" + "".join(
    "%d %s\n" % (i + 1, " ".join(CUBE.split()[3 * i:3 * i + 3])) for i in range(8)) + "$EndNodes\n"
w("mesh_version.msh", MSH.replace("2.2 0 8", "3.0 0 8"))
w("mesh_truncated.msh", MSH[:-10])
w("mesh_node_tag.msh", MSH + "$Elements\n1\n1 5 2 0 1 1 2 3 4 5 6 7 9\n$EndElements\n")
w("mesh_10gb.msh", MSH.replace("$Nodes\n8\n", "$Nodes\n700000000\n"))

# ---- nothing lost: ten problems, the seventh bad (a NaN) ----
def ten():
    import random
    rnd = random.Random(10)
    s = H
    for p in range(10):
        m = 5 + p
        th = 0.3 * p
        c, sn = math.cos(th), math.sin(th)
        s += "problem p%d\nloop %d\n" % (p, m)
        for i in range(m):
            a = 2 * math.pi * i / m
            x = (math.cos(a) * (1 + 0.1 * p), math.sin(a), 0.05 * rnd.uniform(-1, 1))
            y = (c * x[0] - sn * x[1] + p, sn * x[0] + c * x[1], x[2] + 2.0)
            if p == 6 and i == 2:
                x = (x[0], float("nan"), x[2])
            s += "%.17g %.17g %.17g  %.17g %.17g %.17g\n" % (x + y)
        s += "inner 2\n0.1 0.2 0\n-0.3 0.1 0.01\nend\n"
    return s
w("ten_one_bad.batch", ten())

# regression (fuzz_msh): an unknown section that never ends; the message
# used to print the section name from a reused line buffer
w("mesh_unclosed_section.msh", "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Foo\n" + "x " * 300 + "\n1 2 3\n")

# ---- gmsh models (issue 8): edits of the box model tests/data/models/ keeps
# (a periodic 3 x 3 x 3 box gmsh wrote, ASCII and binary) ----
BOX = open("../data/models/box.msh").read()
BOXB = open("../data/models/box_bin.msh", "rb").read()

def edit(text, old, new):
    assert text.count(old) == 1, old
    return text.replace(old, new)

w("model_truncated.msh", "\n".join(BOX.split("\n")[:200]) + "\n")
w("model_version.msh", edit(BOX, "4.1 0 8", "3.0 0 8"))
w("model_elem_type.msh", edit(BOX, "\n2 5 3 9\n", "\n2 5 99 9\n"))
w("model_node_tag.msh", edit(BOX, "\n1 2 11 25 17 \n", "\n1 2 11 25 999 \n"))
w("model_dup_entity.msh", edit(BOX, "\n6 -9.999999994736442e-08 -9.999999994736442e-08 1.9999999",
                               "\n5 -9.999999994736442e-08 -9.999999994736442e-08 1.9999999"))
w("model_quote.msh", edit(BOX, '2 1 "source"', '2 1 "source'))
w("model_nodes_huge.msh", edit(BOX, "$Nodes\n27 56 1 56\n0 1 0 1\n", "$Nodes\n27 56 1 56\n0 1 0 999999999999\n"))
# two more source quads on the edge (2, 11): three quads on one edge
w("model_nonmanifold.msh", edit(edit(BOX, "\n2 5 3 9\n", "\n2 5 3 11\n97 2 11 29 19 \n98 11 2 30 20 \n"),
                                "$Elements\n26 98 1 98\n", "$Elements\n26 100 1 98\n"))
w("model_no_source.msh", edit(BOX, '2 1 "source"', '2 1 "sourc"'))
# binary: cut inside the nodes; a node block of dimension 7; data size 4
nodes_at = BOXB.index(b"$Nodes\n") + 7
with open("model_bin_truncated.msh", "wb") as f:
    f.write(BOXB[:nodes_at + 200])
with open("model_bin_dim.msh", "wb") as f:
    f.write(BOXB[:nodes_at + 32] + b"\x07\x00\x00\x00" + BOXB[nodes_at + 36:])
with open("model_bin_datasize.msh", "wb") as f:
    f.write(BOXB.replace(b"4.1 1 8", b"4.1 1 4", 1))

#!/usr/bin/env python3
"""A small batch of every kind of problem the projector kernels must handle
(deterministic): m from 3 to 300 around the segment sizes (8, 16, 32, 64 x 4),
holes, planar, near-planar, far from the origin, degenerate, too few points,
NaN / Inf in pairs and in inner points, problems without inner points.
Every problem has a user line (for --functional H-user).
usage: make_mix.py OUT.batch"""
import math
import random
import sys


def loop(m, r, z_bump, phase, cw=False, cx=0.0, cy=0.0):
    pts = []
    for i in range(m):
        t = 2 * math.pi * i / m + phase
        if cw:
            t = -t
        pts.append((cx + r * math.cos(t), cy + 0.7 * r * math.sin(t), z_bump * math.cos(2 * t)))
    return pts


def image(p, off):
    x, y, z = p
    return (1.05 * x - 0.2 * y + 0.01 * z + off[0], 0.15 * x + 0.95 * y + 0.02 * z + off[1], 0.9 * z + 0.3 + off[2])


def write_problem(f, name, loops, inner, shift=(0.0, 0.0, 0.0), bad=None):
    f.write("problem %s\n" % name)
    for li, lp in enumerate(loops):
        f.write("loop %d\n" % len(lp))
        for pi, p in enumerate(lp):
            x = [p[k] + shift[k] for k in range(3)]
            y = list(image(p, shift))
            if bad == "pair" and li == 0 and pi == len(lp) // 2:
                x[1] = float("inf")
            f.write("%.17g %.17g %.17g  %.17g %.17g %.17g\n" % tuple(x + y))
    if inner:
        f.write("inner %d\n" % len(inner))
        for qi, q in enumerate(inner):
            v = [q[k] + shift[k] for k in range(3)]
            if bad == "inner" and qi == len(inner) - 1:
                v[2] = float("nan")
            f.write("%.17g %.17g %.17g\n" % tuple(v))
    f.write("user 0.1 0.2 0.97467943448089633 0.12 0.18 0.97602766352106946\n")
    f.write("end\n")


def main():
    rnd = random.Random(2026)
    out = open(sys.argv[1], "w")
    out.write("sweepls-batch 1\n")
    for m in (3, 4, 5, 7, 8, 9, 16, 31, 32, 33, 64, 65, 127, 128, 129, 257, 300):
        inner = [(rnd.uniform(-0.5, 0.5), rnd.uniform(-0.3, 0.3), rnd.uniform(-0.05, 0.05))
                 for _ in range(rnd.choice((0, 1, 5, 37)))]
        write_problem(out, "m%d" % m, [loop(m, 1.0, 0.1, 0.3)], inner)
    holes = [loop(40, 2.0, 0.2, 0.1), loop(12, 0.3, 0.0, 0.0, True, -0.8, 0.0), loop(12, 0.3, 0.0, 0.0, True, 0.8, 0.0)]
    write_problem(out, "holes", holes, [(0.0, 0.5, 0.0), (0.0, -0.5, 0.0)])
    write_problem(out, "planar", [loop(20, 1.0, 0.0, 0.2)], [(0.1, 0.1, 0.0)])
    write_problem(out, "near_planar", [loop(70, 1.0, 1e-7, 0.2)], [(0.1, 0.1, 0.0)] * 3)
    write_problem(out, "far", [loop(50, 1e-3, 1e-4, 0.5)], [(1e-4, 2e-4, 0.0)], shift=(1e6, -2e6, 3e5))
    write_problem(out, "collinear", [[(0.1 * i, 0.2 * i, 0.0) for i in range(10)]], [(0.0, 0.0, 0.0)])
    write_problem(out, "too_few", [loop(2, 1.0, 0.1, 0.0)], [(0.0, 0.0, 0.0)])
    write_problem(out, "two_loops_one_short", [loop(10, 1.0, 0.1, 0.0), loop(2, 0.1, 0.0, 0.0, True)], [])
    write_problem(out, "inf_pair", [loop(33, 1.0, 0.1, 0.0)], [(0.0, 0.0, 0.0)], bad="pair")
    write_problem(out, "nan_inner", [loop(66, 1.0, 0.1, 0.0)], [(0.0, 0.1, 0.0)] * 9, bad="inner")
    write_problem(out, "no_inner", [loop(17, 1.0, 0.1, 0.0)], [])
    out.close()


if __name__ == "__main__":
    main()

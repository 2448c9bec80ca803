#!/usr/bin/python3
"""Functionals G and F far from the origin against exact rational arithmetic
(issue 9).

Problems of size about 1 (non-planar loops, Y an affine image of X a layer
away, plus noise) are placed at offsets of 1 to 1e9 times their size.  The
coordinates are doubles (written with %.17g, which strtod reads back to the
same bits), so Fraction(float(text)) is exactly what the CLI computes with.
From them, with fractions.Fraction:
  F: A_F = Syx Sxx^-1 (centred moments; X is non-planar, so Sxx is invertible);
  G: x~ = x - 2 cX + cY, y~ = y - cX, A_G = (sum y~ x~^T)(sum x~ x~^T)^-1.
Both backends must give A with max |A - A_exact| / max |A_exact| <= tol:
double 1e-12 (the problems are well conditioned: w1/w3 of X about 3, of the
G matrix about 5; the kernels square the condition through the moments, so
a few hundred eps), float 1e-5 (eps_float 6e-8 times the same factors); the
kernels in float both ways, shifted on the device (zero-copy) and by the
host (SWEEPLS_TRANSFER=pipeline).  Measured: 2e-16 .. 7e-16 in double, at
most 4e-7 in float, at every offset.
Before the fix, A_G in double was off by 2e-8 at an offset of 3e5 and by
about 1e-4 at 1e9, because cY - cX was formed from the two large centroids.
usage: g_exact.py SWEEPLS WORKDIR"""
import json
import math
import os
import random
import subprocess
import sys
from fractions import Fraction as Fr

OFFSETS = [0.0, 1e3, 3e5, 1e6, 1e8, 1e9]
TOL = {"double": 1e-12, "float": 1e-5}


def problems():
    rnd = random.Random(99)
    out = []
    for k, off in enumerate(OFFSETS):
        for rep in range(3):
            m = 12 + 7 * rep
            o = [off * rnd.uniform(0.5, 1.0) * s for s in (1, -1, 1)]
            xs, ys = [], []
            for i in range(m):
                t = 2 * math.pi * i / m
                p = (math.cos(t), 0.6 * math.sin(t), 0.3 * math.cos(2 * t) + 0.1 * math.sin(3 * t))
                q = (1.1 * p[0] - 0.1 * p[1] + 0.02, 0.05 * p[0] + 0.9 * p[1] + 0.03 * p[2], 0.8 * p[2] + 0.5)
                xs.append([o[a] + p[a] for a in range(3)])
                ys.append([o[a] + q[a] + 1e-3 * rnd.uniform(-1, 1) for a in range(3)])
            out.append(("off%d_%d" % (k, rep), off, xs, ys))
    return out


def write_batch(path, probs):
    with open(path, "w") as f:
        f.write("sweepls-batch 1\n")
        for name, _, xs, ys in probs:
            f.write("problem %s\nloop %d\n" % (name, len(xs)))
            for x, y in zip(xs, ys):
                f.write("%.17g %.17g %.17g  %.17g %.17g %.17g\n" % tuple(x + y))
            f.write("end\n")


def inv3(M):
    a, b, c = M[0]
    d, e, f = M[1]
    g, h, i = M[2]
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    adj = [[e * i - f * h, c * h - b * i, b * f - c * e],
           [f * g - d * i, a * i - c * g, c * d - a * f],
           [d * h - e * g, b * g - a * h, a * e - b * d]]
    return [[adj[r][s] / det for s in range(3)] for r in range(3)]


def exact_maps(xs, ys):
    """A_F and A_G of one problem in exact rationals."""
    X = [[Fr(float("%.17g" % v)) for v in x] for x in xs]
    Y = [[Fr(float("%.17g" % v)) for v in y] for y in ys]
    m = len(X)
    cx = [sum(p[a] for p in X) / m for a in range(3)]
    cy = [sum(p[a] for p in Y) / m for a in range(3)]

    def fit(P, Q):
        S = [[sum(p[r] * p[c] for p in P) for c in range(3)] for r in range(3)]
        C = [[sum(q[r] * p[c] for p, q in zip(P, Q)) for c in range(3)] for r in range(3)]
        Si = inv3(S)
        return [[sum(C[r][k] * Si[k][c] for k in range(3)) for c in range(3)] for r in range(3)]

    xh = [[p[a] - cx[a] for a in range(3)] for p in X]
    yh = [[q[a] - cy[a] for a in range(3)] for q in Y]
    xt = [[p[a] - 2 * cx[a] + cy[a] for a in range(3)] for p in X]
    yt = [[q[a] - cx[a] for a in range(3)] for q in Y]
    return {"F": fit(xh, yh), "G": fit(xt, yt)}


def run(sweepls, batch, backend, fn, prec, transfer):
    env = dict(os.environ)
    if transfer:
        env["SWEEPLS_TRANSFER"] = transfer
    r = subprocess.run([sweepls, "project", "--backend", backend, "--functional", fn, "--precision", prec, batch],
                       capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise RuntimeError("%s %s %s exited %d: %s" % (backend, fn, prec, r.returncode, r.stderr.strip()))
    return [json.loads(line) for line in r.stdout.splitlines()]


def main():
    sweepls, work = sys.argv[1], sys.argv[2]
    os.makedirs(work, exist_ok=True)
    batch = os.path.join(work, "far.batch")
    probs = problems()
    write_batch(batch, probs)
    exact = [exact_maps(xs, ys) for _, _, xs, ys in probs]
    have_device = subprocess.run([sweepls, "devices"], capture_output=True, text=True).returncode == 0
    runs = [("reference", "double", None)]
    if have_device:
        runs += [("opencl", p, t) for p in ("double", "float") for t in ("zero-copy", "pipeline")]
    fails = 0
    for backend, prec, transfer in runs:
        for fn in ("F", "G"):
            res = run(sweepls, batch, backend, fn, prec, transfer)
            worst = {}
            for (name, off, _, _), ex, r in zip(probs, exact, res):
                if r["status"] != "ok":
                    print("FAIL: %s %s %s %s %s: status %s" % (backend, prec, transfer, fn, name, r["status"]))
                    fails += 1
                    continue
                E = ex[fn]
                scale = max(abs(float(v)) for row in E for v in row)
                err = max(abs(Fr(r["A"][i][j]) - E[i][j]) for i in range(3) for j in range(3))
                rel = float(err) / scale
                worst[off] = max(worst.get(off, 0.0), rel)
                if not rel <= TOL[prec]:
                    print("FAIL: %s %s %s %s %s (offset %g): A off by %.3g relative (tol %g)" %
                          (backend, prec, transfer, fn, name, off, rel, TOL[prec]))
                    fails += 1
            print("%-9s %-6s %-9s %s: largest relative error of A by offset: %s" %
                  (backend, prec, transfer or "", fn, ", ".join("%g: %.2g" % (o, worst[o]) for o in sorted(worst))))
    if fails:
        print("g_exact: %d failure(s)" % fails)
        return 1
    if not have_device:
        print("g_exact: no OpenCL device: the reference passed, the kernels were not checked")
        return 77
    return 0


if __name__ == "__main__":
    sys.exit(main())

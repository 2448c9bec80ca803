#!/usr/bin/env python3
"""Bench stage python_project: the default batch through sweepls.project
from numpy arrays, against the C `layer` stage (sls_project_opencl /
sls_project_reference called directly, with the output buffers allocated
once, as sweepls-bench does) in the same process and run.

    SWEEPLS_LIBRARY=build/libsweepls.so PYTHONPATH=python \
        /usr/bin/python3 bench/python_project.py [--size medium] [--reps 5] [--json out.json]

Rows (median, min, max of --reps timed repetitions after one warm-up; the
variants alternate within each repetition so that drift hits all alike):
  layer           the C call on the prebuilt batch view (the reference point),
                  its output buffers allocated once and reused, as sweepls-bench does
  layer_fresh     the same C call writing into a freshly allocated (q, 3) array each
                  time, as a program that allocates its output per call does
  python_project  sweepls.project(x, y, loop_ptr, problem_ptr, inner, inner_ptr):
                  argument checks, result arrays allocated, records unpacked
  python_project_out  the same with out= (the mapped points' array reused)
  python_binding  of python_project's time, what is spent outside the library
                  call (checks, allocations, unpacking): the binding's own cost,
                  measured inside the same calls, so the machine's noise and the
                  page faults of the fresh output array stay out of it
Target: python_project within 10% of layer (ratio <= 1.10).  On this VM a
fresh 491 MB output array costs 0.1-0.5 s of page faults (first touch),
inside the library call, whoever allocates it: compare python_project with
layer_fresh, python_project_out with layer, and python_binding with layer.
"""
import argparse
import ctypes
import json
import os
import platform
import statistics
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import sweepls  # noqa: E402
from sweepls import _lib  # noqa: E402

SIZES = {"tiny": (64, 16, 32), "small": (2000, 128, 256), "medium": (20000, 256, 1024), "large": (50000, 256, 2048)}


def make_batch(P, m, q, seed=5):
    """P non-planar one-loop problems of m pairs and q inner points: bumpy
    loops, each mapped by its own rotation, scaling and offset (the sizes
    of sweepls-bench's default batch; the values are this script's own)."""
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0, 2 * np.pi, (P, m)), axis=1)
    r = 1 + 0.1 * rng.standard_normal((P, m))
    X = np.stack([r * np.cos(th), r * np.sin(th), 0.1 * np.sin(3 * th)], axis=-1)
    R, _ = np.linalg.qr(rng.standard_normal((P, 3, 3)))
    s = rng.uniform(0.5, 2, (P, 1, 1))
    off = rng.uniform(-100, 100, (P, 1, 3))
    Y = np.einsum("pij,pmj->pmi", R, X) * s + off + [0, 0, 1]
    Z = rng.uniform(-0.6, 0.6, (P, q, 3)) * [1, 1, 0.1]
    lp = np.arange(P + 1, dtype=np.int64) * m
    return (np.ascontiguousarray(X.reshape(-1, 3)), np.ascontiguousarray(Y.reshape(-1, 3)), lp,
            np.arange(P + 1, dtype=np.int64), np.ascontiguousarray(Z.reshape(-1, 3)),
            np.arange(P + 1, dtype=np.int64) * q)


def c_layer(cl, arrays):
    """A closure calling the library directly on the batch (no Python work per call)."""
    x, y, lp, pp, z, ip = arrays
    P, q = len(pp) - 1, len(z)
    lpu, ppu, ipu = (a.view(np.uintp) for a in (lp, pp, ip))
    view = _lib.BatchView(P, ppu.ctypes.data, lpu.ctypes.data, x.ctypes.data, y.ctypes.data, ipu.ctypes.data,
                          z.ctypes.data, None)
    opt = _lib.make_options("H", 1e-6, "double")
    res = np.zeros(P, dtype=_lib.RESULT_DTYPE)
    mapped = np.empty((q, 3))
    mapped.fill(0)  # touch the pages once, as a reused buffer is

    def run(fresh=False):
        out = np.empty((q, 3)) if fresh else mapped
        if cl:
            st = _lib.lib.sls_project_opencl(cl, ctypes.byref(view), ctypes.byref(opt), res.ctypes.data,
                                             out.ctypes.data)
        else:
            st = _lib.lib.sls_project_reference(ctypes.byref(view), ctypes.byref(opt), res.ctypes.data,
                                                out.ctypes.data)
        assert st == 0, st
        return out

    return run


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", choices=SIZES, default="medium")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--backends", default="opencl,reference")
    ap.add_argument("--json", help="write the figures here (temp file + rename)")
    a = ap.parse_args()
    P, m, q = SIZES[a.size]
    arrays = make_batch(P, m, q)
    rows = []
    for backend in a.backends.split(","):
        cl = _lib.opencl(None, "double") if backend == "opencl" else None
        layer = c_layer(cl, arrays)
        out = np.empty_like(arrays[4])
        name = "sls_project_opencl" if cl else "sls_project_reference"
        real = getattr(_lib.lib, name)
        inside = []

        def timed(*a):
            t0 = time.perf_counter()
            st = real(*a)
            inside.append(time.perf_counter() - t0)
            return st

        def py_project():
            setattr(_lib.lib, name, timed)
            try:
                return sweepls.project(*arrays, backend=backend).inner
            finally:
                setattr(_lib.lib, name, real)
        variants = {
            "layer": layer,
            "layer_fresh": lambda: layer(fresh=True),
            "python_project": py_project,
            "python_project_out": lambda: sweepls.project(*arrays, backend=backend, out=out).inner,
        }
        times = {k: [] for k in variants}
        binding = []
        ref = None
        for rep in range(a.reps + 1):
            names = list(variants) if rep % 2 == 0 else list(variants)[::-1]
            for k in names:
                t0 = time.perf_counter()
                got = variants[k]()
                dt = time.perf_counter() - t0
                if rep:
                    times[k].append(dt)
                    if k == "python_project":
                        binding.append(dt - inside[-1])
                if ref is None:
                    ref = got.copy()
                elif not np.array_equal(got, ref):  # same library call: the same bits
                    sys.exit(f"python_project: {k} ({backend}) gave other points than layer")
                del got
        for k, t in times.items():
            rows.append({"stage": k, "backend": backend, "precision": "double", "median_s": statistics.median(t),
                         "min_s": min(t), "max_s": max(t), "items": P, "items_per_s": P / statistics.median(t)})
        times["python_binding"] = binding
        rows.append({"stage": "python_binding", "backend": backend, "precision": "double",
                     "median_s": statistics.median(binding), "min_s": min(binding), "max_s": max(binding),
                     "items": P, "items_per_s": None})
        med = {k: statistics.median(t) for k, t in times.items()}
        print(f"{backend:9s} layer {med['layer']:.4f} s, layer_fresh {med['layer_fresh']:.4f} s; "
              f"python_project {med['python_project']:.4f} s ({med['python_project'] / med['layer']:.3f}x layer, "
              f"{med['python_project'] / med['layer_fresh']:.3f}x layer_fresh); python_project_out "
              f"{med['python_project_out']:.4f} s ({med['python_project_out'] / med['layer']:.3f}x layer); "
              f"python_binding {med['python_binding'] * 1e3:.1f} ms ({100 * med['python_binding'] / med['layer']:.1f}% "
              f"of layer); target <= 1.10x")
    doc = {"machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                       "opencl_device": _lib.device_name(_lib._cl_handles.get(-1, [None])[0]), "size": a.size,
                       "P": P, "m": m, "q": q, "reps": a.reps, "sweepls_version": sweepls.version,
                       "python": platform.python_version(), "numpy": np.__version__},
           "stages": rows}
    if a.json:
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(a.json)) or ".", suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            json.dump(doc, f, indent=1)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()

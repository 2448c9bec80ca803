#!/usr/bin/python3
"""numpy peer of the svd3 stage (sweepls-bench): numpy.linalg.svd over a
stack of 3x3 matrices, the same ones the bench gives its own kernel.

usage: numpy_svd.py FILE N REPS double|float
FILE holds N row-major 3x3 matrices as little-endian float64 (9 N values).
Prints {"times":[...]} (seconds per repetition, after one warm-up)."""
import json
import sys
import time

import numpy as np


def main():
    path, n, reps, prec = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    a = np.fromfile(path, dtype="<f8", count=9 * n).reshape(n, 3, 3)
    if prec == "float":
        a = a.astype(np.float32)
    np.linalg.svd(a)  # warm-up
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        u, s, vt = np.linalg.svd(a)
        times.append(time.perf_counter() - t0)
    print(json.dumps({"times": times, "numpy": np.__version__, "n": n, "dtype": str(a.dtype)}))


if __name__ == "__main__":
    main()

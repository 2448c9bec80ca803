#!/usr/bin/python3
"""gmsh peer of the model_read stage (sweepls-bench): gmsh's API opening a
.msh file, timed inside the process (gmsh's start-up left out, as the
bench times sweepls's reader inside its process too).

usage: gmsh_read.py FILE REPS
Prints {"times":[...]} (seconds per repetition, after one warm-up)."""
import json
import sys
import time

import gmsh


def main():
    path, reps = sys.argv[1], int(sys.argv[2])
    gmsh.initialize(["gmsh", "-v", "0"])
    gmsh.open(path)  # warm-up
    times = []
    for _ in range(reps):
        gmsh.clear()
        t0 = time.perf_counter()
        gmsh.open(path)
        times.append(time.perf_counter() - t0)
    gmsh.finalize()
    print(json.dumps({"times": times, "gmsh": gmsh.__version__}))


if __name__ == "__main__":
    main()

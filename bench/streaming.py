#!/usr/bin/python3
"""Figures of bounded-memory and MPI sweeps (bench/README.md, "Streaming and MPI").

Runs the sweepls CLI end to end as a subprocess (reading the volume file,
the sweep, the quality summary, writing the mesh) and records wall time and
peak resident memory (the child's ru_maxrss from wait4) of:

  series   a bulk set of growing size, in memory (the default budget) and
           streamed under --memory BUDGET: peak memory against the hexes
           (flat beyond the budget when streaming, linear in memory)
  big      a bulk set of >= 20 M hexes (--count 1810 by default), in memory
           and streamed, --reps times each, alternating: time per hex and
           peak memory per hex, the ratio of the medians
  ranks    mpirun -n 1 against -n 2 on one bulk set, each rank on one core
           (mpirun --bind-to core, POCL_MAX_PTHREAD_COUNT=1): hexes per
           second and the speed-up, plus the bytes of output per hex

Every figure is the median of the repetitions with min and max; ratios
compare runs of the same invocation of this script.  Outputs are deleted
after each run (20 M hexes write about 3 GB of .msh).

usage: bench/streaming.py [--cli build/sweepls] [--dir DIR] [--count 1810]
       [--budget 512M] [--series 100,200,450,900] [--reps 3]
       [--ranks-count 900] [--ranks-reps 5] [--only series,big,ranks] [--json FILE]
"""
import argparse
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import time


def run(cmd, env=None, out=None):
    """Wall time (s) and peak RSS (bytes) of one command; raises on failure."""
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.monotonic() - t0
    so, se = p.stdout.read().decode(), p.stderr.read().decode()
    p.stdout.close()
    p.stderr.close()
    p.returncode = os.waitstatus_to_exitcode(status)
    if p.returncode != 0:
        raise RuntimeError("%s exited %d:\n%s%s" % (" ".join(cmd), p.returncode, so, se))
    size = 0
    for f in out or []:
        if os.path.exists(f):
            size += os.path.getsize(f)
    return wall, ru.ru_maxrss * 1024, so, size


def stats(xs):
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs), "runs": xs}


def hexes_of(summary):
    for w in summary.split(";"):
        w = w.strip()
        if w.endswith(" hexes"):
            return int(w.split()[-2])
    raise RuntimeError("no hex count in: " + summary[:200])


def gen(cli, count, path):
    if not os.path.exists(path):
        subprocess.run([cli, "gen", "bulk", "--count", str(count), "-o", path], check=True, stdout=subprocess.DEVNULL)
    return path


def cleanup(paths):
    for p in paths:
        if os.path.isdir(p):
            shutil.rmtree(p)
        elif os.path.exists(p):
            os.remove(p)


def sweep(cli, vol, outdir, budget=None, ext=".msh"):
    out = os.path.join(outdir, "mesh" + ext)
    cmd = [cli, "sweep", vol, "-o", out] + (["--memory", budget] if budget else [])
    wall, rss, so, size = run(cmd, out=[out])
    cleanup([out])
    return wall, rss, hexes_of(so.splitlines()[0]), size


def bench_series(a, res):
    rows = []
    for k in [int(x) for x in a.series.split(",") if x]:
        vol = gen(a.cli, k, os.path.join(a.dir, "bulk%d.vol" % k))
        mem = sweep(a.cli, vol, a.dir)
        st = sweep(a.cli, vol, a.dir, a.budget)
        rows.append({"count": k, "hexes": mem[2], "in_memory": {"s": mem[0], "peak_bytes": mem[1]},
                     "streamed": {"s": st[0], "peak_bytes": st[1]}})
        print("series %5d volumes %9d hexes: in memory %6.2f s %7.1f MB; streamed (%s) %6.2f s %7.1f MB" %
              (k, mem[2], mem[0], mem[1] / 1e6, a.budget, st[0], st[1] / 1e6), flush=True)
        cleanup([vol])
    res["series"] = rows


def bench_big(a, res):
    vol = gen(a.cli, a.count, os.path.join(a.dir, "bulk%d.vol" % a.count))
    mem, st = [], []
    hexes = size = 0
    for r in range(a.reps):
        for mode, acc in (("memory", mem), ("stream", st)):
            w, rss, hexes, size = sweep(a.cli, vol, a.dir, a.budget if mode == "stream" else None)
            acc.append((w, rss))
            print("big %s rep %d: %.2f s, %.1f MB" % (mode, r, w, rss / 1e6), flush=True)
    tm, ts = stats([x[0] for x in mem]), stats([x[0] for x in st])
    pm, ps = stats([x[1] for x in mem]), stats([x[1] for x in st])
    res["big"] = {"count": a.count, "hexes": hexes, "budget": a.budget, "msh_bytes": size,
                  "in_memory": {"s": tm, "peak_bytes": pm}, "streamed": {"s": ts, "peak_bytes": ps},
                  "ns_per_hex": {"in_memory": 1e9 * tm["median"] / hexes, "streamed": 1e9 * ts["median"] / hexes},
                  "peak_bytes_per_hex": {"in_memory": pm["median"] / hexes, "streamed": ps["median"] / hexes},
                  "time_ratio_streamed_over_memory": ts["median"] / tm["median"]}
    # rank 0's index of the input (what every MPI run does first), timed by the CLI itself
    if shutil.which(a.mpirun):
        env = dict(os.environ, SWEEPLS_VERBOSE="1")
        cmd = [a.mpirun, "-n", "1", "--oversubscribe", "--allow-run-as-root", a.cli, "sweep", vol, "--memory", a.budget]
        p = subprocess.run(cmd, env=env, capture_output=True, text=True)
        for line in p.stderr.splitlines():
            m = re.search(r"info: index: \d+ volumes in (\d+) bytes, ([0-9.]+) s", line)
            if m:
                nbytes, secs = int(m.group(1)), max(float(m.group(2)), 1e-6)
                res["big"]["index"] = {"s": secs, "bytes": nbytes, "bytes_per_s": nbytes / secs,
                                       "input_bytes_per_hex": nbytes / hexes}
                print("index: %d bytes in %.3f s (%.2f GB/s), %.1f input bytes/hex" %
                      (nbytes, secs, nbytes / secs / 1e9, nbytes / hexes), flush=True)
    print("big: %d hexes; in memory %.2f s (%.0f ns/hex), %.0f MB (%.0f B/hex); streamed %.2f s (%.0f ns/hex), "
          "%.0f MB (%.1f B/hex); time ratio %.3f" %
          (hexes, tm["median"], 1e9 * tm["median"] / hexes, pm["median"] / 1e6, pm["median"] / hexes,
           ts["median"], 1e9 * ts["median"] / hexes, ps["median"] / 1e6, ps["median"] / hexes,
           ts["median"] / tm["median"]), flush=True)
    cleanup([vol])


def bench_ranks(a, res):
    if not shutil.which(a.mpirun):
        print("ranks: no %s: left out" % a.mpirun, flush=True)
        return
    vol = gen(a.cli, a.ranks_count, os.path.join(a.dir, "bulk%d.vol" % a.ranks_count))
    env = dict(os.environ, POCL_MAX_PTHREAD_COUNT="1")
    out = {}
    hexes = 0
    for n in (1, 2):
        walls, sizes = [], []
        for r in range(a.ranks_reps):
            d = os.path.join(a.dir, "ranks%d" % n)
            os.makedirs(d, exist_ok=True)
            cmd = [a.mpirun, "-n", str(n), "--bind-to", "core", "--oversubscribe", "--allow-run-as-root",
                   a.cli, "sweep", vol, "--memory", a.budget, "-o", os.path.join(d, "m.msh")]
            pieces = [os.path.join(d, "m_%d.msh" % (i + 1)) for i in range(n)]
            w, rss, so, size = run(cmd, env=env, out=pieces)
            hexes = hexes_of(so.splitlines()[0])
            walls.append(w)
            sizes.append(size)
            cleanup([d])
            print("ranks %d rep %d: %.2f s (%.3g hexes/s)" % (n, r, w, hexes / w), flush=True)
        t = stats(walls)
        out[str(n)] = {"s": t, "hexes_per_s": hexes / t["median"], "msh_bytes": sizes[0]}
    res["ranks"] = {"count": a.ranks_count, "hexes": hexes, "per_rank": out,
                    "msh_bytes_per_hex": out["1"]["msh_bytes"] / hexes,
                    "speedup_2_over_1": out["1"]["s"]["median"] / out["2"]["s"]["median"]}
    print("ranks: %d hexes; 1 rank %.3g hexes/s, 2 ranks %.3g hexes/s: speed-up %.2f; .msh %.1f bytes/hex" %
          (hexes, out["1"]["hexes_per_s"], out["2"]["hexes_per_s"], res["ranks"]["speedup_2_over_1"],
           res["ranks"]["msh_bytes_per_hex"]), flush=True)
    cleanup([vol])


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", default=os.path.join(here, "..", "build", "sweepls"))
    ap.add_argument("--dir", default=os.path.join(here, "..", "build", "bench-streaming"))
    ap.add_argument("--count", type=int, default=1810)
    ap.add_argument("--budget", default="512M")
    ap.add_argument("--series", default="100,200,450,900")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--ranks-count", type=int, default=900)
    ap.add_argument("--ranks-reps", type=int, default=5)
    ap.add_argument("--mpirun", default="mpirun")
    ap.add_argument("--only", default="series,big,ranks")
    ap.add_argument("--json")
    a = ap.parse_args()
    a.cli = os.path.abspath(a.cli)
    os.makedirs(a.dir, exist_ok=True)
    res = {"machine": {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
                       "memory_bytes": os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"),
                       "cli": a.cli, "budget": a.budget, "reps": a.reps}}
    try:
        with open("/proc/cpuinfo") as f:
            res["machine"]["cpu"] = next(l.split(":", 1)[1].strip() for l in f if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    only = a.only.split(",")
    if "series" in only:
        bench_series(a, res)
    if "big" in only:
        bench_big(a, res)
    if "ranks" in only:
        bench_ranks(a, res)
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump(res, f, indent=1)
        os.replace(tmp, a.json)
    return 0


if __name__ == "__main__":
    sys.exit(main())

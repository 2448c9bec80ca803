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
       bench/streaming.py --summarize RUN.json ...    (the tables of bench/README.md)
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


def shares_of(a, vol, env, n):
    """The runs of volumes `mpirun -n n` gives each rank (from its info lines)."""
    p = subprocess.run([a.mpirun, "-n", str(n), "--oversubscribe", "--allow-run-as-root", a.cli, "sweep", vol,
                        "--memory", a.budget], env=dict(env, SWEEPLS_VERBOSE="1"), capture_output=True, text=True)
    return sorted((int(m.group(1)), int(m.group(2)), int(m.group(3))) for m in
                  re.finditer(r"rank (\d+) of \d+: volumes (\d+)\.\.(\d+)", p.stderr))


def split_file(vol, shares, dirname):
    lines = open(vol).readlines()
    starts = [i for i, l in enumerate(lines) if l.startswith("sweepls-volume")] + [len(lines)]
    out = []
    for r, v0, v1 in shares:
        h = os.path.join(dirname, "share%d.vol" % r)
        with open(h, "w") as f:
            f.writelines(lines[starts[v0]:starts[v1]])
        out.append(h)
    return out


def run_pair(a, halves, env):
    """Both shares at once, without MPI, each process pinned to its core:
    wall time until both are done, CPU seconds of both."""
    outs = [os.path.join(a.dir, "share%d.msh" % k) for k in range(2)]
    t0 = time.monotonic()
    procs = [subprocess.Popen(["taskset", "-c", str(k), a.cli, "sweep", halves[k], "--memory", a.budget, "-o", outs[k]],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) for k in range(2)]
    cpu, bad = 0.0, 0
    for q in procs:
        _, status, ru = os.wait4(q.pid, 0)
        q.returncode = os.waitstatus_to_exitcode(status)
        cpu += ru.ru_utime + ru.ru_stime
        bad |= q.returncode != 0
    wall = time.monotonic() - t0
    cleanup(outs)
    if bad:
        raise RuntimeError("the two independent processes failed")
    return wall, cpu


def run_ranks(a, vol, env, n):
    d = os.path.join(a.dir, "ranks%d" % n)
    os.makedirs(d, exist_ok=True)
    cmd = [a.mpirun, "-n", str(n), "--bind-to", "core", "--oversubscribe", "--allow-run-as-root",
           a.cli, "sweep", vol, "--memory", a.budget, "-o", os.path.join(d, "m.msh")]
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env)
    so = p.stdout.read().decode()
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.monotonic() - t0
    p.stdout.close()
    size = sum(os.path.getsize(os.path.join(d, f)) for f in os.listdir(d))
    cleanup([d])
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError("%s failed" % " ".join(cmd))
    return wall, ru.ru_utime + ru.ru_stime, hexes_of(so.splitlines()[0]), size


def bench_ranks(a, res):
    """1 rank, 2 ranks and the pair of independent processes, interleaved
    within each repetition (the order rotating) so that whatever else runs
    on the machine weighs on all three alike; the ratios per repetition."""
    if not shutil.which(a.mpirun):
        print("ranks: no %s: left out" % a.mpirun, flush=True)
        return
    vol = gen(a.cli, a.ranks_count, os.path.join(a.dir, "bulk%d.vol" % a.ranks_count))
    env = dict(os.environ, POCL_MAX_PTHREAD_COUNT="1")
    shares = shares_of(a, vol, env, 2)
    halves = split_file(vol, shares, a.dir)
    reps, hexes, size = [], 0, 0
    kinds = ["1", "2", "pair"]
    for r in range(a.ranks_reps):
        row = {"load": os.getloadavg()[0]}
        for kind in kinds[r % 3:] + kinds[:r % 3]:
            if kind == "pair":
                row["pair"] = run_pair(a, halves, env)
            else:
                w, cpu, hexes, sz = run_ranks(a, vol, env, int(kind))
                row[kind] = (w, cpu)
                size = sz if kind == "1" else size
        row["speedup"] = row["1"][0] / row["2"][0]
        row["pair_speedup"] = row["1"][0] / row["pair"][0]
        row["mpi_over_pair"] = row["2"][0] / row["pair"][0]
        row["cpu_2_over_1"] = row["2"][1] / row["1"][1]
        reps.append(row)
        print("ranks rep %d (load %.1f): 1 rank %.2f s, 2 ranks %.2f s, pair %.2f s: speed-up %.2f, pair %.2f, "
              "2 ranks / pair %.3f; CPU 2 ranks / 1 rank %.3f" %
              (r, row["load"], row["1"][0], row["2"][0], row["pair"][0], row["speedup"], row["pair_speedup"],
               row["mpi_over_pair"], row["cpu_2_over_1"]), flush=True)
    med = statistics.median
    t1, t2 = med([x["1"][0] for x in reps]), med([x["2"][0] for x in reps])
    res["ranks"] = {"count": a.ranks_count, "hexes": hexes, "shares": shares, "reps": reps,
                    "msh_bytes_per_hex": size / hexes,
                    "one_rank": {"s": stats([x["1"][0] for x in reps]), "hexes_per_s": hexes / t1,
                                 "cpu_s": stats([x["1"][1] for x in reps])},
                    "two_ranks": {"s": stats([x["2"][0] for x in reps]), "hexes_per_s": hexes / t2,
                                  "cpu_s": stats([x["2"][1] for x in reps])},
                    "pair": {"s": stats([x["pair"][0] for x in reps]), "cpu_s": stats([x["pair"][1] for x in reps])},
                    "speedup": stats([x["speedup"] for x in reps]),
                    "pair_speedup": stats([x["pair_speedup"] for x in reps]),
                    "mpi_over_pair": stats([x["mpi_over_pair"] for x in reps]),
                    "cpu_2_over_1": stats([x["cpu_2_over_1"] for x in reps])}
    rk = res["ranks"]
    print("ranks: %d hexes; 1 rank %.3g hexes/s, 2 ranks %.3g hexes/s; speed-up median %.2f (%.2f..%.2f), "
          "two independent processes %.2f, 2 ranks / pair %.3f, CPU 2 ranks / 1 rank %.3f; .msh %.1f bytes/hex" %
          (hexes, rk["one_rank"]["hexes_per_s"], rk["two_ranks"]["hexes_per_s"], rk["speedup"]["median"],
           rk["speedup"]["min"], rk["speedup"]["max"], rk["pair_speedup"]["median"], rk["mpi_over_pair"]["median"],
           rk["cpu_2_over_1"]["median"], rk["msh_bytes_per_hex"]), flush=True)
    cleanup([vol] + halves)


def summarize(paths):
    """The Markdown tables of bench/README.md from several runs' JSON: the
    median of the runs' medians (and the smallest min, the largest max)."""
    runs = [json.load(open(p)) for p in paths]
    med = statistics.median
    print("Machine: %s, %d cores, %.0f GiB; %d run(s)\n" % (runs[0]["machine"]["cpu"], runs[0]["machine"]["cores"],
                                                          runs[0]["machine"]["memory_bytes"] / 2**30, len(runs)))
    series = [r["series"] for r in runs if "series" in r]
    if series:
        print("| volumes | hexes | in memory s | in memory MB | streamed s | streamed MB |")
        print("|---:|---:|---:|---:|---:|---:|")
        for i, row in enumerate(series[0]):
            rows = [s[i] for s in series]
            print("| %d | %d | %.2f | %.0f | %.2f | %.0f |" % (
                row["count"], row["hexes"], med([x["in_memory"]["s"] for x in rows]),
                med([x["in_memory"]["peak_bytes"] for x in rows]) / 1e6, med([x["streamed"]["s"] for x in rows]),
                med([x["streamed"]["peak_bytes"] for x in rows]) / 1e6))
        print()
    big = [r["big"] for r in runs if "big" in r]
    if big:
        h = big[0]["hexes"]
        for mode in ("in_memory", "streamed"):
            t = [b[mode]["s"] for b in big]
            p = [b[mode]["peak_bytes"] for b in big]
            print("big %s: %d hexes, %s s median (min %.2f, max %.2f): %.0f ns/hex; peak %.0f MB: %.1f B/hex" % (
                mode, h, "%.2f" % med([x["median"] for x in t]), min(x["min"] for x in t), max(x["max"] for x in t),
                1e9 * med([x["median"] for x in t]) / h, med([x["median"] for x in p]) / 1e6,
                med([x["median"] for x in p]) / h))
        print("big: streamed / in memory, time, per run: %s; median %.3f" % (
            ", ".join("%.3f" % b["time_ratio_streamed_over_memory"] for b in big),
            med([b["time_ratio_streamed_over_memory"] for b in big])))
        idx = [b["index"] for b in big if "index" in b]
        if idx:
            print("index: %.2f GB/s median (%s), %.1f input bytes/hex" % (
                med([i["bytes_per_s"] for i in idx]) / 1e9, ", ".join("%.2f" % (i["bytes_per_s"] / 1e9) for i in idx),
                idx[0]["input_bytes_per_hex"]))
    ranks = [r["ranks"] for r in runs if "ranks" in r and "reps" in r["ranks"]]
    if ranks:
        for rk in ranks:
            print("ranks (%d hexes, %d reps): 1 rank %.3g hexes/s, 2 ranks %.3g hexes/s; per repetition: speed-up %s "
                  "(median %.2f); two independent processes %s (median %.2f); 2 ranks / pair median %.3f; CPU 2 ranks / "
                  "1 rank median %.3f; .msh %.1f B/hex" % (
                      rk["hexes"], len(rk["reps"]), rk["one_rank"]["hexes_per_s"], rk["two_ranks"]["hexes_per_s"],
                      "/".join("%.2f" % x["speedup"] for x in rk["reps"]), rk["speedup"]["median"],
                      "/".join("%.2f" % x["pair_speedup"] for x in rk["reps"]), rk["pair_speedup"]["median"],
                      rk["mpi_over_pair"]["median"], rk["cpu_2_over_1"]["median"], rk["msh_bytes_per_hex"]))


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    if len(sys.argv) > 2 and sys.argv[1] == "--summarize":
        summarize(sys.argv[2:])
        return 0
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

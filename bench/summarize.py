#!/usr/bin/python3
"""Combine sweepls-bench --json files of several runs into one Markdown table.

usage: summarize.py RUN1.json [RUN2.json ...]
For each (stage, backend, precision): the median over the runs of the run
medians, the smallest min and the largest max; items/s from that median;
GB/s and the fraction of memcpy: the median over the runs of each run's
figure (a fraction compares a stage with the memcpy of the same run)."""
import json
import statistics
import sys


def main():
    runs = [json.load(open(p)) for p in sys.argv[1:]]
    if not runs:
        sys.exit(__doc__)
    memcpy = statistics.median(r["memcpy_GBps"] for r in runs)
    order, rows = [], {}
    for r in runs:
        for s in r["stages"]:
            key = (s["stage"], s["backend"], s["precision"])
            if key not in rows:
                order.append(key)
                rows[key] = []
            rows[key].append(s)
    m = runs[0]["machine"]
    print(f"Machine: {m['cpu']}, {m['cores']} cores; OpenCL device: {m['opencl_device']} "
          f"({m['opencl_platform'].split(',')[0]}); size {m['size']} (P {m['P']}, m {m['m']}, "
          f"q {m['q']}), {m['reps']} repetitions per run, {len(runs)} run(s).")
    each = ", ".join("%.2f" % r["memcpy_GBps"] for r in runs)
    print(f"memcpy: {memcpy:.2f} GB/s (bytes read + written per second, median of the runs; "
          f"runs: {each})\n")
    print("| stage | backend | precision | median s | min s | max s | items | items/s | GB/s | of memcpy |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for key in order:
        ss = rows[key]
        med = statistics.median(s["median_s"] for s in ss)
        mn = min(s["min_s"] for s in ss)
        mx = max(s["max_s"] for s in ss)
        items = ss[0]["items"]
        gb = statistics.median(s["GBps"] for s in ss) if ss[0]["GBps"] is not None else None
        # each run's fraction compares figures of the same run
        frac = (statistics.median(s["fraction_of_memcpy"] for s in ss)
                if ss[0]["fraction_of_memcpy"] is not None else None)
        print(f"| {key[0]} | {key[1]} | {key[2]} | {med:.4g} | {mn:.4g} | {mx:.4g} | {items:.4g} | "
              f"{items / med:.4g} | {'-' if gb is None else f'{gb:.2f}'} | "
              f"{'-' if frac is None else f'{100 * frac:.0f}%'} |")


if __name__ == "__main__":
    main()

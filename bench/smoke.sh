#!/bin/sh
# ctest smoke run of sweepls-bench at the tiny size: every stage runs, the
# JSON has the issue's layout.  No timing is asserted.
set -e
bench="$1"
work="$2"
rm -rf "$work"
mkdir -p "$work"
TMPDIR="$work" "$bench" --size tiny --reps 2 --json "$work/bench.json" > "$work/table.txt"
cat "$work/table.txt"
if [ -x /usr/bin/python3 ]; then
  /usr/bin/python3 - "$work/bench.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert isinstance(d["machine"], dict) and d["memcpy_GBps"] > 0
keys = ["stage", "backend", "precision", "median_s", "min_s", "max_s", "items", "items_per_s",
        "GBps", "fraction_of_memcpy"]
have = set()
for s in d["stages"]:
    assert list(s.keys()) == keys, s
    assert s["min_s"] <= s["median_s"] <= s["max_s"], s
    assert s["items"] > 0
    have.add((s["stage"], s["backend"]))
need = {("svd3", "reference"), ("moments", "reference"), ("solve", "reference"),
        ("apply", "reference"), ("layer", "reference"), ("correction", "reference"),
        ("sweep", "reference"), ("sweep_write", "reference")}
missing = need - have
assert not missing, missing
# the same item count for both backends of a stage
items = {}
for s in d["stages"]:
    items.setdefault(s["stage"], set()).add(s["items"])
for st, v in items.items():
    assert len(v) == 1, (st, v)
print("bench JSON ok:", len(d["stages"]), "stages")
PY
fi

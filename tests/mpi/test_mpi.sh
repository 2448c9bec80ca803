#!/bin/sh
# sweepls sweep under mpirun -n 1, 2, 3 (ranks on this machine,
# oversubscribed; root allowed, as CI runs as root): the pieces together are
# the single-process mesh (VTK's parallel reader on the .pvtu, gmsh on the
# partitioned .msh), the reduced summary and --quality-json are the
# single-process ones, the volumes are shared by hex count; a failing
# volume, a rank killed mid-run and a rank that cannot write.
# usage: test_mpi.sh SWEEPLS MPIEXEC|none MODELS_DIR WORK_DIR [plain|asan]
set -u
SWEEPLS=$1
MPIEXEC=$2
MODELS=$3
WORK=$4
KIND=${5:-plain}
HERE=$(dirname "$0")
PY=/usr/bin/python3
if [ "$MPIEXEC" = none ]; then
  echo "sweepls was built without MPI (SWEEPLS_MPI): skipped"
  exit 77
fi
if ! command -v "$MPIEXEC" >/dev/null 2>&1; then
  echo "no $MPIEXEC: skipped"
  exit 77
fi
if [ "$KIND" = asan ]; then
  # Open MPI does not free its components' memory at MPI_Finalize and
  # unloads them, so LeakSanitizer cannot tell its leaks from ours by name:
  # leaks are not checked here (ASan's memory errors and UBSan still are;
  # test_stream checks the streaming code the ranks run for leaks)
  ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0"
  export ASAN_OPTIONS
fi
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
fails=0
fail() {
  echo "FAIL: $*" >&2
  fails=$((fails + 1))
}
same() { cmp -s "$1" "$2" || fail "$1 and $2 differ"; }
empty_dir() { [ -z "$(ls -A "$1")" ] || fail "$2: left $(ls -A "$1")"; }

# mpi RC N TAG ARGS...: mpirun -n N sweepls sweep ARGS, stdout/stderr to TAG.out/.err
mpi() {
  want=$1
  n=$2
  tag=$3
  shift 3
  timeout 300 "$MPIEXEC" -n "$n" --oversubscribe --allow-run-as-root "$SWEEPLS" sweep "$@" \
    >"$WORK/$tag.out" 2>"$WORK/$tag.err"
  got=$?
  if [ "$want" = nonzero ]; then
    [ "$got" -ne 0 ] && [ "$got" -ne 124 ] || fail "mpirun -n $n sweep $* exited $got, expected an error"
  elif [ "$got" -ne "$want" ]; then
    fail "mpirun -n $n sweep $* exited $got, expected $want:"
    cat "$WORK/$tag.out" "$WORK/$tag.err" >&2
  fi
}

"$SWEEPLS" gen bulk --count 12 -o "$WORK/b.vol" >/dev/null || fail "gen bulk"
$PY "$HERE/../cli/volume_edit.py" collapse "$WORK/b.vol" 7 "$WORK/bad.vol"
"$SWEEPLS" sweep "$WORK/b.vol" -o "$WORK/single.vtu" --quality-json "$WORK/single.json" >"$WORK/single.out" ||
  fail "single-process sweep"
"$SWEEPLS" sweep "$WORK/b.vol" -o "$WORK/single.msh" >/dev/null || fail "single-process .msh"

# 1. one, two, three ranks: the same summary, the same mesh
for n in 1 2 3; do
  d="$WORK/n$n"
  mkdir -p "$d"
  SWEEPLS_VERBOSE=1 mpi 0 "$n" "n${n}_pvtu" "$WORK/b.vol" -o "$d/m.pvtu" --quality-json "$d/q.json"
  same "$WORK/single.out" "$WORK/n${n}_pvtu.out"
  same "$WORK/single.json" "$d/q.json"
  [ "$(ls "$d"/m_*.vtu | wc -l)" -eq "$n" ] || fail "-n $n: pieces $(ls "$d")"
  $PY "$HERE/check_pieces.py" pvtu "$WORK/single.vtu" "$d/m.pvtu" || fail "-n $n: the .pvtu is not the mesh"
  # each rank read its own run of volumes, balanced by hexes
  $PY - "$WORK/n${n}_pvtu.err" "$n" <<'EOF' || fail "-n $n: the shares of the ranks"
import re, sys
shares = sorted(tuple(map(int, m.groups())) for m in
                re.finditer(r"rank (\d+) of \d+: volumes (\d+)\.\.(\d+) \((\d+) hexes\)", open(sys.argv[1]).read()))
n = int(sys.argv[2])
assert [s[0] for s in shares] == list(range(n)), shares
assert shares[0][1] == 0 and shares[-1][2] == 12 and all(a[2] == b[1] for a, b in zip(shares, shares[1:])), shares
hexes = [s[3] for s in shares]
assert max(hexes) - min(hexes) <= 15000, hexes  # at most about one volume apart
print("shares", shares)
EOF
  mpi 0 "$n" "n${n}_msh" "$WORK/b.vol" -o "$d/m.msh"
  pieces=""
  for r in $(seq 1 "$n"); do pieces="$pieces $d/m_$r.msh"; done
  # shellcheck disable=SC2086
  $PY "$HERE/check_pieces.py" msh "$WORK/single.msh" $pieces || fail "-n $n: the .msh pieces are not the mesh"
  [ -e "$d/m.msh" ] && fail "-n $n: a .msh under the asked name besides the pieces"
done
# streaming inside the ranks: the same pieces
mkdir -p "$WORK/s2"
mpi 0 2 s2 --memory 4M "$WORK/b.vol" -o "$WORK/s2/m.pvtu"
for f in m.pvtu m_0.vtu m_1.vtu; do same "$WORK/n2/$f" "$WORK/s2/$f"; done

# 2. a failing volume (rank 1's): named, the others written, exit 1
"$SWEEPLS" sweep "$WORK/bad.vol" -o "$WORK/bad.vtu" >"$WORK/bad_single.out" 2>/dev/null
[ $? -eq 1 ] || fail "single-process sweep of bad.vol: expected exit 1"
mkdir -p "$WORK/f"
mpi 1 2 f "$WORK/bad.vol" -o "$WORK/f/m.pvtu"
grep -q "^sweepls: error: .*bad.vol: volume 7 'bulk7-holes': the layer fit to layer 2 failed: degenerate; volume left out" \
  "$WORK/f.err" || fail "the failing volume is not named: $(grep sweepls "$WORK/f.err")"
same "$WORK/bad_single.out" "$WORK/f.out"
$PY "$HERE/check_pieces.py" pvtu "$WORK/bad.vtu" "$WORK/f/m.pvtu" || fail "failing volume: pieces"

# 3. a rank killed after its first group, and once its piece is written:
# the run fails and nothing is left, under the asked names or hidden
for when in 1 1:write; do
  for ext in pvtu msh; do
    k="$WORK/kill_${when#1:}_$ext"
    mkdir -p "$k"
    SWEEPLS_FAULT_KILL_RANK=$when mpi nonzero 2 kill "$WORK/b.vol" --memory 4M -o "$k/m.$ext"
    empty_dir "$k" "rank 1 killed ($when, .$ext)"
    # killed while sweeping: no summary (killed while writing: the summary,
    # printed before the mesh is written as always, but no mesh)
    [ "$when" = 1 ] && [ -s "$WORK/kill.out" ] && fail "rank 1 killed ($when): a summary was printed"
  done
done

# 4. a rank that cannot write (a folder where its piece goes): exit 2,
# the other pieces removed, no index
mkdir -p "$WORK/w/m_1.vtu"
mpi nonzero 2 w "$WORK/b.vol" -o "$WORK/w/m.pvtu"
[ "$(ls -A "$WORK/w")" = "m_1.vtu" ] || fail "cannot write: left $(ls -A "$WORK/w")"
grep -q "a rank could not write its piece; no piece is left" "$WORK/w.err" || fail "cannot write: $(grep sweepls "$WORK/w.err")"

# 5. one file per rank is not a format: .vtk / .vtu with two ranks; with
# one rank they are the one file
mpi 0 1 vtk1 "$WORK/b.vol" -o "$WORK/one.vtu"
same "$WORK/single.vtu" "$WORK/one.vtu"
mpi nonzero 2 vtk "$WORK/b.vol" -o "$WORK/x.vtk"
grep -q "with 2 ranks the mesh is written in pieces: use .pvtu" "$WORK/vtk.err" || fail ".vtk with 2 ranks: $(cat "$WORK/vtk.err")"

# 6. a gmsh model is one unit: rank 0 sweeps it, the output is the
# single-process one
"$SWEEPLS" sweep "$MODELS/box.msh" -o "$WORK/model.msh" >"$WORK/model_single.out" 2>/dev/null || fail "model sweep"
mpi 0 2 model "$MODELS/box.msh" -o "$WORK/model2.msh"
same "$WORK/model.msh" "$WORK/model2.msh"
same "$WORK/model_single.out" "$WORK/model.out"
grep -q "swept as one unit: by rank 0 alone" "$WORK/model.err" || fail "model under MPI: no note"

rm -rf "$WORK"/n? "$WORK"/s2 "$WORK"/*.vol "$WORK"/*.vtu "$WORK"/*.msh
if [ "$fails" -ne 0 ]; then
  echo "$fails MPI check(s) failed" >&2
  exit 1
fi
echo "MPI checks passed"

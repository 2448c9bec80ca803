#!/bin/sh
# Bounded-memory sweeps (sweepls sweep --memory): the same bytes as the
# in-memory run in every format, failures and parse errors as before, and a
# peak memory that stays under the budget plus a fixed overhead and does
# not grow with the number of volumes.
# usage: test_stream.sh SWEEPLS PEAK_RSS WORK_DIR BACKEND (reference|opencl) [plain|asan]
set -u
SWEEPLS=$1
PEAK=$2
WORK=$3
BE=$4
KIND=${5:-plain}
HERE=$(dirname "$0")
PY=/usr/bin/python3
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
fails=0
fail() {
  echo "FAIL: $*" >&2
  fails=$((fails + 1))
}
if [ "$BE" = opencl ] && ! "$SWEEPLS" devices >/dev/null 2>&1; then
  echo "no OpenCL device: skipped"
  exit 77
fi
S="$SWEEPLS sweep --backend $BE"

# sweep RC TAG ARGS...: stdout to TAG.out, stderr to TAG.err, exit code checked
sweep() {
  want=$1
  tag=$2
  shift 2
  $S "$@" >"$WORK/$tag.out" 2>"$WORK/$tag.err"
  got=$?
  if [ "$got" -ne "$want" ]; then
    fail "sweep $* exited $got, expected $want:"
    cat "$WORK/$tag.out" "$WORK/$tag.err" >&2
  fi
}
same() { cmp -s "$1" "$2" || fail "$1 and $2 differ"; }

"$SWEEPLS" gen bulk --count 24 -o "$WORK/b24.vol" >/dev/null || fail "gen bulk"

# 1. byte for byte, every format: in memory (the default budget holds the
# whole set) against groups of two or three volumes (8M)
for ext in vtk vtu msh; do
  sweep 0 mem_$ext "$WORK/b24.vol" -o "$WORK/mem.$ext" --quality-json "$WORK/mem_$ext.json"
  sweep 0 str_$ext --memory 8M "$WORK/b24.vol" -o "$WORK/str.$ext" --quality-json "$WORK/str_$ext.json"
  same "$WORK/mem.$ext" "$WORK/str.$ext"
  same "$WORK/mem_$ext.out" "$WORK/str_$ext.out"
  same "$WORK/mem_$ext.json" "$WORK/str_$ext.json"
  grep -q 'sweepls sweep: 24 volume(s), 0 failed' "$WORK/str_$ext.out" || fail "summary: $(head -1 "$WORK/str_$ext.out")"
done
# the groups were really groups: the budget holds a few volumes only
SWEEPLS_VERBOSE=1 $S --memory 8M "$WORK/b24.vol" >/dev/null 2>"$WORK/verbose.err"
grep -q 'swept in groups under the memory budget' "$WORK/verbose.err" || fail "--memory 8M did not stream"
SWEEPLS_VERBOSE=1 $S "$WORK/b24.vol" >/dev/null 2>"$WORK/verbose.err"
grep -q 'swept in groups' "$WORK/verbose.err" && fail "the default budget streamed 24 volumes"
# .pvtu: one piece and its index, the piece the .vtu
mkdir -p "$WORK/pm" "$WORK/ps"
sweep 0 mem_pvtu "$WORK/b24.vol" -o "$WORK/pm/m.pvtu"
sweep 0 str_pvtu --memory 8M "$WORK/b24.vol" -o "$WORK/ps/m.pvtu"
same "$WORK/pm/m.pvtu" "$WORK/ps/m.pvtu"
same "$WORK/pm/m_0.vtu" "$WORK/ps/m_0.vtu"
same "$WORK/mem.vtu" "$WORK/ps/m_0.vtu"
grep -q '<Piece Source="m_0.vtu"/>' "$WORK/ps/m.pvtu" || fail "the index does not name m_0.vtu"
# a volume larger than the budget: swept alone with a warning, same bytes
sweep 0 tiny --memory 1M "$WORK/b24.vol" -o "$WORK/tiny.vtu"
same "$WORK/mem.vtu" "$WORK/tiny.vtu"
grep -q "^sweepls: warning: .*b24.vol: volume 0 'bulk0-paper1' needs about [0-9]* MB, more than --memory 1 MB: swept alone" \
  "$WORK/tiny.err" || fail "no swept-alone warning: $(head -3 "$WORK/tiny.err")"

# 2. a volume that fails (in the fourth group): named, the others written,
# exit 1, the same file and messages as in memory
$PY "$HERE/volume_edit.py" collapse "$WORK/b24.vol" 10 "$WORK/bad.vol"
sweep 1 bad_mem "$WORK/bad.vol" -o "$WORK/bad_mem.msh"
sweep 1 bad_str --memory 8M "$WORK/bad.vol" -o "$WORK/bad_str.msh"
same "$WORK/bad_mem.msh" "$WORK/bad_str.msh"
same "$WORK/bad_mem.out" "$WORK/bad_str.out"
same "$WORK/bad_mem.err" "$WORK/bad_str.err"
grep -q "^sweepls: error: .*bad.vol: volume 10 'bulk10-twist': the layer fit to layer 2 failed: degenerate; volume left out" \
  "$WORK/bad_str.err" || fail "the failed volume is not named: $(cat "$WORK/bad_str.err")"
grep -q 'sweepls sweep: 24 volume(s), 1 failed' "$WORK/bad_str.out" || fail "summary: $(head -1 "$WORK/bad_str.out")"

# 3. a parse error in a later group: exit 2, the reader's message, nothing
# written (no output, no temporary or spill file left)
$PY "$HERE/volume_edit.py" cut "$WORK/b24.vol" 20 "$WORK/cut.vol"
mkdir -p "$WORK/cut_mem" "$WORK/cut_str"
sweep 2 cut_mem "$WORK/cut.vol" -o "$WORK/cut_mem/m.vtu"
sweep 2 cut_str --memory 8M "$WORK/cut.vol" -o "$WORK/cut_str/m.vtu"
same "$WORK/cut_mem.err" "$WORK/cut_str.err"
grep -q '^sweepls: error: .*cut.vol:[0-9]*: end of file: the target block' "$WORK/cut_str.err" ||
  fail "parse error message: $(cat "$WORK/cut_str.err")"
[ -z "$(ls -A "$WORK/cut_str")" ] || fail "a failed run left files: $(ls -A "$WORK/cut_str")"
[ -s "$WORK/cut_str.out" ] && fail "a failed run printed a summary"

# 4. bad budgets
sweep 2 badmem --memory 12X "$WORK/b24.vol"
grep -q "^sweepls: error: --memory: expected a size such as 512M or 2G, got '12X'" "$WORK/badmem.err" ||
  fail "--memory 12X: $(cat "$WORK/badmem.err")"
sweep 2 zeromem --memory 0 "$WORK/b24.vol"

# 5. peak memory (not in the sanitizer build: its quarantine keeps what
# is freed and its shadow memory grows with what is used).  The fixed overhead: the same command's peak on a tiny
# volume (the runtime: PoCL and LLVM for opencl) plus 24 MB (the writer's
# buffers, the spill's buffers and the next volume read ahead).  Streaming
# stays under budget + overhead and flat from 48 to 96 volumes; the
# in-memory run of 96 volumes (1.06 M hexes) is far above both, so the
# measure can tell.
if [ "$KIND" = asan ]; then
  echo "sanitizer build: the peak memory checks are left to the plain build"
else
"$SWEEPLS" gen bulk --count 48 -o "$WORK/b48.vol" >/dev/null || fail "gen bulk 48"
"$SWEEPLS" gen bulk --count 96 -o "$WORK/b96.vol" >/dev/null || fail "gen bulk 96"
"$PEAK" "$WORK/rss0" $S --gen paper1 >/dev/null 2>&1 || fail "tiny sweep"
"$PEAK" "$WORK/rss48" $S --memory 16M "$WORK/b48.vol" -o "$WORK/r48.vtu" >/dev/null 2>&1 || fail "48 volumes"
"$PEAK" "$WORK/rss96" $S --memory 16M "$WORK/b96.vol" -o "$WORK/r96.vtu" >/dev/null 2>&1 || fail "96 volumes"
"$PEAK" "$WORK/rssmem" $S "$WORK/b96.vol" -o "$WORK/m96.vtu" >/dev/null 2>&1 || fail "96 volumes in memory"
same "$WORK/r96.vtu" "$WORK/m96.vtu"
base=$(cat "$WORK/rss0")
r48=$(cat "$WORK/rss48")
r96=$(cat "$WORK/rss96")
rmem=$(cat "$WORK/rssmem")
limit=$((base + 16 * 1024 + 24 * 1024))
echo "peak RSS (KiB): tiny $base; --memory 16M: 48 volumes $r48, 96 volumes $r96 (limit $limit); in memory, 96: $rmem"
[ "$r48" -le "$limit" ] || fail "48 volumes under --memory 16M peaked at $r48 KiB > $limit KiB"
[ "$r96" -le "$limit" ] || fail "96 volumes under --memory 16M peaked at $r96 KiB > $limit KiB"
[ "$r96" -le $((r48 + 8 * 1024)) ] || fail "the peak grew from 48 to 96 volumes: $r48 -> $r96 KiB"
[ "$rmem" -ge $((r96 + 60 * 1024)) ] || fail "in memory ($rmem KiB) is not far above streaming ($r96 KiB)"
fi

rm -f "$WORK"/*.vol "$WORK"/*.vtu "$WORK"/*.vtk "$WORK"/*.msh
if [ "$fails" -ne 0 ]; then
  echo "$fails streaming check(s) failed" >&2
  exit 1
fi
echo "streaming checks passed ($BE)"

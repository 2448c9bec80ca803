#!/bin/sh
# CLI tests that need no OpenCL device (the reference backend, and auto mode
# with the OpenCL loader pointed at an empty vendor folder).
# usage: test_cli.sh SWEEPLS JSONL_LINT DATA_DIR WORK_DIR
set -u
. "$(dirname "$0")/cli_lib.sh"
no_temp_files() {
  leftovers=$(ls -A "$1" | grep -v -e '^out$' -e '^err$' -e '^keep$' -e '^good.jsonl$' -e '^ref.jsonl$')
  [ -z "$leftovers" ] || fail "files left in $1: $leftovers"
}

# --- help and version: exit 0 ---------------------------------------------
run 0 "$SWEEPLS" --version && contains "$WORK/out" '^sweepls [0-9][0-9.]*$'
run 0 "$SWEEPLS" --help && contains "$WORK/out" 'project'
for c in project check devices sample; do
  run 0 "$SWEEPLS" "$c" --help && contains "$WORK/out" "usage: sweepls $c"
done

# --- usage errors: exit 2 ----------------------------------------------------
run 2 "$SWEEPLS"
run 2 "$SWEEPLS" frobnicate && contains "$WORK/err" "unknown command 'frobnicate'"
run 2 "$SWEEPLS" project --bogus && contains "$WORK/err" "unknown option '--bogus'"
run 2 "$SWEEPLS" project --functional X && contains "$WORK/err" 'expected H, F, G or H-user'
run 2 "$SWEEPLS" project --tau abc && contains "$WORK/err" '\-\-tau'
run 2 "$SWEEPLS" project --backend cuda
run 2 "$SWEEPLS" project --precision half
run 2 "$SWEEPLS" project --device -1
run 2 "$SWEEPLS" project -o
run 2 "$SWEEPLS" project "$DATA/sample.batch" "$DATA/sample.batch" && contains "$WORK/err" 'one BATCH only'
run 2 "$SWEEPLS" project --backend reference /nonexistent/x.batch && contains "$WORK/err" 'cannot open'
run 2 "$SWEEPLS" devices extra
run 2 "$SWEEPLS" check --backend reference

# --- the built-in sample is tests/data/sample.batch -------------------------
run 0 "$SWEEPLS" sample && { cmp -s "$WORK/out" "$DATA/sample.batch" || fail "sweepls sample differs from $DATA/sample.batch"; }

# --- project, reference backend, on the sample: exit 0, 5 valid lines -------
if run 0 "$SWEEPLS" project --backend reference; then
  "$LINT" --lines 5 <"$WORK/out" || fail "built-in sample output is not 5 JSON lines"
  cp "$WORK/out" "$WORK/ref.jsonl"
  contains "$WORK/out" '^{"problem":"square-lift","status":"ok","case":"3b",'
  contains "$WORK/out" '^{"problem":"saddle-rigid","status":"ok","case":"3a",'
  contains "$WORK/out" '^{"problem":"square-hole","status":"ok","case":"3b",'
  contains "$WORK/out" '^{"problem":"flatten","status":"ok","case":"3b",'
  contains "$WORK/out" '^{"problem":"far-hexagon","status":"ok","case":"3b",'
  [ -s "$WORK/err" ] && fail "unexpected stderr: $(cat "$WORK/err")"
fi
# the same from the file, from stdin, and into -o
run 0 "$SWEEPLS" project --backend reference "$DATA/sample.batch" &&
  { cmp -s "$WORK/out" "$WORK/ref.jsonl" || fail "file and built-in sample give different output"; }
run 0 sh -c "cat '$DATA/sample.batch' | '$SWEEPLS' project --backend reference -" &&
  { cmp -s "$WORK/out" "$WORK/ref.jsonl" || fail "stdin gives different output"; }
run 0 "$SWEEPLS" project --backend reference -o "$WORK/good.jsonl" "$DATA/sample.batch" &&
  { cmp -s "$WORK/good.jsonl" "$WORK/ref.jsonl" || fail "-o output differs from stdout output"; }
[ -s "$WORK/out" ] && fail "-o still wrote to stdout"
run 0 "$SWEEPLS" project --backend reference --output="$WORK/good.jsonl" "$DATA/sample.batch"
no_temp_files "$WORK"
# the other functionals on the sample
for fn in F G H-user; do
  if run 0 "$SWEEPLS" project --backend reference --functional "$fn"; then
    "$LINT" --lines 5 <"$WORK/out" || fail "--functional $fn: not 5 JSON lines"
    c=$fn
    contains "$WORK/out" "\"case\":\"$c\""
  fi
done
run 0 "$SWEEPLS" project --backend reference --functional F && contains "$WORK/out" '"uX":null,"uY":null'
run 0 "$SWEEPLS" project --backend reference --tau 1e-3 --functional=H

# --- non-ok problems: exit 1, every line still written -----------------------
if run 1 "$SWEEPLS" project --backend reference "$DATA/statuses.batch"; then
  "$LINT" --lines 4 <"$WORK/out" || fail "statuses.batch: not 4 JSON lines"
  contains "$WORK/out" '^{"problem":"fine","status":"ok",'
  contains "$WORK/out" '^{"problem":"two-points","status":"too_few_points","message":"'
  contains "$WORK/out" '^{"problem":"has-nan","status":"bad_value","message":"'
  contains "$WORK/out" '^{"problem":"collinear","status":"degenerate","case":"3c","message":"'
  lacks "$WORK/out" '"two-points".*"A":'
fi
run 1 "$SWEEPLS" project --backend reference -o "$WORK/good.jsonl" "$DATA/statuses.batch" &&
  { [ "$(wc -l <"$WORK/good.jsonl")" -eq 4 ] || fail "-o with non-ok problems: not 4 lines"; }

# --- input errors: exit 2, nothing under OUT, an old OUT is kept -------------
run 2 "$SWEEPLS" project --backend reference "$DATA/bad.batch" &&
  contains "$WORK/err" "bad.batch:11: expected a number, got 'zero'"
[ -s "$WORK/out" ] && fail "stdout written on a parse error"
run 2 "$SWEEPLS" project --backend reference -o "$WORK/new.jsonl" "$DATA/bad.batch"
[ -e "$WORK/new.jsonl" ] && fail "-o created its file on a parse error"
echo old >"$WORK/keep"
run 2 "$SWEEPLS" project --backend reference -o "$WORK/keep" "$DATA/bad.batch"
[ "$(cat "$WORK/keep")" = old ] || fail "-o overwrote an existing file on a parse error"
run 2 sh -c "printf 'sweepls-batch 1\nproblem a\nloop 3\n0 0 0 0 0 1\n' | '$SWEEPLS' project --backend reference -o '$WORK/new.jsonl' -" &&
  contains "$WORK/err" '<stdin>:4: unexpected end of file'
[ -e "$WORK/new.jsonl" ] && fail "-o created its file on a truncated stdin"
run 2 "$SWEEPLS" project --backend reference --functional H-user "$DATA/statuses.batch" &&
  contains "$WORK/err" "statuses.batch:11: expected a 'user ux uy uz vx vy vz' line in problem 'fine'"
run 2 "$SWEEPLS" project --backend reference -o /nonexistent/dir/out.jsonl "$DATA/sample.batch"
no_temp_files "$WORK"

# --- auto without any OpenCL platform: one warning, then the reference --------
mkdir -p "$WORK/novendors"
if run 0 env OCL_ICD_VENDORS="$WORK/novendors" OCL_ICD_FILENAMES= "$SWEEPLS" project; then
  cmp -s "$WORK/out" "$WORK/ref.jsonl" || fail "auto fallback output differs from the reference"
  [ "$(wc -l <"$WORK/err")" -eq 1 ] || fail "auto fallback: expected one stderr line, got: $(cat "$WORK/err")"
  contains "$WORK/err" '^sweepls: warning: .*using the reference backend'
fi
run 2 env OCL_ICD_VENDORS="$WORK/novendors" OCL_ICD_FILENAMES= "$SWEEPLS" project --backend opencl -o "$WORK/new.jsonl" &&
  contains "$WORK/err" 'OpenCL backend unavailable'
[ -e "$WORK/new.jsonl" ] && fail "-o created its file without a backend"
run 1 env OCL_ICD_VENDORS="$WORK/novendors" OCL_ICD_FILENAMES= "$SWEEPLS" devices &&
  contains "$WORK/err" 'no OpenCL platform or device'
run 2 env OCL_ICD_VENDORS="$WORK/novendors" OCL_ICD_FILENAMES= "$SWEEPLS" check
rmdir "$WORK/novendors"
no_temp_files "$WORK"

if [ "$fails" -ne 0 ]; then
  echo "$fails CLI check(s) failed" >&2
  exit 1
fi
echo "test_cli: all checks passed"
exit 0

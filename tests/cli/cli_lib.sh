# Shared by the CLI test scripts (sourced): arguments, a fresh work folder,
# and the check helpers.  Sets SWEEPLS LINT DATA WORK and fails=0.
# usage (of the sourcing script): SCRIPT SWEEPLS JSONL_LINT DATA_DIR WORK_DIR
SWEEPLS=$1
LINT=$2
DATA=$3
WORK=$4
rm -rf "$WORK"
mkdir -p "$WORK" || exit 1
fails=0

fail() {
  echo "FAIL: $*" >&2
  fails=$((fails + 1))
}

# run EXPECTED_RC CMD...: runs with stdout to $WORK/out, stderr to $WORK/err
run() {
  want=$1
  shift
  "$@" >"$WORK/out" 2>"$WORK/err"
  got=$?
  if [ "$got" -ne "$want" ]; then
    fail "'$*' exited $got, expected $want; stdout/stderr:"
    cat "$WORK/out" "$WORK/err" >&2
    return 1
  fi
  return 0
}

contains() { grep -q -- "$2" "$1" || fail "$1 does not contain '$2': $(head -c 600 "$1")"; }
lacks() { if grep -q -- "$2" "$1"; then fail "$1 contains '$2'"; fi; }

#!/bin/sh
# The C and OpenCL sources are formatted as .clang-format says.
#   check_format.sh SOURCE_DIR
# clang-format's output changes between its major versions, so the check
# uses clang-format 14 (Debian bookworm's, the one the tree was formatted
# with) and skips (77) where there is none; CI requires it to run.
# To reformat after an edit:  clang-format-14 -i FILE...
set -u
src=$1
cf=""
for c in clang-format-14 clang-format; do
  if command -v "$c" >/dev/null 2>&1 && "$c" --version 2>/dev/null | grep -q 'version 14\.'; then
    cf=$c
    break
  fi
done
if [ -z "$cf" ]; then
  echo "check_format: no clang-format 14 on PATH: skipped" >&2
  exit 77
fi
cd "$src" || exit 1
# the same file set the tree was formatted as (sources under version control;
# build folders and scratch outside them)
files=$(find host kernels tests bench \( -name '*.c' -o -name '*.h' -o -name '*.cl' \) -type f | LC_ALL=C sort)
n=$(echo "$files" | wc -l)
if [ "$n" -lt 50 ]; then
  echo "check_format: only $n source files under $src: wrong folder?" >&2
  exit 1
fi
# shellcheck disable=SC2086
if ! "$cf" --dry-run --Werror $files 2>"${TMPDIR:-/tmp}/check_format.$$"; then
  grep -c 'code should be clang-formatted' "${TMPDIR:-/tmp}/check_format.$$" | sed 's/^/check_format: places to reformat: /' >&2
  grep 'code should be clang-formatted' "${TMPDIR:-/tmp}/check_format.$$" | cut -d: -f1 | sort -u | sed 's/^/  /' >&2
  head -30 "${TMPDIR:-/tmp}/check_format.$$" >&2
  rm -f "${TMPDIR:-/tmp}/check_format.$$"
  echo "check_format: reformat with: $cf -i FILE... (the style is $src/.clang-format)" >&2
  exit 1
fi
rm -f "${TMPDIR:-/tmp}/check_format.$$"
echo "check_format: $n files formatted as .clang-format says ($cf)"

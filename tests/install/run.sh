#!/bin/sh
# Installs the build tree into a temporary prefix, then builds and runs a
# consumer with find_package(sweepls) and, separately, with pkg-config.
# Usage: run.sh BUILD_DIR SOURCE_DIR
set -eu
BUILD=$1
SRC=$2
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cmake --install "$BUILD" --prefix "$TMP/prefix" >/dev/null
test -x "$TMP/prefix/bin/sweepls"
# the installed CLI runs from anywhere: its kernels are embedded
(cd / && "$TMP/prefix/bin/sweepls" project --backend auto >/dev/null 2>&1) || {
  rc=$?
  [ "$rc" -eq 0 ] || { echo "installed sweepls project failed ($rc)" >&2; exit 1; }
}
cmake -S "$SRC/tests/install" -B "$TMP/consumer" -DCMAKE_PREFIX_PATH="$TMP/prefix" >/dev/null
cmake --build "$TMP/consumer" >/dev/null
LD_LIBRARY_PATH="$TMP/prefix/lib:$TMP/prefix/lib64:$TMP/prefix/lib/x86_64-linux-gnu" "$TMP/consumer/consumer"
if command -v pkg-config >/dev/null 2>&1; then
  PKG_CONFIG_PATH=$(dirname "$(find "$TMP/prefix" -name sweepls.pc | head -1)")
  export PKG_CONFIG_PATH
  # the .pc names the configured prefix; point it at the temporary one
  PC="pkg-config --define-variable=prefix=$TMP/prefix"
  cc -o "$TMP/pc" "$SRC/tests/install/consumer.c" $($PC --cflags sweepls) $($PC --libs --static sweepls) -lm
  LD_LIBRARY_PATH="$TMP/prefix/lib:$TMP/prefix/lib/x86_64-linux-gnu" "$TMP/pc"
fi
echo "install: ok"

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
# the installed `sweepls report` finds its own Python package and library
# (PREFIX/share/sweepls/python, PREFIX/lib), whatever PYTHONPATH says
if [ -x /usr/bin/python3 ] && /usr/bin/python3 -c "import numpy, meshio, matplotlib" 2>/dev/null; then
  (cd / && "$TMP/prefix/bin/sweepls" gen paper2 --res 4 --layers 3 -o "$TMP/p.vol" &&
    "$TMP/prefix/bin/sweepls" sweep --backend reference "$TMP/p.vol" -o "$TMP/p.vtk" >/dev/null &&
    env -u SWEEPLS_LIBRARY PYTHONPATH= "$TMP/prefix/bin/sweepls" report "$TMP/p.vtk" -o "$TMP/p.html") || {
    echo "installed sweepls report failed" >&2; exit 1; }
  grep -q 'data:image/png;base64' "$TMP/p.html" || { echo "installed sweepls report: no images" >&2; exit 1; }
fi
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

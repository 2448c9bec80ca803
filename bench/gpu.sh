#!/bin/sh
# GPU figures for bench/README.md (issue 9) in one prepared run, for a
# lent device machine that has the NVIDIA driver but maybe no OpenCL ICD
# loader and no build tools.
#
#   bench/gpu.sh prepare      here: builds sweepls-bench and the CLI (Release,
#                             in build-gpu/tree) and copies them with the ICD
#                             loader (libOpenCL.so.1, Debian's ocl-icd) into
#                             build-gpu/dist (under 1 MB)
#   bench/gpu.sh run [OUT]    there, from the repository root, with build-gpu
#                             carried: finds the NVIDIA OpenCL driver (the
#                             system's ICD file, or libnvidia-opencl.so.1 where
#                             ldconfig or the usual folders have it), lists the
#                             devices and runs the bench on the first GPU at
#                             the default size (SWEEPLS_BENCH_SIZE) without
#                             peers, under a 7-minute limit; the JSON and the
#                             log go to OUT (default $OUT, else build-gpu/out)
#
# With the device tool: `bench/gpu.sh prepare` here, then
#   run(command="sh bench/gpu.sh run", carry=["build-gpu/dist"], timeout_s=480)
# and bench/summarize.py over the returned gpu.json.
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
TREE=$ROOT/build-gpu/tree
DIR=$ROOT/build-gpu/dist
case "${1:-}" in
prepare)
  cmake -S "$ROOT" -B "$TREE" -DCMAKE_BUILD_TYPE=Release -DSWEEPLS_BUILD_TESTS=OFF -DSWEEPLS_BUILD_SHARED=OFF >/dev/null
  cmake --build "$TREE" -j "${SWEEPLS_JOBS:-2}" --target sweepls_bench sweepls_cli
  rm -rf "$DIR" && mkdir -p "$DIR/lib"
  cp "$TREE/bench/sweepls-bench" "$TREE/sweepls" "$DIR/"
  loader=$(ldd "$DIR/sweepls-bench" | awk '/libOpenCL/ { print $3 }')
  [ -n "$loader" ] || { echo "gpu.sh: sweepls-bench links no libOpenCL" >&2; exit 1; }
  cp -L "$loader" "$DIR/lib/libOpenCL.so.1"
  du -sh "$DIR"
  echo "gpu.sh: ready; carry build-gpu/dist and run 'sh bench/gpu.sh run'"
  ;;
run)
  OUTDIR=${2:-${OUT:-$DIR/out}}
  mkdir -p "$OUTDIR"
  export LD_LIBRARY_PATH="$DIR/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  if ! ls /etc/OpenCL/vendors/*.icd >/dev/null 2>&1; then
    lib=$(ldconfig -p 2>/dev/null | awk '/libnvidia-opencl.so.1/ { print $NF; exit }')
    for d in /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib /usr/local/nvidia/lib64; do
      [ -z "$lib" ] && [ -e "$d/libnvidia-opencl.so.1" ] && lib=$d/libnvidia-opencl.so.1
    done
    [ -n "$lib" ] || { echo "gpu.sh: no OpenCL ICD and no libnvidia-opencl.so.1 found" >&2; exit 1; }
    mkdir -p "$DIR/vendors"
    echo "$lib" >"$DIR/vendors/nvidia.icd"
    export OCL_ICD_VENDORS="$DIR/vendors"
  fi
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv 2>/dev/null | tee "$OUTDIR/nvidia-smi.txt" || true
  "$DIR/sweepls" devices | tee "$OUTDIR/devices.txt"
  size=${SWEEPLS_BENCH_SIZE:-medium}
  # the projector and sweep stages (svd3, moments, solve, apply, layer,
  # devcopy, h2d, d2h, correction, sweep); the peers are CPU programs
  timeout 420 "$DIR/sweepls-bench" --size "$size" --no-peers --only svd3,projector,sweep --json "$OUTDIR/gpu.json" \
    2>&1 | tee "$OUTDIR/bench.log"
  ;;
*)
  echo "usage: bench/gpu.sh prepare | run [OUT]" >&2
  exit 2
  ;;
esac

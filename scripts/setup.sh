#!/bin/sh
# Installs the Debian packages sweepls needs, only those that are missing.
# Needs root (or sudo) only when something is missing.
# Arguments name extra packages (test.sh adds the cross-check tools).
set -eu
PKGS="pocl-opencl-icd ocl-icd-opencl-dev opencl-headers clinfo cmake gcc libc6-dev make $*"
if ! command -v dpkg >/dev/null 2>&1; then
  echo "setup: no dpkg (not Debian?): not installing anything; needs $PKGS or equivalents" >&2
  exit 0
fi
missing=""
for p in $PKGS; do
  if ! dpkg -s "$p" 2>/dev/null | grep -q '^Status: install ok installed'; then
    missing="$missing $p"
  fi
done
if [ -z "$missing" ]; then
  echo "setup: all packages present ($PKGS)"
  exit 0
fi
echo "setup: installing:$missing"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then
    SUDO="sudo"
  else
    echo "setup: missing packages:$missing; run as root or install them" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
# shellcheck disable=SC2086
$SUDO apt-get install -y $missing

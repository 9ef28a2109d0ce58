#!/bin/sh
# Installs polmc's build and test dependencies from Debian's archive, only
# those that are missing.  Run as root (or with sudo) on Debian 12.
set -eu
PKGS="build-essential cmake pkg-config libcjson-dev librandom123-dev libcairo2-dev \
ocl-icd-opencl-dev opencl-c-headers pocl-opencl-icd clinfo clang libclang-rt-14-dev \
jq oclgrind libopenmpi-dev openmpi-bin"
# --bench: also what the bench scripts need (bench/*.sh: gnuplot for the figures)
[ "${1:-}" = "--bench" ] && PKGS="$PKGS gnuplot-nox"
# Python (python/, its tests and example): from PyPI, where python3 lacks them
# (PIP_BREAK_SYSTEM_PACKAGES: a Debian python3 refuses pip installs otherwise)
PYPKGS="numpy pytest scikit-build-core matplotlib"
if command -v python3 >/dev/null 2>&1 &&
   ! python3 -c "import numpy, pytest, scikit_build_core, matplotlib" >/dev/null 2>&1; then
    echo "polmc: installing $PYPKGS (PyPI)" >&2
    PIP_BREAK_SYSTEM_PACKAGES=1 python3 -m pip install --quiet --disable-pip-version-check $PYPKGS
fi
missing=""
for p in $PKGS; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
echo "polmc: installing$missing" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null

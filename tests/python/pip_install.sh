#!/bin/sh
# `pip install ./python` as the README says, into a fresh virtual
# environment (with the system's site packages: numpy, and scikit-build-core
# for --no-build-isolation, so that the test needs no network), then a run
# through the installed package, which must carry its own libpolmc:
#   pip_install.sh SOURCE_DIR
# Exit 77 (skip) without scikit-build-core or numpy.
set -eu
src=$1
python3 -c "import numpy, scikit_build_core" 2>/dev/null || { echo "SKIP: python3 lacks numpy or scikit-build-core"; exit 77; }
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
python3 -m venv --system-site-packages "$tmp/venv"
cd "$tmp"
"$tmp/venv/bin/pip" install -q --no-build-isolation --disable-pip-version-check "$src/python" \
  -C build-dir="$tmp/build" > "$tmp/pip.log" 2>&1 || { tail -30 "$tmp/pip.log"; exit 1; }
env -u POLMC_LIBRARY "$tmp/venv/bin/python" - <<'PY'
import os, polmc
lib = os.path.dirname(polmc._lib.__file__)
assert any(n.startswith("libpolmc.so") for n in os.listdir(lib)), os.listdir(lib)
r = polmc.run(polmc.Scene.default(), photons=2000, engine="reference", progress=False)
assert r.summary["photons"] == 2000 and r.detectors.E_pol.shape == (9,)
print("pip install ./python: polmc %s from %s, E(x0.5) = %.5f +- %.5f" %
      (polmc.version(), lib, r.detectors.E_pol[4], r.detectors.E_pol_se[4]))
PY

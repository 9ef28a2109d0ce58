#!/bin/sh
# The Python package's tests (python/tests, pytest) against this build:
#   run.sh SOURCE_DIR LIBPOLMC POLMC_CLI
# The package is imported from the source tree with the build's shared
# library (POLMC_LIBRARY); `pip install ./python` is tested apart
# (tests/python/pip_install.sh).  Exit 77 (skip) without numpy or pytest
# (.ci/install-deps.sh installs them).
set -eu
src=$1 lib=$2 cli=$3
python3 -c "import numpy, pytest" 2>/dev/null || { echo "SKIP: python3 lacks numpy or pytest"; exit 77; }
cd "${TMPDIR:-/tmp}"
POLMC_LIBRARY=$lib POLMC_CLI=$cli PYTHONPATH=$src/python exec python3 -m pytest -q -p no:cacheprovider "$src/python/tests"

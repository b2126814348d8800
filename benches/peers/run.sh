#!/usr/bin/env bash
# qov against the tools a user would otherwise pick (numpy, scipy, python-control), the same work timed
# in one run on this machine; prints one markdown table of medians and ratios with the machine (see
# peers.py for the rows). Installs numpy, scipy and control (python-control) into a virtual environment
# under target/ (reusing system-wide copies where present; nothing is installed system-wide), builds the
# release binary, and runs peers.py.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

venv="target/peers-venv"
if [[ ! -x "${venv}/bin/python" ]]; then
    python3 -m venv --system-site-packages "${venv}"
fi
"${venv}/bin/python" -m pip install --quiet --disable-pip-version-check numpy scipy control </dev/null

cargo build --release --quiet --bin qov </dev/null
"${venv}/bin/python" benches/peers/peers.py target/release/qov

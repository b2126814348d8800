#!/usr/bin/env bash
# qov against the tools a user would otherwise pick (numpy, scipy, python-control, and the compilers a
# performance-minded user reaches for: numba and JAX), the same work timed in one run on this machine;
# prints one markdown table of medians and ratios with the machine (see peers.py for the rows). Installs
# numpy, scipy, control (python-control), numba and jax[cpu] (jax with its CPU jaxlib) into a virtual
# environment under target/ (reusing system-wide copies where present; nothing is installed
# system-wide), builds the release binary, and runs peers.py. numba and jax are installed each on its
# own: where one cannot be installed, peers.py says so and skips its rows.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."

venv="target/peers-venv"
if [[ ! -x "${venv}/bin/python" ]]; then
    python3 -m venv --system-site-packages "${venv}"
fi
pip=("${venv}/bin/python" -m pip install --quiet --disable-pip-version-check)
"${pip[@]}" numpy scipy control </dev/null
for optional in numba "jax[cpu]"; do
    "${pip[@]}" numpy scipy control "${optional}" </dev/null \
        || echo "run.sh: ${optional} could not be installed; peers.py skips its rows" >&2
done

cargo build --release --quiet --bin qov </dev/null
"${venv}/bin/python" benches/peers/peers.py target/release/qov

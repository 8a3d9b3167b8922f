#!/usr/bin/env bash
# Makes a Python venv with the peer (coverage-path-planner 1.4.0) and the driver's pinned
# requirements. usage: scripts/peer/setup.sh [VENV_DIR]   (default: target/peer-venv)
# The venv is never committed (target/ is ignored); give any other directory to put it elsewhere.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${1:-$root/target/peer-venv}"
py="${PYTHON:-python3}"
command -v "$py" >/dev/null || { echo "error: no $py (give PYTHON=...)" >&2; exit 2; }
if [ ! -x "$venv/bin/python" ]; then
    "$py" -m venv "$venv" || { echo "error: cannot make a venv at $venv (python3-venv installed?)" >&2; exit 2; }
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt"
"$venv/bin/python" -c 'import coverage_path_planner as c; print("peer", c.PathService().getVersion(), "ready in", __import__("sys").prefix)'

#!/usr/bin/env bash
# Sets football-bench up on a fresh machine: a virtual environment in .venv holding the
# package (editable) with its RL, rendering and test extras. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")"
PYTHON="${PYTHON:-python3}"
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
  echo "setup.sh: needs Python 3.11 (the CPU torch 2.13.0 wheel is cp311); set PYTHON=/path/to/python3.11" >&2
  exit 1
fi
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -e '.[dev]'
echo "setup.sh: ready. Try: .venv/bin/football-bench study"

#!/usr/bin/env bash
# The Python package `evtms` (crates/evtms-py) as a user gets it: a fresh venv in a
# temporary folder, `pip install ./crates/evtms-py` (maturin builds it from source), numpy,
# pandas, pytest and FMPy from PyPI, then pytest on crates/evtms-py/tests against the release
# `evtms` binary and its FMU.
#
# Run from anywhere (it changes to the repository root):
#   bash tools/python_check.sh [PYTEST ARGS…]
# Environment:
#   CARGO_TARGET_DIR  cargo's target directory (default: target); the wheel builds there too
#   PYTHON            interpreter that creates the venv (default: python3)
#   PY_VENV           use (and keep) this venv instead of a temporary one
set -euo pipefail
cd "$(dirname "$0")/.."
root="$(pwd)"
target="${CARGO_TARGET_DIR:-target}"
case "$target" in /*) ;; *) target="$root/$target" ;; esac
export CARGO_TARGET_DIR="$target"
python="${PYTHON:-python3}"

if ! command -v "$python" >/dev/null 2>&1; then
    echo "python_check: $python not found; install Python 3 (Debian: apt-get install python3 python3-venv)" >&2
    exit 1
fi
if ! "$python" -c 'import venv, ensurepip' >/dev/null 2>&1; then
    echo "python_check: the Python venv module (with ensurepip) is missing; install it" \
        "(Debian: apt-get install python3-venv) and run again" >&2
    exit 1
fi

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
venv="${PY_VENV:-$tmp/venv}"
if [ ! -x "$venv/bin/python" ]; then
    echo "== python_check: creating the venv $venv"
    "$python" -m venv "$venv"
fi
py="$venv/bin/python"
pip=("$py" -m pip install --quiet --disable-pip-version-check --no-input)

echo "== python_check: installing numpy, pandas, pytest, fmpy from PyPI"
"${pip[@]}" "numpy>=1.21" "pandas>=1.3" "pytest>=7" "fmpy==0.3.32"

echo "== python_check: cargo build --release -p evtms-cli -p evtms-fmu (the references)"
cargo build --release --quiet -p evtms-cli -p evtms-fmu

echo "== python_check: pip install ./crates/evtms-py"
# its one dependency (numpy) is installed above; a kept venv gets the package anew
"${pip[@]}" --force-reinstall --no-deps ./crates/evtms-py

echo "== python_check: pytest crates/evtms-py/tests"
# from a folder outside the sources, so that `import evtms` is the installed package
cd "$tmp"
EVTMS_BIN="$target/release/evtms" exec "$py" -m pytest -q -p no:cacheprovider "$root/crates/evtms-py/tests" "$@"

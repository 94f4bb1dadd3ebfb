#!/usr/bin/env bash
# Independent-importer check of the evtms FMUs with FMPy (see tools/fmu_check.py).
#
# Run from anywhere (it changes to the repository root):
#   bash tools/fmu_check.sh
# Environment:
#   FMU_VENV          Python venv for FMPy (default: target/fmu-venv; created if missing)
#   CARGO_TARGET_DIR  cargo's target directory (default: target)
#   PYTHON            interpreter that creates the venv (default: python3)
# Writes CARGO_TARGET_DIR/fmu-check/ (FMUs, runs, fmu_check.json).
set -euo pipefail
cd "$(dirname "$0")/.."

FMPY_VERSION=0.3.32
venv="${FMU_VENV:-target/fmu-venv}"
target="${CARGO_TARGET_DIR:-target}"
python="${PYTHON:-python3}"

if ! command -v "$python" >/dev/null 2>&1; then
    echo "fmu_check: $python not found; install Python 3 (Debian: apt-get install python3 python3-venv)" >&2
    exit 1
fi

# A venv whose interpreter is missing or broken (an interrupted creation) is made anew.
if [ -e "$venv" ] && ! "$venv/bin/python" -c 'import sys' >/dev/null 2>&1; then
    echo "== fmu_check: removing the broken venv $venv"
    rm -rf "$venv"
fi
if [ ! -e "$venv/bin/python" ]; then
    if ! "$python" -c 'import venv, ensurepip' >/dev/null 2>&1; then
        ver="$("$python" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null || echo 3)"
        echo "fmu_check: the Python venv module (with ensurepip) is missing;" \
            "install it (Debian: apt-get install python3-venv, or python$ver-venv) and run again" >&2
        exit 1
    fi
    echo "== fmu_check: creating the venv $venv"
    mkdir -p "$(dirname "$venv")"
    "$python" -m venv "$venv"
fi
py="$venv/bin/python"

if ! "$py" -c "import sys, fmpy; sys.exit(fmpy.__version__ != '$FMPY_VERSION')" >/dev/null 2>&1; then
    echo "== fmu_check: installing fmpy==$FMPY_VERSION into $venv"
    "$py" -m pip install --quiet --disable-pip-version-check --no-input "fmpy==$FMPY_VERSION"
fi

echo "== fmu_check: cargo build --release -p evtms-cli -p evtms-fmu"
cargo build --release --quiet -p evtms-cli -p evtms-fmu

exec "$py" tools/fmu_check.py "$target/release/evtms" "$target/fmu-check"

#!/usr/bin/env bash
# The test command of ffr-reduce: `bash tools/test.sh`.
#
# Works on a fresh Debian machine that has Rust (cargo) and python3:
#   1. installs CalculiX (`ccx`, Debian package calculix-ccx) if it is missing,
#   2. creates / updates the Python venv tools/.venv from tools/requirements.txt
#      (reinstalls only when the requirements file changed),
#   3. cargo build --release, cargo test --release (all Rust tests), and
#      cargo doc with warnings as errors,
#   4. pytest tests/python with FFR_REDUCE_BIN=target/release/ffr-reduce.
# Exits non-zero on the first failure.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

VENV="$ROOT/tools/.venv"
REQ="$ROOT/tools/requirements.txt"
PY_BIN="${PYTHON:-python3}"
export DEBIAN_FRONTEND=noninteractive

step() { printf '\n==> %s\n' "$*"; }
die() { printf 'tools/test.sh: error: %s\n' "$*" >&2; exit 1; }

APT_UPDATED=0
apt_install() {
    # apt_install PKG... : install Debian packages (root only).
    if [ "$(id -u)" -ne 0 ]; then
        die "missing system packages: $*. Install them with: sudo apt-get install -y $*"
    fi
    if [ "$APT_UPDATED" -eq 0 ]; then
        step "apt-get update"
        apt-get update
        APT_UPDATED=1
    fi
    step "apt-get install -y $*"
    apt-get install -y --no-install-recommends "$@"
}

START=$(date +%s)

# --- 1. CalculiX -------------------------------------------------------------
step "checking for CalculiX (ccx)"
if command -v ccx >/dev/null 2>&1; then
    echo "ccx found at $(command -v ccx)"
else
    if [ "$(id -u)" -ne 0 ]; then
        die "CalculiX 'ccx' is not installed and this is not root. Install it with: sudo apt-get install -y calculix-ccx"
    fi
    apt_install calculix-ccx
    command -v ccx >/dev/null 2>&1 || die "calculix-ccx installed but 'ccx' is still not on PATH"
fi

# --- 2. Python venv ----------------------------------------------------------
step "checking the Python venv tools/.venv"
command -v "$PY_BIN" >/dev/null 2>&1 || die "$PY_BIN not found"
REQ_HASH="$( (cat "$REQ"; "$PY_BIN" --version 2>&1) | sha256sum | cut -d' ' -f1)"
STAMP="$VENV/.requirements.sha256"
if [ ! -x "$VENV/bin/python" ] || ! "$VENV/bin/python" -c 'import sys' >/dev/null 2>&1; then
    step "creating venv $VENV"
    rm -rf "$VENV"
    if ! "$PY_BIN" -m venv "$VENV"; then
        # Debian's python3 ships venv/ensurepip separately.
        rm -rf "$VENV"
        apt_install python3-venv
        "$PY_BIN" -m venv "$VENV"
    fi
fi
if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$REQ_HASH" ]; then
    echo "requirements unchanged ($REQ_HASH); skipping pip install"
else
    step "pip install -r tools/requirements.txt"
    "$VENV/bin/python" -m pip install --disable-pip-version-check -r "$REQ"
    echo "$REQ_HASH" > "$STAMP"
fi

# The gmsh wheel links against X11/OpenGL client libraries (no display is used).
if ! "$VENV/bin/python" -c 'import gmsh' >/dev/null 2>&1; then
    step "gmsh does not import; installing its shared libraries"
    "$VENV/bin/python" -c 'import gmsh' || true
    apt_install libglu1-mesa libgl1 libopengl0 libglx0 libxrender1 libxcursor1 \
        libxfixes3 libxext6 libxft2 libfontconfig1 libxinerama1 libx11-6 libgomp1
    "$VENV/bin/python" -c 'import gmsh' || die "gmsh still does not import"
fi
"$VENV/bin/python" -c 'import gmsh, skfem, meshio, numpy, scipy; print("python:", gmsh.__version__, "gmsh;", numpy.__version__, "numpy;", scipy.__version__, "scipy")'

# --- 3. Rust -----------------------------------------------------------------
step "cargo build --release"
cargo build --release

step "cargo test --release"
cargo test --release

step "cargo doc (warnings are errors: no broken links in the API documentation)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --release

# --- 4. Python tests ---------------------------------------------------------
export FFR_REDUCE_BIN="$ROOT/target/release/ffr-reduce"
[ -x "$FFR_REDUCE_BIN" ] || die "$FFR_REDUCE_BIN was not built"
step "pytest tests/python (FFR_REDUCE_BIN=$FFR_REDUCE_BIN)"
export PYTHONDONTWRITEBYTECODE=1
"$VENV/bin/python" -m pytest -p no:cacheprovider -ra tests/python

step "all tests passed in $(( $(date +%s) - START )) s"

"""Shared fixtures of the Python tests (run by tools/test.sh).

* ``ffr_bin`` — the ffr-reduce binary: $FFR_REDUCE_BIN, else
  target/release/ffr-reduce (built with `cargo build --release` if absent).
* ``sim_bin`` — the ffr-sim binary: $FFR_SIM_BIN, else
  target/release/ffr-sim (built with `cargo build --release --bin ffr-sim`
  if absent).
* ``meshes`` — a session-wide temporary directory for generated meshes.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import ffr  # noqa: E402


@pytest.fixture(scope="session")
def ffr_bin() -> Path:
    try:
        return ffr.binary_path(build=True)
    except Exception as e:  # pragma: no cover - reported as an error, not a skip
        pytest.fail(f"ffr-reduce binary not available: {e}", pytrace=False)


@pytest.fixture(scope="session")
def sim_bin() -> Path:
    env = os.environ.get("FFR_SIM_BIN")
    if env:
        return Path(env)
    exe = ffr.REPO / "target" / "release" / "ffr-sim"
    if not exe.is_file():
        subprocess.run(["cargo", "build", "--release", "--bin", "ffr-sim"], cwd=ffr.REPO, check=True)
    return exe


@pytest.fixture(scope="session")
def meshes(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("meshes")

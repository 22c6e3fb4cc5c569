"""Helpers of the body-file tests (no tests here).

* ``write_body(mesh, out, *opts)`` writes a body file from a mesh with the
  development tool ``examples/write_body.rs`` (assemble → free-free modes →
  body with full modes); $FFR_WRITE_BODY_BIN overrides the binary, else
  target/release/examples/write_body is built on first use. The lead will
  switch these tests to the main command once `reduce` exists.
* ``Body(path)`` reads a body file with the safetensors package only
  (independent of ffr-reduce's reader): ``tensors``, ``doc`` (the ffrb
  header document), and convenience views.
* ``reference_ms(...)`` — scikit-fem's M_s (and K) in the body file's node order.
"""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
from safetensors import safe_open

import ffr
import reference

WRITE_BODY = ffr.REPO / "target" / "release" / "examples" / "write_body"


def write_body_bin() -> Path:
    env = os.environ.get("FFR_WRITE_BODY_BIN")
    if env:
        return Path(env)
    if not WRITE_BODY.is_file():
        subprocess.run(["cargo", "build", "--release", "--example", "write_body"], cwd=ffr.REPO, check=True)
    return WRITE_BODY


def write_body(mesh, out, *opts) -> Path:
    """examples/write_body MESH OUT [opts]; returns OUT."""
    proc = subprocess.run([str(write_body_bin()), str(mesh), str(out), *map(str, opts)],
                          capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise AssertionError(f"write_body failed ({proc.returncode}):\n{proc.stderr}")
    return Path(out)


class Body:
    """A body file read with the safetensors package."""

    def __init__(self, path):
        self.path = Path(path)
        with safe_open(str(path), framework="np") as f:
            self.metadata = f.metadata()
            self.tensors = {k: f.get_tensor(k) for k in f.keys()}
        self.doc = json.loads(self.metadata["ffrb"])
        self.m = self.doc["mode_count"]

    def __getitem__(self, name):
        return self.tensors[name]

    @property
    def tags(self) -> np.ndarray:
        return self.tensors["modes/node_tags"]

    @property
    def x(self) -> np.ndarray:
        """Body-frame nodal positions (n, 3)."""
        return self.tensors["modes/positions"]

    @property
    def phi(self) -> np.ndarray:
        """Φ (3n, m), node-major, body axes."""
        return self.tensors["modes/full"].reshape(-1, self.m)

    def phi_k(self, k: int) -> np.ndarray:
        """Component k of the basis (n, m)."""
        return self.tensors["modes/full"][:, k, :]

    @property
    def axes(self) -> np.ndarray:
        """Rows: body axes in mesh coordinates."""
        return np.asarray(self.doc["frame"]["axes"], dtype=float)

    @property
    def origin(self) -> np.ndarray:
        return np.asarray(self.doc["frame"]["origin"], dtype=float)

    def interface(self, name: str):
        p = f"interfaces/{name}/"
        return self.tensors[p + "position"], self.tensors[p + "translation"], self.tensors[p + "rotation"]


def reference_ms(mesh, body: Body, E: float, nu: float, rho: float, intorder=None):
    """scikit-fem's (M_s, K) in the body file's node order (K in mesh axes)."""
    ref = reference.matrices(mesh, body.tags, E, nu, rho, intorder=intorder)
    return ref.Ms, ref.K


def rel_err(a, b, scale=None) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    s = np.linalg.norm(b) if scale is None else scale
    return float(np.linalg.norm(a - b) / s)

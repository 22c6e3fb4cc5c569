"""Helpers of the body-file tests (no tests here).

* ``reduce_body(mesh, out, *opts, damping=...)`` writes a body file with the
  main command ``ffr-reduce MESH -o OUT`` (free body = mean axes: centre of
  mass and principal axes; clamped; three-point), full modes stored unless
  ``full_modes=False``; ``damping`` is the body of a ``[damping]`` table
  written to a configuration file beside OUT.
* ``write_body(mesh, out, *opts)`` writes a body file with the development
  tool ``examples/write_body.rs`` — only for frames the main command cannot
  produce (the mesh frame, and an arbitrary rotated frame that checks the
  frame transformation of the invariants); $FFR_WRITE_BODY_BIN overrides the
  binary, else target/release/examples/write_body is built on first use.
* ``Body(path)`` reads a body file with the safetensors package only
  (independent of ffr-reduce's reader): ``tensors``, ``doc`` (the ffrb
  header document), and convenience views.
* ``reference_ms(...)`` — scikit-fem's M_s (and K) in the body file's node order.
* ``SCENARIO`` — an ffr-sim scenario (format with ``body=PATH``): the body
  ``beam`` hinged at its interface ``fixed`` under gravity, 5 steps of 1 ms,
  its frame position written to ``out.csv`` every step.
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

SCENARIO = """
[simulation]
end_time = 0.005
step = 1e-3
gravity = [0, 0, -9.81]

[[body]]
name = "beam"
file = "{body}"

[[joint]]
name = "hinge"
type = "revolute"
a = {{ body = "beam", interface = "fixed" }}
axis = [0, 1, 0]

[output]
file = "out.csv"
interval = 1e-3
sensors = [{{ type = "position", body = "beam" }}]
"""

WRITE_BODY = ffr.REPO / "target" / "release" / "examples" / "write_body"


def write_body_bin() -> Path:
    env = os.environ.get("FFR_WRITE_BODY_BIN")
    if env:
        return Path(env)
    if not WRITE_BODY.is_file():
        subprocess.run(["cargo", "build", "--release", "--example", "write_body"], cwd=ffr.REPO, check=True)
    return WRITE_BODY


def reduce_body(mesh, out, *opts, damping: str | None = None, full_modes: bool = True,
                env: dict | None = None) -> Path:
    """``ffr-reduce MESH -o OUT -q [--store-full-modes] [opts]``; returns OUT.

    ``damping`` (e.g. ``"ratio = 0.02"``) goes to ``OUT.toml``'s ``[damping]``
    (passed with --config); without it no configuration file is read."""
    out = Path(out)
    args = [mesh, "-o", out, "-q", *(["--store-full-modes"] if full_modes else [])]
    if damping is None:
        args.append("--no-config")
    else:
        cfg = out.with_suffix(".toml")
        cfg.write_text(f"[damping]\n{damping}\n")
        args += ["--config", cfg]
    full_env = dict(os.environ, **(env or {}))
    proc = subprocess.run([str(ffr.binary_path()), *map(str, args), *map(str, opts)],
                          capture_output=True, text=True, timeout=300, env=full_env)
    if proc.returncode != 0:
        raise AssertionError(f"ffr-reduce {mesh} failed ({proc.returncode}):\n{proc.stderr}")
    return out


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

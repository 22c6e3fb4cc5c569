"""Running the ffr-reduce binary and reading what it writes."""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sp
import scipy.sparse.linalg as spla

REPO = Path(__file__).resolve().parents[2]
DEFAULT_BIN = REPO / "target" / "release" / "ffr-reduce"

STEEL = dict(E=210e9, nu=0.3, rho=7850.0)


def on_ci() -> bool:
    """True on CI (CI=true in the environment)."""
    return os.environ.get("CI", "").lower() not in ("", "0", "false", "no")


def binary_path(build: bool = True) -> Path:
    """FFR_REDUCE_BIN, else target/release/ffr-reduce (built if absent)."""
    env = os.environ.get("FFR_REDUCE_BIN")
    if env:
        p = Path(env)
        if not p.is_file():
            raise FileNotFoundError(f"FFR_REDUCE_BIN={env} does not exist")
        return p
    if not DEFAULT_BIN.is_file() and build:
        subprocess.run(["cargo", "build", "--release"], cwd=REPO, check=True)
    if not DEFAULT_BIN.is_file():
        raise FileNotFoundError(f"{DEFAULT_BIN} not found; run `cargo build --release`")
    return DEFAULT_BIN


def run(bin_path, *args, check: bool = True, timeout: float = 120, cwd=None) -> subprocess.CompletedProcess:
    """Run the CLI with `args` (in `cwd`); with check, a non-zero exit raises with stderr."""
    env = dict(os.environ)
    env.pop("RUST_BACKTRACE", None)  # the CLI must not need it to be quiet
    proc = subprocess.run([str(bin_path), *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, env=env, cwd=cwd)
    if check and proc.returncode != 0:
        raise AssertionError(
            f"ffr-reduce {' '.join(map(str, args))} exited {proc.returncode}\n"
            f"stdout:\n{proc.stdout}\nstderr:\n{proc.stderr}")
    return proc


def info(bin_path, mesh, *opts) -> dict:
    """`ffr-reduce info MESH --json` parsed."""
    return json.loads(run(bin_path, "info", mesh, "--json", *opts).stdout)


@dataclass
class Exported:
    K: sp.csr_matrix
    M: sp.csr_matrix
    Ms: sp.csr_matrix
    tags: np.ndarray  # gmsh node tag of each node, in DOF order
    dir: Path


def read_mtx(path) -> sp.csr_matrix:
    return sp.csr_matrix(scipy.io.mmread(str(path)))


def assemble(bin_path, mesh, outdir, *opts) -> Exported:
    """`ffr-reduce assemble MESH --export-mtx OUTDIR [opts]` and read the result."""
    outdir = Path(outdir)
    run(bin_path, "assemble", mesh, "--export-mtx", outdir, *opts)
    tags = np.loadtxt(outdir / "nodes.txt", dtype=np.int64, ndmin=1)
    return Exported(read_mtx(outdir / "K.mtx"), read_mtx(outdir / "M.mtx"),
                    read_mtx(outdir / "Ms.mtx"), tags, outdir)


def material_opts(E=None, nu=None, rho=None) -> list[str]:
    opts = []
    if E is not None:
        opts += ["--youngs-modulus", repr(float(E))]
    if nu is not None:
        opts += ["--poisson-ratio", repr(float(nu))]
    if rho is not None:
        opts += ["--density", repr(float(rho))]
    return opts


def rel_fro(A, B) -> float:
    """‖A − B‖_F / ‖B‖_F for sparse or dense matrices."""
    D = A - B
    if sp.issparse(D):
        num = spla.norm(D)
        den = spla.norm(B) if sp.issparse(B) else np.linalg.norm(B)
    else:
        num, den = np.linalg.norm(D), np.linalg.norm(B)
    return float(num / den)


def worst_entries(A, B, tags, n: int = 5) -> str:
    """The largest |A − B| entries, named by (node tag, component)."""
    D = sp.coo_matrix(A - B)
    if D.nnz == 0:
        return "no differing entries"
    order = np.argsort(-np.abs(D.data))[:n]
    comp = "xyz"
    lines = []
    for k in order:
        i, j = D.row[k], D.col[k]
        lines.append(
            f"  ({tags[i // 3]}.{comp[i % 3]}, {tags[j // 3]}.{comp[j % 3]}): "
            f"ours {A[i, j]:.6e} ref {B[i, j]:.6e} diff {D.data[k]:.3e}")
    return "\n".join(lines)

"""Reference eigenvalues and analytic beam frequencies for test_modes.py.

* ``lowest`` — scipy's ARPACK (``eigsh``) in shift-invert mode on given K, M,
  optionally restricted to the free DOFs of a clamp; σ slightly below zero
  for free bodies so that ``K − σM`` is positive definite.
* ``clusters`` — groups of (numerically) equal eigenvalues.
* ``timoshenko_cantilever`` / ``euler_bernoulli_cantilever`` — bending
  frequencies of a clamped-free beam of rectangular section.
* ``run_modes`` / ``parse_table`` — the ``modes`` command, JSON and table.
* ``two_boxes`` — a mesh of two disconnected boxes (12 rigid-body modes).
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import scipy.optimize
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import ffr
import meshgen


def free_dofs(tags, fixed_tags) -> np.ndarray:
    """DOF indices (node-major, 3 per node) of the nodes not in `fixed_tags`."""
    fixed = {int(t) for t in fixed_tags}
    nodes = np.array([i for i, t in enumerate(tags) if int(t) not in fixed], dtype=np.int64)
    return np.sort(np.concatenate([3 * nodes + c for c in range(3)]))


def restrict(A, dofs) -> sp.csc_matrix:
    return sp.csr_matrix(A)[dofs][:, dofs].tocsc()


def lowest(K, M, k: int, *, sigma: float = 0.0, dofs=None, tol: float = 1e-12) -> np.ndarray:
    """The k eigenvalues of K φ = λ M φ nearest `sigma` (shift-invert eigsh), ascending."""
    if dofs is not None:
        K, M = restrict(K, dofs), restrict(M, dofs)
    K, M = sp.csc_matrix(K), sp.csc_matrix(M)
    v0 = np.random.default_rng(1).standard_normal(K.shape[0])
    w = spla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", tol=tol, v0=v0,
                   ncv=max(2 * k + 1, 20), return_eigenvectors=False)
    return np.sort(w)


def free_sigma(K, M) -> float:
    """A small negative shift for a free body: −1e-6 × median(K_ii / M_ii)
    (of order c²/h², far above the lowest elastic eigenvalues; the fraction
    keeps |σ| well below them for the small test meshes)."""
    d = np.asarray(sp.csr_matrix(K).diagonal()) / np.asarray(sp.csr_matrix(M).diagonal())
    return -1e-6 * float(np.median(d))


def split_rigid(lam: np.ndarray, count: int):
    """(rigid, elastic) parts of ascending eigenvalues whose first `count` are rigid."""
    return lam[:count], lam[count:]


def hz(lam) -> np.ndarray:
    return np.sqrt(np.maximum(np.asarray(lam, dtype=float), 0.0)) / (2 * math.pi)


def clusters(values, rtol: float = 1e-6) -> list[list[int]]:
    """Indices of ascending `values` grouped into runs of equal values
    (consecutive values within `rtol` relative of the run's first value)."""
    out: list[list[int]] = []
    for i, v in enumerate(values):
        if out and abs(v - values[out[-1][0]]) <= rtol * abs(values[out[-1][0]]):
            out[-1].append(i)
        else:
            out.append([i])
    return out


# --- beams ---------------------------------------------------------------

EB_BETA_L = (1.875104068711961, 4.694091132974175, 7.854757438237613, 10.99554073487547)


def square_shear_coefficient(nu: float) -> float:
    """Cowper's shear coefficient of a rectangular (square) section."""
    return 10 * (1 + nu) / (12 + 11 * nu)


def euler_bernoulli_cantilever(L, b, h, E, rho, modes: int = 2) -> np.ndarray:
    """Bending frequencies [Hz] of a clamped-free Euler–Bernoulli beam (bending about the axis along b)."""
    A, I = b * h, b * h ** 3 / 12
    return np.array([(bl / L) ** 2 * math.sqrt(E * I / (rho * A)) / (2 * math.pi)
                     for bl in EB_BETA_L[:modes]])


def _timoshenko_det(omega, L, E, G, rho, A, I, kappa):
    """Characteristic determinant of the clamped-free Timoshenko beam at ω
    (below the second spectrum's cut-off): real basis cosh, sinh, cos, sin.

    Equations: κGA (w'' − ψ') + ρAω² w = 0, EI ψ'' + κGA (w' − ψ) + ρIω² ψ = 0.
    BCs: w(0) = ψ(0) = 0, EI ψ'(L) = 0, κGA (w'(L) − ψ(L)) = 0.
    """
    kGA, EI = kappa * G * A, E * I
    # e^{sx}: (kGA s² + ρAω²)(EI s² − kGA + ρIω²) + (kGA s)² = 0, a quadratic in t = s²
    a = kGA * EI
    bq = kGA * (rho * I * omega ** 2 - kGA) + rho * A * omega ** 2 * EI + kGA ** 2
    c = rho * A * omega ** 2 * (rho * I * omega ** 2 - kGA)
    disc = math.sqrt(bq * bq - 4 * a * c)
    t1, t2 = (-bq + disc) / (2 * a), (-bq - disc) / (2 * a)
    assert t1 > 0 > t2, "frequency above the Timoshenko cut-off"
    s1, s2 = math.sqrt(t1), math.sqrt(-t2)
    c1 = (kGA * t1 + rho * A * omega ** 2) / (kGA * s1)
    d2 = (rho * A * omega ** 2 - kGA * s2 ** 2) / (kGA * s2)
    # columns: (w, ψ) = (cosh, c1 sinh), (sinh, c1 cosh), (cos, d2 sin), (sin, −d2 cos)
    ch, sh, co, si = math.cosh(s1 * L), math.sinh(s1 * L), math.cos(s2 * L), math.sin(s2 * L)
    rows = [
        [1, 0, 1, 0],                                    # w(0)
        [0, c1, 0, -d2],                                 # ψ(0)
        [c1 * s1 * ch, c1 * s1 * sh, d2 * s2 * co, d2 * s2 * si],  # ψ'(L)
        [s1 * sh - c1 * sh, s1 * ch - c1 * ch,           # w'(L) − ψ(L)
         -s2 * si - d2 * si, s2 * co + d2 * co],
    ]
    # scale away the exponential growth of cosh/sinh
    return np.linalg.det(np.array(rows, dtype=float)) / ch


def timoshenko_cantilever(L, b, h, E, nu, rho, kappa, modes: int = 2) -> np.ndarray:
    """Bending frequencies [Hz] of a clamped-free Timoshenko beam: roots of
    the characteristic determinant, bracketed around the Euler–Bernoulli ones."""
    G = E / (2 * (1 + nu))
    A, I = b * h, b * h ** 3 / 12
    eb = 2 * math.pi * euler_bernoulli_cantilever(L, b, h, E, rho, modes)
    out = []
    for w_eb in eb:
        f = lambda w: _timoshenko_det(w, L, E, G, rho, A, I, kappa)  # noqa: E731
        grid = np.linspace(0.7 * w_eb, 1.0000001 * w_eb, 400)
        vals = [f(w) for w in grid]
        k = next(i for i in range(len(grid) - 1, 0, -1) if np.sign(vals[i]) != np.sign(vals[i - 1]))
        out.append(scipy.optimize.brentq(f, grid[k - 1], grid[k], xtol=1e-12 * w_eb, rtol=1e-14))
    return np.array(out) / (2 * math.pi)


# --- the CLI ---------------------------------------------------------------

def run_modes(bin_path, mesh, *opts, timeout: float = 120) -> dict:
    """`ffr-reduce modes MESH --json -q OPTS` parsed (raises on a non-zero exit)."""
    proc = ffr.run(bin_path, "modes", mesh, "--json", "-q", *opts, timeout=timeout)
    return json.loads(proc.stdout)


_ROW = re.compile(r"^\s*(\d+)\s+(\S+)\s+(\S+)\s+(rigid|elastic)\s*$")
_STURM = re.compile(r"^Sturm check: (\d+) eigenvalues below (\S+) Hz, (\d+) found: (passed|FAILED)")


def parse_table(text: str) -> dict:
    """The mode rows and the Sturm line of the table printed by `modes`."""
    rows, sturm = [], None
    for line in text.splitlines():
        m = _ROW.match(line)
        if m:
            rows.append(dict(mode=int(m.group(1)), frequency_hz=float(m.group(2)),
                             residual=float(m.group(3)), kind=m.group(4)))
        m = _STURM.match(line)
        if m:
            sturm = dict(negatives=int(m.group(1)), shift_hz=float(m.group(2)),
                         expected=int(m.group(3)), passed=m.group(4) == "passed")
    return dict(modes=rows, sturm=sturm)


# --- meshes ----------------------------------------------------------------

def two_boxes(path, kind: str = "tet4", size: float = 0.05) -> Path:
    """Two disjoint boxes in one mesh (no shared node): 0.4 × 0.1 × 0.1 at
    the origin and 0.3 × 0.12 × 0.08 at x = 0.6; volume groups 'a' and 'b'."""
    import gmsh
    occ = gmsh.model.occ
    with meshgen.session("two_boxes"):
        a = occ.addBox(0, 0, 0, 0.4, 0.1, 0.1)
        b = occ.addBox(0.6, 0.02, 0.01, 0.3, 0.12, 0.08)
        occ.synchronize()
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [a]), "a")
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [b]), "b")
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        return meshgen._finish(path, kind)

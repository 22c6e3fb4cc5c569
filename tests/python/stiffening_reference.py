"""Independent geometric stiffness of unit load cases with scikit-fem.

For a body file written with ``--store-full-modes`` and its gmsh mesh, this
module recomputes ``K̄_G^j = Φᵀ (G(σ_j) ⊗ I₃) Φ`` without ffr-reduce:

1. K and M from scikit-fem on the same mesh (reference.matrices, our DOF
   order); the quadrature rule of ffr-reduce's assembly (exact for the
   geometric-stiffness integrand on straight elements);
2. the static displacement of the unit load: inertial cases as the
   consistent load ``f = −M v`` of the rigid acceleration field
   ``v(x̄) = e_k``, ``e_k × x̄`` or ``c_ij(x̄)`` (src/reduce/load_case.rs);
   an interface case as a unit master force / moment, carried to the face
   by a rigid tie (RBE2) built here, ``u_s = Aᵀ t̄ + (Aᵀ θ̄) × (x_s − x_m)``;
   a clamp (an RBE2 interface whose master is fixed) as the face's nodes
   fixed; a free body by inertia relief ``g̃ = g − M R (RᵀMR)⁻¹ Rᵀ g``
   with the mean-axis condition ``RᵀM u = 0`` making u unique;
3. the stress ``σ = λ tr ε I + 2 μ ε`` at the quadrature points
   (``basis.interpolate``) and the scalar form
   ``G_ab = ∫ ∇N_a · σ ∇N_b dV`` (skfem BilinearForm);
4. ``K̄_G = Σ_c Φ_cᵀ G Φ_c`` with ``Φ_c`` the component c of the stored
   full modes (body axes: G ⊗ I₃ is invariant under the rotation of the
   components, so the projection needs no frame change; the load
   directions do, and are taken in body axes from the file's frame).

It also solves a bar and a cantilever for the tests of this module.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from skfem import BilinearForm, asm
from skfem.models.elasticity import lame_parameters

import meshgen
import reference


@dataclass
class Model:
    """The full FE model of a mesh in our node / DOF order (mesh axes)."""

    ref: reference.Reference
    X: np.ndarray  # (n, 3) nodal positions, mesh coordinates
    tags: np.ndarray  # gmsh node tags in our order
    E: float
    nu: float

    @property
    def n(self) -> int:
        return len(self.tags)

    def index(self, node_tags) -> np.ndarray:
        pos = {int(t): i for i, t in enumerate(self.tags)}
        return np.array(sorted(pos[int(t)] for t in node_tags), dtype=np.int64)


def model(mesh_path, tags, E: float, nu: float, rho: float, intorder: int) -> Model:
    """K, M of scikit-fem in the order of ``tags`` (e.g. the body file's)."""
    ref = reference.matrices(mesh_path, tags, E, nu, rho, intorder=intorder)
    coords, _ = meshgen.read_msh(mesh_path)
    X = np.array([coords[int(t)] for t in tags])
    return Model(ref, X, np.asarray(tags), E, nu)


# ---------------------------------------------------------------- loads

def _c_ij(xb: np.ndarray, i: int, j: int) -> np.ndarray:
    """c_ij(x̄) of load_case.rs, (n, 3) in body axes."""
    e = np.eye(3)
    if i == j:
        return np.outer(xb[:, i], e[i]) - xb
    return np.outer(xb[:, j], e[i]) + np.outer(xb[:, i], e[j])


def acceleration_field(case: str, X: np.ndarray, axes: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Nodal rigid acceleration v (n, 3), mesh axes, of an inertial unit case.

    ``axes``: rows are the body axes in mesh coordinates; ``origin``: the
    body origin (mesh coordinates). The load is ``f = −M v``.
    """
    xb = (X - origin) @ axes.T
    ax = "xyz"
    if case.startswith("acceleration_"):
        vb = np.tile(np.eye(3)[ax.index(case[-1])], (len(X), 1))
    elif case.startswith("angular_acceleration_"):
        vb = np.cross(np.eye(3)[ax.index(case[-1])], xb)
    elif case.startswith("omega_"):
        vb = _c_ij(xb, ax.index(case[-2]), ax.index(case[-1]))
    else:
        raise ValueError(f"not an inertial case: {case}")
    return vb @ axes


# ---------------------------------------------------------------- statics

def rigid_modes(X: np.ndarray) -> np.ndarray:
    """(3n, 6) translations and rotations about the mesh origin, mesh axes."""
    n = len(X)
    R = np.zeros((3 * n, 6))
    for k in range(3):
        R[k::3, k] = 1.0
        R[:, 3 + k] = np.cross(np.eye(3)[k], X).ravel()
    return R


@dataclass
class Tie:
    """A rigid tie (RBE2) of the nodes ``nodes`` to a master at ``master``
    (mesh coordinates), master DOFs in body axes ``axes`` (rows)."""

    nodes: np.ndarray
    master: np.ndarray
    axes: np.ndarray


def transformation(X: np.ndarray, fixed, ties: list[Tie]):
    """``u = T z``: z = the free nodal DOFs, then 6 master DOFs per tie.

    Fixed nodes have u = 0; tied nodes follow their master rigidly:
    ``u_s = Aᵀ t̄ + (Aᵀ θ̄) × r_s = Aᵀ t̄ − [r_s]× Aᵀ θ̄``, r_s = x_s − x_m.
    Returns (T, free nodal DOF indices)."""
    n = len(X)
    dep = np.zeros(n, dtype=bool)
    dep[np.asarray(fixed, dtype=np.int64)] = True
    for t in ties:
        if dep[t.nodes].any():
            raise ValueError("a node is fixed or tied twice")
        dep[t.nodes] = True
    free = np.flatnonzero(np.repeat(~dep, 3))
    nf = len(free)
    rows, cols, vals = [free], [np.arange(nf)], [np.ones(nf)]
    for k, t in enumerate(ties):
        c0 = nf + 6 * k
        At = t.axes.T  # body → mesh
        for s in t.nodes:
            r = X[s] - t.master
            cross = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
            block = np.hstack([At, -cross @ At])  # (3, 6)
            a, b = np.nonzero(block)
            rows.append(3 * s + a), cols.append(c0 + b), vals.append(block[a, b])
    T = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(3 * n, nf + 6 * len(ties))).tocsr()
    return T, free


def master_load(nz: int, tie_index: int, n_ties: int, dof: int) -> np.ndarray:
    """Unit force (dof 0–2) or moment (3–5) at a tie's master, in z."""
    g = np.zeros(nz)
    g[nz - 6 * n_ties + 6 * tie_index + dof] = 1.0
    return g


def solve_supported(K, T, g) -> np.ndarray:
    """u = T z with (Tᵀ K T) z = g (a clamped or otherwise supported body)."""
    Kz = (T.T @ K @ T).tocsc()
    return T @ spla.spsolve(Kz, g)


def rigid_in_z(X: np.ndarray, free: np.ndarray, ties: list[Tie]) -> np.ndarray:
    """R_z with T R_z = R: free nodal rows of R, and per tie the master's
    t̄ = A r(x_m), θ̄ = A ω of each rigid motion (translation, rotation ω
    about the mesh origin)."""
    R = rigid_modes(X)
    rows = [R[free]]
    for t in ties:
        Rm = np.zeros((6, 6))
        for k in range(3):
            Rm[0:3, k] = t.axes @ np.eye(3)[k]
            Rm[0:3, 3 + k] = t.axes @ np.cross(np.eye(3)[k], t.master)
            Rm[3:6, 3 + k] = t.axes @ np.eye(3)[k]
        rows.append(Rm)
    return np.vstack(rows)


def solve_free(K, M, T, g, Rz) -> np.ndarray:
    """Inertia relief: ``g̃ = g − M_z R_z (R_zᵀ M_z R_z)⁻¹ R_zᵀ g``, then
    ``K_z z = g̃`` with the mean-axis condition ``R_zᵀ M_z z = 0``
    (a non-singular saddle-point system); returns u = T z."""
    Kz = (T.T @ K @ T).tocsr()
    Mz = (T.T @ M @ T).tocsr()
    MR = Mz @ Rz
    gt = g - MR @ np.linalg.solve(Rz.T @ MR, Rz.T @ g)
    A = sp.bmat([[Kz, sp.csr_matrix(MR)], [sp.csr_matrix(MR.T), None]]).tocsc()
    sol = spla.spsolve(A, np.concatenate([gt, np.zeros(6)]))
    return T @ sol[:Kz.shape[0]]


# ---------------------------------------------------------------- stress, K_G

def stress_at_quadrature(m: Model, u: np.ndarray) -> np.ndarray:
    """σ (3, 3, elements, points) of the displacement u (our DOF order)."""
    ref = m.ref
    usk = np.zeros(ref.vbasis.N)
    usk[ref.P] = u
    grad = ref.vbasis.interpolate(usk).grad  # (3, 3, ne, nq): du_i/dx_j
    eps = 0.5 * (grad + np.swapaxes(grad, 0, 1))
    lam, mu = lame_parameters(m.E, m.nu)
    tr = np.einsum("iien->en", eps)
    return lam * tr[None, None] * np.eye(3)[:, :, None, None] + 2 * mu * eps


@BilinearForm
def _geometric(u, v, w):
    return np.einsum("ien,ijen,jen->en", u.grad, w.sigma, v.grad)


def geometric_stiffness(m: Model, sigma: np.ndarray) -> sp.csr_matrix:
    """Scalar G_ab = ∫ ∇N_a · σ ∇N_b dV (n × n, our node order)."""
    G = asm(_geometric, m.ref.sbasis, sigma=sigma).tocsr()
    Ps = m.ref.Ps
    return G[Ps][:, Ps].tocsr()


def project(G, phi: np.ndarray) -> np.ndarray:
    """Σ_c Φ_cᵀ G Φ_c for full modes ``phi`` (n, 3, m)."""
    return sum(phi[:, c, :].T @ (G @ phi[:, c, :]) for c in range(3))


# ---------------------------------------------------------------- unit cases

AXES = "xyz"


def unit_displacement(m: Model, case: str, axes: np.ndarray, origin: np.ndarray, *,
                      fixed=(), ties: dict[str, Tie] | None = None, free: bool = False) -> np.ndarray:
    """Static displacement (3n, mesh axes) of the unit load case ``case``
    (a load_case.rs name) on the model with ``fixed`` nodes and rigid
    ``ties`` (name → Tie); ``free`` selects inertia relief."""
    ties = ties or {}
    names = list(ties)
    T, freedofs = transformation(m.X, np.asarray(fixed, dtype=np.int64), [ties[k] for k in names])
    nz = T.shape[1]
    if case.startswith("interfaces/"):
        name, what = case[len("interfaces/"):].rsplit("/", 1)
        kind, ax = what.split("_")
        dof = AXES.index(ax) + (3 if kind == "moment" else 0)
        g = master_load(nz, names.index(name), len(names), dof)
    else:
        f = -(m.ref.M @ acceleration_field(case, m.X, axes, origin).ravel())
        g = T.T @ f
    if not free:
        return solve_supported(m.ref.K, T, g)
    Rz = rigid_in_z(m.X, freedofs, [ties[k] for k in names])
    if np.abs(T @ Rz - rigid_modes(m.X)).max() > 1e-12 * max(1.0, np.abs(m.X).max()):
        raise AssertionError("T R_z differs from the rigid motions")
    return solve_free(m.ref.K, m.ref.M, T, g, Rz)


def reference_kg(m: Model, phi: np.ndarray, case: str, axes, origin, **support) -> np.ndarray:
    """K̄_G = Φᵀ (G(σ) ⊗ I₃) Φ of the unit case (``support``: see
    unit_displacement)."""
    u = unit_displacement(m, case, axes, origin, **support)
    return project(geometric_stiffness(m, stress_at_quadrature(m, u)), phi)

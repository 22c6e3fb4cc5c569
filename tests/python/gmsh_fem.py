"""A small isoparametric assembler built on gmsh's own shape functions.

An independent reference for every element kind (scikit-fem has no 15-node
wedge): shape functions and their reference gradients come from
``gmsh.model.mesh.getBasisFunctions`` in gmsh's node order, the quadrature
rule is chosen by the caller — gmsh's Gauss rules (``gmsh_rule``) or the
rules CalculiX uses by default (``CCX_RULES``, from ccx's gauss.f /
e_c3d.f), so that CalculiX's numbers can be reproduced and its reduced
integration told apart from any real discrepancy.

Reference elements (gmsh's and CalculiX's coincide): tetrahedron
(0,0,0),(1,0,0),(0,1,0),(0,0,1); hexahedron [−1,1]³; wedge = triangle
(0,0),(1,0),(0,1) × ζ ∈ [−1,1].
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

import gmsh

import meshgen

# --- CalculiX's default integration (intscheme 0 in e_c3d.f) ------------------
_G2 = 1.0 / math.sqrt(3.0)
_G3 = math.sqrt(0.6)


def _hex_gauss(n):
    x, w = np.polynomial.legendre.leggauss(n)
    pts = np.array([[a, b, c] for c in x for b in x for a in x])
    wts = np.array([wa * wb * wc for wc in w for wb in w for wa in w])
    return pts, wts


def _tri3_line(zs, wz):
    tri = [(1 / 6, 1 / 6), (2 / 3, 1 / 6), (1 / 6, 2 / 3)]
    pts = np.array([[u, v, z] for z in zs for (u, v) in tri])
    wts = np.array([wzz / 6.0 for wzz in wz for _ in tri])
    return pts, wts


_A, _B = 0.5854101966249685, 0.1381966011250105
CCX_RULES = {
    # C3D4: 1 point (gauss3d4)
    "tet4": (np.array([[0.25, 0.25, 0.25]]), np.array([1 / 6])),
    # C3D10: 4 points (gauss3d5) — degree 2: stiffness of a straight tet10 is
    # exact, the consistent mass (degree 4) is not.
    "tet10": (np.array([[_B, _B, _B], [_A, _B, _B], [_B, _A, _B], [_B, _B, _A]]),
              np.full(4, 1 / 24)),
    # C3D8: 2×2×2 (gauss3d2); C3D20: 3×3×3 (gauss3d3) — exact on boxes.
    "hex8": _hex_gauss(2),
    "hex20": _hex_gauss(3),
    # C3D6: 2 points (gauss3d7): triangle centroid × 2 Gauss points in ζ.
    "wedge6": (np.array([[1 / 3, 1 / 3, -_G2], [1 / 3, 1 / 3, _G2]]), np.array([0.5, 0.5])),
    # C3D15: 9 points (gauss3d8): 3-point triangle rule (degree 2) × 3 Gauss.
    "wedge15": _tri3_line([-_G3, 0.0, _G3], [5 / 9, 8 / 9, 5 / 9]),
}


def gmsh_rule(kind: str, order: int):
    """gmsh's Gauss rule of the given polynomial order for this kind."""
    with meshgen.session("rule"):
        pts, w = gmsh.model.mesh.getIntegrationPoints(meshgen.GMSH_TYPE[kind], f"Gauss{order}")
    return np.asarray(pts).reshape(-1, 3), np.asarray(w)


def _basis(kind: str, pts: np.ndarray):
    et = meshgen.GMSH_TYPE[kind]
    with meshgen.session("basis"):
        _, N, _ = gmsh.model.mesh.getBasisFunctions(et, pts.ravel().tolist(), "Lagrange")
        _, dN, _ = gmsh.model.mesh.getBasisFunctions(et, pts.ravel().tolist(), "GradLagrange")
    nq = pts.shape[0]
    N = np.asarray(N).reshape(nq, -1)
    dN = np.asarray(dN).reshape(nq, -1, 3)
    return N, dN


def matrices(mesh_path, tags, E: float, nu: float, rho: float, rule=None, kind_rule=None,
             kind_material=None):
    """K and M (3n × 3n, node-major in the order of ``tags``).

    ``rule = (points, weights)`` on gmsh's reference element, or
    ``kind_rule = {kind: (points, weights)}`` for meshes of several kinds;
    ``kind_material = {kind: (E, nu, rho)}`` overrides the material per kind.
    """
    coords, elements = meshgen.read_msh(mesh_path)
    index = {int(t): i for i, t in enumerate(tags)}
    n = len(tags)
    rows, cols, kv, mv = [], [], [], []
    for kind, conn in elements:
        Ek, nuk, rhok = (kind_material or {}).get(kind, (E, nu, rho))
        lam = Ek * nuk / ((1 + nuk) * (1 - 2 * nuk))
        mu = Ek / (2 * (1 + nuk))
        pts, w = rule if rule is not None else kind_rule[kind]
        N, dN = _basis(kind, pts)
        X = np.array([[coords[int(t)] for t in e] for e in conn])  # (ne, na, 3)
        J = np.einsum("eai,qaj->eqij", X, dN)                    # dx_i/dξ_j
        det = np.linalg.det(J)
        if np.any(det <= 0):
            raise ValueError("non-positive Jacobian in the reference assembly")
        G = np.einsum("qaj,eqji->eqai", dN, np.linalg.inv(J))   # ∂N_a/∂x_i
        wd = det * w[None, :]                                     # (ne, nq)
        na = N.shape[1]
        # K[a i, b j] = Σ_q wd (λ G_ai G_bj + μ G_aj G_bi + μ δ_ij G_a·G_b)
        Ke = (lam * np.einsum("eq,eqai,eqbj->eaibj", wd, G, G)
              + mu * np.einsum("eq,eqaj,eqbi->eaibj", wd, G, G)
              + mu * np.einsum("eq,eqak,eqbk,ij->eaibj", wd, G, G, np.eye(3)))
        Ms = rhok * np.einsum("eq,qa,qb->eab", wd, N, N)
        Me = np.einsum("eab,ij->eaibj", Ms, np.eye(3))
        idx = np.vectorize(index.__getitem__)(conn)               # (ne, na)
        dof = (3 * idx[:, :, None] + np.arange(3)[None, None, :]).reshape(len(conn), 3 * na)
        r = np.repeat(dof, 3 * na, axis=1).ravel()
        c = np.tile(dof, (1, 3 * na)).ravel()
        rows.append(r)
        cols.append(c)
        kv.append(Ke.reshape(len(conn), -1).ravel())
        mv.append(Me.reshape(len(conn), -1).ravel())
    r, c = np.concatenate(rows), np.concatenate(cols)
    K = sp.csr_matrix((np.concatenate(kv), (r, c)), shape=(3 * n, 3 * n))
    M = sp.csr_matrix((np.concatenate(mv), (r, c)), shape=(3 * n, 3 * n))
    return K, M

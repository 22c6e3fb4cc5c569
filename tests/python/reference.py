"""Reference K, M and M_s from scikit-fem on the same gmsh mesh.

The mesh is read through gmsh itself (meshgen.read_msh), not through
ffr-reduce. skfem numbers its global DOFs by entity (vertices, then edges,
then facets, then cells); ffr-reduce numbers them node-major in its own node
order (nodes.txt). The permutation between the two is built from topology:

* a corner node is an skfem vertex;
* a midside node is the skfem edge between the two corners that gmsh's edge
  table (meshgen.GMSH_EDGES) names for its local index;
* a hex27 face node is the skfem facet with the same four corners, the
  centre node the cell's interior DOF.

The permutation is then checked geometrically: skfem's own location of every
mapped DOF (basis.doflocs) must coincide with the gmsh node it was mapped to.

Vertex orders: skfem's tetrahedra and wedges accept gmsh's corner order
as is; hexahedra are permuted with skfem's own meshio table (HEX_MAPPING:
gmsh's hex corner order equals VTK's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

import skfem
from skfem import Basis, BilinearForm, ElementVector, asm
from skfem.helpers import dot
from skfem.io.meshio import INV_HEX_MAPPING
from skfem.models.elasticity import lame_parameters, linear_elasticity
from skfem.quadrature import get_quadrature_line, get_quadrature_tri

import meshgen

CORNERS = {"tet4": 4, "tet10": 4, "hex8": 8, "hex20": 8, "hex27": 8,
           "wedge6": 6, "wedge15": 6}


def wedge_quadrature(tri_order: int = 4, line_order: int = 5):
    """Tensor rule triangle × line on skfem's reference wedge.

    (skfem 12.0.2's own wedge rule integrates 1 to 0.25 instead of 0.5, so
    it is not used.) tri_order 4 × 3 Gauss points integrates the wedge6 K
    and M exactly on right prisms.
    """
    Xt, Wt = get_quadrature_tri(tri_order)
    Xl, Wl = get_quadrature_line(line_order)
    X = np.vstack([np.repeat(Xt[0], Xl.shape[1]), np.repeat(Xt[1], Xl.shape[1]),
                   np.tile(Xl[0], Xt.shape[1])])
    W = np.outer(Wt, Wl).ravel()
    return X, W


@dataclass
class Reference:
    K: sp.csr_matrix
    M: sp.csr_matrix
    Ms: sp.csr_matrix
    kind: str
    volume: float
    # skfem's bases and the maps from our DOF / node order to skfem's:
    # DOF 3i + c of ours is vector-basis DOF P[3i + c], node i scalar DOF Ps[i].
    vbasis: Basis | None = None
    sbasis: Basis | None = None
    P: np.ndarray | None = None
    Ps: np.ndarray | None = None


@BilinearForm
def _vector_mass(u, v, w):
    return w.rho * dot(u, v)


@BilinearForm
def _scalar_mass(u, v, w):
    return w.rho * u * v


def _codes(entities: np.ndarray, nv: int) -> np.ndarray:
    """One integer per entity (columns of vertex ids), independent of vertex order."""
    s = np.sort(np.asarray(entities, dtype=np.int64), axis=0)
    code = np.zeros(s.shape[1], dtype=np.int64)
    for row in s:
        code = code * nv + row
    return code


def _lookup(codes, order, wanted) -> np.ndarray:
    """Indices k with codes[k] == wanted (all must exist)."""
    pos = np.searchsorted(codes, wanted, sorter=order)
    k = order[np.minimum(pos, len(codes) - 1)]
    if not np.array_equal(codes[k], wanted):
        raise AssertionError("a gmsh edge/face has no skfem counterpart")
    return k


def matrices(mesh_path, tags, E: float, nu: float, rho: float, *, intorder=None,
             quadrature=None) -> Reference:
    """skfem K, M (3n × 3n) and M_s (n × n) in ffr-reduce's DOF order.

    ``tags`` are the gmsh node tags in ffr-reduce's node order (nodes.txt).
    ``intorder`` / ``quadrature`` select skfem's rule (see the tests for why
    each choice integrates exactly or matches ffr-reduce's rule).
    """
    coords, elements = meshgen.read_msh(mesh_path)
    if len(elements) != 1:
        raise ValueError("reference assembly supports one element kind per mesh")
    kind, conn = elements[0]
    nc = CORNERS[kind]
    corner_tags = np.unique(conn[:, :nc])
    vid = {int(t): i for i, t in enumerate(corner_tags)}
    p = np.ascontiguousarray(np.array([coords[int(t)] for t in corner_tags]).T)
    t = np.ascontiguousarray(np.vectorize(vid.__getitem__)(conn[:, :nc]).T.astype(np.int32))
    X = np.array([[coords[int(n)] for n in e] for e in conn])  # (ne, nn, 3)

    if kind.startswith("hex"):
        t = np.ascontiguousarray(t[INV_HEX_MAPPING[:8]])
    mesh1 = {"tet4": skfem.MeshTet1, "tet10": skfem.MeshTet1, "wedge6": skfem.MeshWedge1,
             }.get(kind, skfem.MeshHex1)(p, t)

    # where each of our nodes lives in skfem: (entity, index)
    where: dict[int, tuple[str, int]] = {int(tg): ("v", i) for tg, i in vid.items()}
    ne, nv = conn.shape[0], len(corner_tags)
    tv = np.vectorize(vid.__getitem__)(conn[:, :nc])  # (ne, nc) vertex ids
    if kind in meshgen.GMSH_EDGES:
        codes = _codes(mesh1.edges, nv)
        order = np.argsort(codes)
        edge_pos = np.zeros((3, mesh1.edges.shape[1]))
        for j, (a, b) in enumerate(meshgen.GMSH_EDGES[kind]):
            k = _lookup(codes, order, _codes(np.vstack([tv[:, a], tv[:, b]]), nv))
            for tg, kk in zip(conn[:, nc + j], k):
                where[int(tg)] = ("e", int(kk))
            edge_pos[:, k] = X[:, nc + j].T
    if kind == "hex27":
        codes = _codes(mesh1.facets, nv)
        order = np.argsort(codes)
        facet_pos = np.zeros((3, mesh1.facets.shape[1]))
        for j, face in enumerate(meshgen.GMSH_HEX27_FACES):
            k = _lookup(codes, order, _codes(tv[:, list(face)].T, nv))
            for tg, kk in zip(conn[:, 20 + j], k):
                where[int(tg)] = ("f", int(kk))
            facet_pos[:, k] = X[:, 20 + j].T
        for e in range(ne):
            where[int(conn[e, 26])] = ("i", e)

    if kind == "tet4":
        mesh, elem = mesh1, skfem.ElementTetP1()
    elif kind == "tet10":
        mesh = skfem.MeshTet2(np.ascontiguousarray(np.hstack([p, edge_pos])), t)
        elem = skfem.ElementTetP2()
    elif kind == "hex8":
        mesh, elem = mesh1, skfem.ElementHex1()
    elif kind == "hex20":
        # no skfem mesh class carries 20-node geometry: the map is trilinear,
        # which is exact when every midside node is its edge's midpoint.
        for j, (a, b) in enumerate(meshgen.GMSH_EDGES[kind]):
            off = np.abs(X[:, 8 + j] - 0.5 * (X[:, a] + X[:, b])).max()
            if off > 1e-12 * np.abs(X).max():
                raise ValueError("hex20 reference needs straight edges with midpoint nodes")
        mesh, elem = mesh1, skfem.ElementHexS2()
    elif kind == "hex27":
        centres = X[:, 26].T
        mesh = skfem.MeshHex2(np.ascontiguousarray(np.hstack([p, edge_pos, facet_pos, centres])), t)
        elem = skfem.ElementHex2()
    elif kind == "wedge6":
        mesh, elem = mesh1, skfem.ElementWedge1()
        if quadrature is None:
            quadrature = wedge_quadrature()
    else:
        raise ValueError(f"no scikit-fem element for {kind}")

    kw = {}
    if quadrature is not None:
        kw["quadrature"] = quadrature
    elif intorder is not None:
        kw["intorder"] = intorder
    vbasis = Basis(mesh, ElementVector(elem), **kw)
    sbasis = Basis(mesh, elem, **kw)

    ent = {"v": vbasis.nodal_dofs, "e": getattr(vbasis, "edge_dofs", None),
           "f": getattr(vbasis, "facet_dofs", None), "i": getattr(vbasis, "interior_dofs", None)}
    sent = {"v": sbasis.nodal_dofs, "e": getattr(sbasis, "edge_dofs", None),
            "f": getattr(sbasis, "facet_dofs", None), "i": getattr(sbasis, "interior_dofs", None)}
    tags = np.asarray(tags)
    n = len(tags)
    P = np.empty(3 * n, dtype=np.int64)
    Ps = np.empty(n, dtype=np.int64)
    for i, tg in enumerate(tags):
        what, k = where[int(tg)]
        P[3 * i:3 * i + 3] = ent[what][:, k]
        Ps[i] = sent[what][0, k]
    if vbasis.N != 3 * n or len(np.unique(P)) != 3 * n:
        raise AssertionError(f"DOF map is not a bijection: skfem has {vbasis.N} DOFs, ours {3 * n}")
    # geometric check of the permutation
    ours_xyz = np.array([coords[int(tg)] for tg in tags])
    loc = sbasis.doflocs[:, Ps].T
    err = np.abs(loc - ours_xyz).max()
    scale = np.abs(ours_xyz).max()
    if err > 1e-12 * scale:
        raise AssertionError(f"skfem DOF locations do not match the gmsh nodes (max error {err:g})")

    lam, mu = lame_parameters(E, nu)
    K = asm(linear_elasticity(lam, mu), vbasis)
    M = asm(_vector_mass, vbasis, rho=rho)
    Ms = asm(_scalar_mass, sbasis, rho=rho)
    volume = float(asm(_scalar_mass, sbasis, rho=1.0).sum())
    return Reference(K.tocsr()[P][:, P].tocsr(), M.tocsr()[P][:, P].tocsr(),
                     Ms.tocsr()[Ps][:, Ps].tocsr(), kind, volume, vbasis, sbasis, P, Ps)

#!/usr/bin/env python3
"""Generate tests/data/elements/reference.json, the oracle for src/fem/element
and src/fem/quadrature unit tests (the Rust tests read the JSON; they do not
need Python).

Sources of truth:
  * gmsh (Python API, gmsh.model.mesh.getElementProperties): reference node
    coordinates in gmsh node order, per element type.
  * meshio: gmsh -> meshio node permutation (meshio/gmsh/common.py,
    _gmsh_to_meshio_order) and meshio -> VTK permutation
    (meshio/_vtk_common.py, meshio_to_vtk_order, used by its VTU/VTK writers).
  * scikit-fem: element-local DOF order of ElementTetP1/P2, ElementHex1/HexS2/
    Hex2, ElementWedge1, found by importing one gmsh-ordered element through
    meshio into scikit-fem and matching DOF locations to gmsh nodes; and the
    tetrahedron / triangle quadrature rules (skfem.quadrature).

Run:  /tmp/venv/bin/python tools/make_element_fixtures.py
"""
import json
import os
import re
import sys

import gmsh
import meshio
import numpy as np
import skfem
import skfem.io.meshio
from meshio._vtk_common import meshio_to_vtk_order
from meshio.gmsh.common import _gmsh_to_meshio_order
from skfem import (Basis, ElementHex1, ElementHex2, ElementHexS2, ElementTetP1,
                   ElementTetP2, ElementWedge1, MeshWedge1)
from skfem.quadrature import get_quadrature_tet, get_quadrature_tri

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests",
                   "data", "elements", "reference.json")

# (our name, gmsh type, meshio cell type)
KINDS = [
    ("tet4", 4, "tetra"),
    ("tet10", 11, "tetra10"),
    ("hex8", 5, "hexahedron"),
    ("hex20", 17, "hexahedron20"),
    ("hex27", 12, "hexahedron27"),
    ("wedge6", 6, "wedge"),
    ("wedge15", 18, "wedge15"),
]

# A generic affine map so that DOF-location matching is unambiguous.
A = np.array([[1.0, 0.1, 0.2], [0.05, 1.2, 0.1], [0.0, 0.15, 0.9]])
B = np.array([3.0, 4.0, 5.0])


def ref_nodes(gtype):
    _, _, _, nn, coords, _ = gmsh.model.mesh.getElementProperties(gtype)
    return np.array(coords, dtype=float).reshape(nn, 3)


def match(points, dof_locs):
    """Index of the gmsh node at each scikit-fem DOF location."""
    perm = []
    for x in dof_locs:
        d = np.linalg.norm(points - x, axis=1)
        k = int(np.argmin(d))
        assert d[k] < 1e-12, (x, d[k])
        perm.append(k)
    return perm


def skfem_perm(gtype, mtype):
    """skfem element-local DOF j sits at gmsh node perm[j]."""
    X = ref_nodes(gtype) @ A.T + B
    n = len(X)
    if mtype in ("tetra", "tetra10", "hexahedron", "hexahedron27"):
        conn = _gmsh_to_meshio_order(mtype, np.arange(n)[None, :])
        mesh = skfem.io.meshio.from_meshio(meshio.Mesh(X, [(mtype, conn)]))
        elem = {"tetra": ElementTetP1, "tetra10": ElementTetP2,
                "hexahedron": ElementHex1, "hexahedron27": ElementHex2}[mtype]()
    elif mtype == "hexahedron20":
        # scikit-fem has no 20-node mesh: corners as MeshHex1 + ElementHexS2
        conn = _gmsh_to_meshio_order("hexahedron", np.arange(8)[None, :])
        mesh = skfem.io.meshio.from_meshio(
            meshio.Mesh(X[:8], [("hexahedron", conn)]))
        elem = ElementHexS2()
    elif mtype == "wedge":
        mesh = MeshWedge1(np.ascontiguousarray(X.T), np.arange(6)[:, None])
        elem = ElementWedge1()
    else:
        return None  # no quadratic wedge in scikit-fem
    basis = Basis(mesh, elem)
    dofs = basis.element_dofs[:, 0]
    return match(X, basis.doflocs[:, dofs].T)


def rule(X, W):
    return {"points": np.asarray(X).T.tolist(), "weights": np.asarray(W).tolist()}


def main():
    gmsh.initialize()
    out = {"generator": "tools/make_element_fixtures.py",
           "gmsh_version": gmsh.__version__,
           "meshio_version": meshio.__version__,
           "skfem_version": skfem.__version__,
           "elements": {}}
    for name, gtype, mtype in KINDS:
        nodes = ref_nodes(gtype)
        n = len(nodes)
        g2m = _gmsh_to_meshio_order(mtype, np.arange(n)[None, :])[0]
        m2v = meshio_to_vtk_order(mtype)
        g2v = g2m if m2v is None else g2m[m2v]
        out["elements"][name] = {
            "gmsh_type": gtype,
            "reference_nodes": nodes.tolist(),
            "gmsh_to_meshio": [int(i) for i in g2m],
            "gmsh_to_vtk_via_meshio": [int(i) for i in g2v],
            "gmsh_to_skfem": skfem_perm(gtype, mtype),
        }
    gmsh.finalize()
    out["skfem_tet_rules"] = {str(d): rule(*get_quadrature_tet(d)) for d in (1, 2, 3, 4)}
    out["skfem_tri_rules"] = {str(d): rule(*get_quadrature_tri(d)) for d in (2, 4)}
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    text = json.dumps(out, indent=1)
    # one line per innermost list of numbers (a node, a point, a permutation)
    text = re.sub(r"\[\s*([-0-9.e+,\s]*?)\s*\]",
                  lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
    with open(OUT, "w") as f:
        f.write(text + "\n")
    print("wrote", os.path.normpath(OUT), file=sys.stderr)


if __name__ == "__main__":
    main()

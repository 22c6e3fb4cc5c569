"""The stored geometric stiffness of unit load cases, K̄_G^j =
Φᵀ (G(σ_j) ⊗ I₃) Φ, against an independent computation with scikit-fem
(stiffening_reference.py) on the same mesh, projected on the body file's
stored full modes: equal to 1e-8 of max|K̄_G^j|.

Bodies (straight-sided tet10 and hex20 beams, reduced with
--store-full-modes):

* clamped at an RBE2 interface on the x = 0 face (Python fixes the face's
  nodes: a clamped RBE2 master ties them to a fixed point), with an RBE2
  tip interface; cases: two centrifugal products, a translational and an
  angular acceleration, a force and a moment at the tip master (Python
  builds the rigid tie of the tip face itself);
* free (mean axes, inertia relief), with the same two RBE2 interfaces
  (both faces rigid, tied by Python): a force and a moment at the tip
  master, a centrifugal product, and a translational acceleration, whose
  relieved load vanishes (K̄_G = 0).

Load directions and positions are in body axes about the body origin: the
frame (origin, axes) is read from the file's header document; the tip
master's stored position is checked against the face centre first.

Quadrature: the statics here use the rule of our assembly — tet10 the
11-point Keast rule (skfem intorder 4), hex20 3 × 3 × 3 Gauss (intorder 5);
our G(σ) of tet10 uses the 5-point rule of degree 3 (fem::quadrature::
geometric_degree), here G(σ) uses skfem's intorder 4: on straight tet10 the
integrand ∇N σ ∇N is a cubic, integrated exactly by both, so the two
independent rules must agree; on the rectangular hex20 both use the same
Gauss points.
"""

import numpy as np
import pytest

import meshgen
import stiffening_reference as sr
from test_body_helpers import Body, reduce_body

MAT = dict(E=70e9, nu=0.33, rho=2700.0)
L, W, H = 0.4, 0.1, 0.05
TOL = 1e-8

MESHES = {
    "tet10": (dict(kind="tet10", size=0.05), 4),
    "hex20": (dict(kind="hex20", divisions=(8, 2, 1)), 5),
}
CLAMPED_CASES = ["omega_zz", "omega_xy", "acceleration_y", "angular_acceleration_x",
                 "interfaces/tip/force_z", "interfaces/tip/moment_x"]
FREE_CASES = ["interfaces/tip/force_y", "interfaces/tip/moment_z", "omega_xx"]


def _mesh(meshes, kind):
    kw, _ = MESHES[kind]
    return meshgen.beam(meshes / f"kg_{kind}.msh", dims=(L, W, H), **kw)


def _opts():
    return ["--material", "default={E!r},{nu!r},{rho!r}".format(**MAT), "--interface", "fixed=rbe2",
            "--interface", "tip=rbe2"]


@pytest.fixture(scope="module", params=sorted(MESHES))
def clamped(request, meshes, ffr_bin):
    kind = request.param
    mesh = _mesh(meshes, kind)
    body = Body(reduce_body(mesh, meshes / f"kg_{kind}_clamped.ffrb", *_opts(),
                            "--reference", "clamped:fixed", "--method", "craig-bampton", "-n", "4"))
    model = sr.model(mesh, body.tags, MAT["E"], MAT["nu"], MAT["rho"], intorder=MESHES[kind][1])
    return kind, mesh, body, model


@pytest.fixture(scope="module", params=sorted(MESHES))
def free(request, meshes, ffr_bin):
    kind = request.param
    mesh = _mesh(meshes, kind)
    body = Body(reduce_body(mesh, meshes / f"kg_{kind}_free.ffrb", *_opts(), "--reference", "free",
                            "--method", "modal", "-n", "6"))
    model = sr.model(mesh, body.tags, MAT["E"], MAT["nu"], MAT["rho"], intorder=MESHES[kind][1])
    return kind, mesh, body, model


def _tie(mesh, body, model, name):
    """The rigid tie (RBE2) of the end face `name` ('fixed' at x = 0, 'tip'
    at x = L): master at the face centre (checked against the body file's
    stored master position), DOFs in body axes."""
    centre = np.array([0.0 if name == "fixed" else L, W / 2, H / 2])
    stored = body[f"interfaces/{name}/position"]
    np.testing.assert_allclose(stored, body.axes @ (centre - body.origin), rtol=0, atol=1e-12)
    return sr.Tie(model.index(meshgen.group_nodes(mesh, name)), centre, body.axes)


def _compare(name, ours, ref):
    scale = np.abs(ref).max()
    assert scale > 0, f"{name}: the reference is zero"
    assert ours.shape == ref.shape, f"{name}: {ours.shape} vs {ref.shape}"
    err = np.abs(ours - ref).max() / scale
    assert err <= TOL, f"{name}: max|ours − ref| / max|ref| = {err:.3e} > {TOL:g}\nours\n{ours}\nref\n{ref}"


def _stored(body, case):
    key = f"stiffening/{case}"
    assert key in body.tensors, f"{key} not in {body.path.name}: {sorted(k for k in body.tensors if 'stiff' in k)}"
    return body[key]


@pytest.mark.parametrize("case", CLAMPED_CASES)
def test_clamped_body(clamped, case):
    kind, mesh, body, model = clamped
    assert body.doc["format_version"] >= 3
    np.testing.assert_allclose(body.axes, np.eye(3), atol=0)  # clamped: mesh axes
    fixed = model.index(meshgen.group_nodes(mesh, "fixed"))
    ref = sr.reference_kg(model, body["modes/full"], case, body.axes, body.origin, fixed=fixed,
                          ties={"tip": _tie(mesh, body, model, "tip")})
    _compare(f"{kind} clamped {case}", _stored(body, case), ref)


@pytest.mark.parametrize("case", FREE_CASES)
def test_free_body_inertia_relief(free, case):
    kind, mesh, body, model = free
    ref = sr.reference_kg(model, body["modes/full"], case, body.axes, body.origin,
                          ties={k: _tie(mesh, body, model, k) for k in ("fixed", "tip")}, free=True)
    _compare(f"{kind} free {case}", _stored(body, case), ref)


def test_free_body_translational_acceleration_is_relieved(free):
    """A rigid translational acceleration of a free body is balanced by its
    own inertia: no stress, K̄_G = 0 (to rounding, against the scale of a
    loaded case)."""
    kind, _, body, _ = free
    scale = np.abs(_stored(body, "omega_xx")).max()
    for ax in "xyz":
        got = np.abs(_stored(body, f"acceleration_{ax}")).max()
        assert got <= 1e-8 * scale, f"{kind}: acceleration_{ax} gives {got:.3e} (omega_xx: {scale:.3e})"


def test_clamp_interface_loads_give_no_stress(clamped):
    """Loads on the clamped master are carried by the clamp: K̄_G = 0."""
    kind, _, body, _ = clamped
    scale = np.abs(_stored(body, "interfaces/tip/force_z")).max()
    for k in range(6):
        what = ("force_", "moment_")[k // 3] + "xyz"[k % 3]
        got = np.abs(_stored(body, f"interfaces/fixed/{what}")).max()
        assert got <= 1e-10 * scale, f"{kind}: interfaces/fixed/{what} = {got:.3e}"

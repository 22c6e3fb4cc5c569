"""`ffr-reduce info`: volume, mass, centre of mass and inertia tensor.

* A box meshed with straight-sided elements (hex8 structured, tet4, tet10,
  also rotated) is represented exactly, and the mass properties are
  polynomial integrals computed exactly by the consistent mass: they must
  equal the analytic values to rounding (1e-12 relative).
* A circular cylinder is only approximated by the mesh: with tet10 the
  midside nodes lie on the cylinder, and the error must fall quickly under
  refinement (isoparametric P2 geometry: O(h⁴) for these quantities; checked
  as at least a factor 8 per halving of h).
* `--length-unit` scales coordinates to metres when reading: a mesh in mm
  read with `--length-unit mm` gives the same SI mass properties.
"""

import math

import numpy as np
import pytest

import gmsh

import ffr
import meshgen

RHO = 7850.0
ORIGIN = (0.1, -0.2, 0.3)
DIMS = (0.3, 0.2, 0.1)


def _rotation(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _box_analytic(rho, origin, dims, rotation=None):
    a, b, c = dims
    V = a * b * c
    m = rho * V
    J = m / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    com = np.asarray(dims) / 2
    R = np.eye(3) if rotation is None else _rotation(*rotation)
    return V, m, np.asarray(origin) + R @ com, R @ J @ R.T


BOXES = {
    "hex8": dict(kind="hex8", divisions=(3, 2, 2)),
    "tet4": dict(kind="tet4", size=0.05),
    "tet10": dict(kind="tet10", size=0.06),
    "tet10-rotated": dict(kind="tet10", size=0.06, rotation=((1.0, 2.0, 3.0), 0.7)),
}


@pytest.mark.parametrize("name", sorted(BOXES))
def test_box_exact(name, meshes, ffr_bin):
    kw = dict(BOXES[name])
    path = meshgen.block(meshes / f"mp_box_{name}.msh", dims=DIMS, origin=ORIGIN,
                         groups=("box", None, None), **kw)
    V, m, com, J = _box_analytic(RHO, ORIGIN, DIMS, kw.get("rotation"))
    got = ffr.info(ffr_bin, path)
    assert got["volume"] == pytest.approx(V, rel=1e-12)
    assert got["mass"] == pytest.approx(m, rel=1e-12)
    np.testing.assert_allclose(got["center_of_mass"], com, rtol=0, atol=1e-12 * np.abs(com).max())
    Jg = np.array(got["inertia"])
    assert Jg.shape == (3, 3)
    np.testing.assert_allclose(Jg, J, rtol=0, atol=1e-12 * np.abs(J).max())


def test_inertia_exactly_symmetric(meshes, ffr_bin):
    """J is symmetric by definition; consumers may read one triangle only, so
    the printed tensor must be symmetric bit for bit (compute k ≤ l, mirror)."""
    kw = dict(BOXES["tet10-rotated"])
    path = meshgen.block(meshes / "mp_box_sym.msh", dims=DIMS, origin=ORIGIN,
                         groups=("box", None, None), **kw)
    J = np.array(ffr.info(ffr_bin, path)["inertia"])
    assert np.array_equal(J, J.T), f"inertia tensor is not symmetric: J − Jᵀ =\n{J - J.T}"


def test_density_option_scales_mass(meshes, ffr_bin):
    path = meshgen.block(meshes / "mp_density.msh", "hex8", dims=DIMS, origin=ORIGIN,
                         divisions=(2, 2, 1), groups=("box", None, None))
    steel = ffr.info(ffr_bin, path)
    alu = ffr.info(ffr_bin, path, "--density", "2700")
    assert alu["volume"] == steel["volume"]
    assert alu["mass"] == pytest.approx(steel["mass"] * 2700 / 7850, rel=1e-14)
    Js = np.array(steel["inertia"]) * 2700 / 7850
    np.testing.assert_allclose(np.array(alu["inertia"]), Js, rtol=0, atol=1e-14 * np.abs(Js).max())


R_CYL, L_CYL = 0.05, 0.2


def _cylinder_errors(got):
    V = math.pi * R_CYL ** 2 * L_CYL
    m = RHO * V
    Jx = m * (3 * R_CYL ** 2 + L_CYL ** 2) / 12
    J = np.diag([Jx, Jx, m * R_CYL ** 2 / 2])
    return dict(
        volume=abs(got["volume"] / V - 1),
        mass=abs(got["mass"] / m - 1),
        com=np.abs(np.array(got["center_of_mass"]) - [0, 0, L_CYL / 2]).max() / L_CYL,
        inertia=np.abs(np.array(got["inertia"]) - J).max() / np.abs(J).max(),
    )


def test_cylinder_converges(meshes, ffr_bin):
    errors = []
    for h in (0.04, 0.02, 0.01):
        path = meshgen.cylinder(meshes / f"mp_cyl_{h}.msh", "tet10", R_CYL, L_CYL, size=h)
        errors.append(_cylinder_errors(ffr.info(ffr_bin, path)))
    for key in ("volume", "mass", "inertia"):
        e = [x[key] for x in errors]
        assert e[0] < 2e-3 and e[2] < 5e-6, f"{key}: errors {e}"
        assert e[1] < e[0] / 8 and e[2] < e[1] / 8, f"{key} does not converge like h^4: {e}"
    assert max(x["com"] for x in errors) < 1e-5


@pytest.mark.parametrize("unit,factor", [("mm", 1e-3), ("cm", 1e-2), ("in", 0.0254)])
def test_length_unit(unit, factor, meshes, ffr_bin):
    """The mesh in `unit` is the metre mesh with every coordinate divided by `factor`."""
    src = meshgen.cylinder(meshes / "mp_unit_m.msh", "tet10", R_CYL, L_CYL, size=0.03)
    dst = meshes / f"mp_unit_{unit}.msh"
    s = 1.0 / factor
    with meshgen.session("scale"):
        gmsh.open(str(src))
        gmsh.model.mesh.affineTransform([s, 0, 0, 0, 0, s, 0, 0, 0, 0, s, 0])
        meshgen.save(dst)
    ref = ffr.info(ffr_bin, src)
    got = ffr.info(ffr_bin, dst, "--length-unit", unit)
    assert got["volume"] == pytest.approx(ref["volume"], rel=1e-12)
    assert got["mass"] == pytest.approx(ref["mass"], rel=1e-12)
    np.testing.assert_allclose(got["center_of_mass"], ref["center_of_mass"], rtol=0, atol=1e-14)
    Jr = np.array(ref["inertia"])
    np.testing.assert_allclose(np.array(got["inertia"]), Jr, rtol=0, atol=1e-12 * np.abs(Jr).max())
    np.testing.assert_allclose(got["bounding_box"]["max"], ref["bounding_box"]["max"], rtol=1e-14)
    # without the option the same file is read as metres
    raw = ffr.info(ffr_bin, dst)
    assert raw["volume"] == pytest.approx(ref["volume"] * s ** 3, rel=1e-12)

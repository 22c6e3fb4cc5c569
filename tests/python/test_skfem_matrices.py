"""K, M and M_s of ffr-reduce against scikit-fem on the same meshes.

Same mesh, same element, same (or an exact) quadrature on both sides, so the
matrices must agree to rounding: ‖A_ours − A_skfem‖_F / ‖A_skfem‖_F ≤ 1e-10.

Why each case integrates identically:

* straight-sided tets, rectangular hexes and right prisms have polynomial
  integrands; ffr-reduce's default rules (src/fem/quadrature.rs) and the
  skfem rules chosen here are both exact for them;
* the curved bracket (tet10, isoparametric: gmsh puts the midside nodes on
  the CAD surface) has rational integrands; skfem's MeshTet2 maps the same
  way and intorder=4 is the same 11-point Keast rule that ffr-reduce uses;
* the trapezoid ("skewed") hexes are non-affine; skfem's intorder 3 / 5 are
  the 2×2×2 / 3×3×3 Gauss rules of ffr-reduce's hex8 / hex20 and hex27.

The mesh is read in Python through gmsh, and skfem's DOF numbering is mapped
to ours by topology and then checked geometrically (reference.py).
"""

import numpy as np
import pytest
import scipy.sparse as sp

import ffr
import meshgen
import reference

ALU = dict(E=70e9, nu=0.33, rho=2700.0)

# id: (generator, generator kwargs, skfem intorder, material or None = default steel)
CASES = {
    "beam-tet4": (meshgen.beam, dict(kind="tet4", size=0.04), 2, None),
    "beam-tet10": (meshgen.beam, dict(kind="tet10", size=0.05), 4, ALU),
    "beam-hex8": (meshgen.beam, dict(kind="hex8", divisions=(12, 3, 2)), 3, ALU),
    "beam-hex20": (meshgen.beam, dict(kind="hex20", divisions=(8, 2, 2)), 5, None),
    "beam-hex27": (meshgen.beam, dict(kind="hex27", divisions=(6, 2, 2)), 5, ALU),
    "beam-wedge6": (meshgen.beam, dict(kind="wedge6", size=0.03, divisions=(12, 1, 1)), None, None),
    "skewed-hex8": (meshgen.skewed_hex, dict(kind="hex8", n=(6, 3, 3)), 3, ALU),
    "skewed-hex20": (meshgen.skewed_hex, dict(kind="hex20", n=(4, 2, 2)), 5, None),
    "skewed-hex27": (meshgen.skewed_hex, dict(kind="hex27", n=(3, 2, 2)), 5, None),
    "bracket-tet4": (meshgen.bracket, dict(kind="tet4", size=0.012), 2, ALU),
    "bracket-tet10": (meshgen.bracket, dict(kind="tet10", size=0.015), 4, None),
}

TOL = 1e-10


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request, meshes, ffr_bin):
    name = request.param
    gen, kw, intorder, mat = CASES[name]
    path = gen(meshes / f"skfem_{name}.msh", **kw)
    m = mat or ffr.STEEL
    opts = ffr.material_opts(**mat) if mat else []
    ours = ffr.assemble(ffr_bin, path, meshes / f"skfem_{name}_out", *opts)
    ref = reference.matrices(path, ours.tags, m["E"], m["nu"], m["rho"], intorder=intorder)
    return name, path, ours, ref


def _check(name, A, B, tags, what):
    err = ffr.rel_fro(A, B)
    assert err <= TOL, (f"{name}: {what} differs from scikit-fem: relative Frobenius error "
                        f"{err:.3e} > {TOL:g}; largest differences:\n{ffr.worst_entries(A, B, tags)}")


def test_stiffness(case):
    name, _, ours, ref = case
    assert ours.K.shape == ref.K.shape, f"{name}: K is {ours.K.shape}, scikit-fem {ref.K.shape}"
    _check(name, ours.K, ref.K, ours.tags, "K")


def test_mass(case):
    name, _, ours, ref = case
    _check(name, ours.M, ref.M, ours.tags, "M")


def test_scalar_mass(case):
    name, _, ours, ref = case
    n = len(ours.tags)
    assert ours.Ms.shape == (n, n)
    err = ffr.rel_fro(ours.Ms, ref.Ms)
    assert err <= TOL, f"{name}: Ms differs from scikit-fem by {err:.3e}"


def test_mass_is_scalar_mass_times_identity(case):
    name, _, ours, _ = case
    kron = sp.kron(ours.Ms, sp.identity(3), format="csr")
    err = ffr.rel_fro(ours.M, kron)
    # M = Ms ⊗ I3 by construction: only the last bit may differ
    assert err <= 1e-14, f"{name}: ‖M − Ms⊗I3‖/‖M‖ = {err:.3e}"


def test_stiffness_symmetric_and_rigid_modes(case):
    name, path, ours, _ = case
    coords, _ = meshgen.read_msh(path)
    X = np.array([coords[int(t)] for t in ours.tags])
    n = len(X)
    R = np.zeros((3 * n, 6))
    for c in range(3):
        R[c::3, c] = 1.0
    R[1::3, 3], R[2::3, 3] = -X[:, 2], X[:, 1]
    R[0::3, 4], R[2::3, 4] = X[:, 2], -X[:, 0]
    R[0::3, 5], R[1::3, 5] = -X[:, 1], X[:, 0]
    K = ours.K
    assert abs(K - K.T).max() <= 1e-14 * abs(K).max(), f"{name}: K not symmetric"
    scale = abs(K).max() * np.abs(X).max()
    assert np.abs(K @ R).max() <= 1e-10 * scale, f"{name}: rigid-body motions strain the body"


def test_bracket_mass_properties_match_skfem(meshes, ffr_bin):
    """info on the curved tet10 bracket: volume, centre of mass and inertia
    from skfem's M_s (isoparametric: x = Σ N_a x_a, so ∫ρ x_k x_l = x_kᵀ M_s x_l
    exactly, and the Jacobian determinant is polynomial, degree 3)."""
    path = meshgen.bracket(meshes / "skfem_bracket_props.msh", "tet10", size=0.015)
    ours = ffr.assemble(ffr_bin, path, meshes / "skfem_bracket_props_out")
    ref = reference.matrices(path, ours.tags, **{"E": 210e9, "nu": 0.3, "rho": 7850.0}, intorder=4)
    coords, _ = meshgen.read_msh(path)
    X = np.array([coords[int(t)] for t in ours.tags])
    Ms = ref.Ms
    one = np.ones(len(X))
    m = one @ Ms @ one
    c = (X.T @ (Ms @ one)) / m
    Y = X - c
    S = Y.T @ (Ms @ Y)
    J = np.trace(S) * np.eye(3) - S
    got = ffr.info(ffr_bin, path)
    assert got["volume"] == pytest.approx(ref.volume, rel=1e-10)
    assert got["mass"] == pytest.approx(m, rel=1e-10)
    np.testing.assert_allclose(got["center_of_mass"], c, rtol=0, atol=1e-10 * np.abs(X).max())
    np.testing.assert_allclose(np.array(got["inertia"]), J, rtol=0, atol=1e-10 * np.abs(J).max())

"""Eigenfrequencies of a clamped beam: ffr-reduce's K, M against CalculiX.

The beam (1 × 0.1 × 0.05 m, steel) is clamped on its 'fixed' face (x = 0);
the lowest 10 eigenvalues λ = ω² of K φ = λ M φ from our exported K, M
(scipy shift-invert Lanczos) are compared with a CalculiX *FREQUENCY step
on the same mesh (C3D6, C3D15, C3D10, C3D20, C3D8, C3D4; node orders
converted in calculix.py). CalculiX prints 7 significant digits, so two
identical discretisations agree to ≤ 5e-7 relative: tolerance 1e-6.

Integration in CalculiX (ccx 2.20 e_c3d.f / gauss.f, default scheme; the
mass matrix uses the same points as the stiffness):

=======  ===============================  ===============================
element  ccx rule                         exact on these meshes?
=======  ===============================  ===============================
C3D8     2×2×2 Gauss                      yes (rectangular boxes)
C3D20    3×3×3 Gauss                      yes (rectangular boxes)
C3D4     1 point                          K yes, M no (degree 2)
C3D10    4 points (degree 2)              K yes (straight tets), M no (degree 4)
C3D6     2 points: triangle centroid ×    no: M and the ∂/∂ζ part of K are
         2 Gauss in ζ                     quadratic on the triangle
C3D15    9 points: 3-point triangle rule  no: M is quartic on the triangle
         (degree 2) × 3 Gauss in ζ
=======  ===============================  ===============================

ffr-reduce integrates all of these exactly on right prisms, boxes and
straight tets. So:

* hex8, hex20: ours and ccx must agree directly to 1e-6;
* the others cannot agree directly (the C3D6 under-integration changes the
  beam's frequencies by up to ~20 %, C3D15 / C3D10 by ~1e-4). There the
  test first reproduces ccx's numbers with ccx's own rules in an independent
  assembler built on gmsh's shape functions (gmsh_fem.py), which must match
  ccx to 1e-6 — proving that node order, boundary conditions and material
  are the same and that the whole difference is quadrature — and then
  requires ours to equal ccx plus exactly that quadrature effect:
  |λ_ours − (λ_ccx + λ_exact − λ_ccx-rule)| ≤ 1e-6 λ_ccx, with λ_exact from
  the same gmsh-based assembler with an exact Gauss rule.
"""

import numpy as np
import pytest
import scipy.sparse.linalg as spla

import calculix
import ffr
import gmsh_fem
import meshgen

E, NU, RHO = 210e9, 0.3, 7850.0
MODES = 10
TOL = 1e-6  # ccx's 7 printed significant digits (≤ 5e-7) plus Lanczos rounding

if not calculix.available():
    if ffr.on_ci():
        raise RuntimeError("CalculiX (ccx) is required on CI; tools/test.sh installs calculix-ccx")
    pytest.skip("CalculiX (ccx) is not installed (apt-get install calculix-ccx)", allow_module_level=True)

# kind: (mesh kwargs, is ccx's default integration exact on this mesh?)
CASES = {
    "wedge6": (dict(size=0.025, divisions=(40, 1, 1)), False),
    "wedge15": (dict(size=0.05, divisions=(20, 1, 1)), False),
    "tet10": (dict(size=0.05), False),
    "hex20": (dict(divisions=(10, 2, 2)), True),
    "hex8": (dict(divisions=(40, 4, 2)), True),
    "tet4": (dict(size=0.03), False),
}


def _lowest(K, M, free, k=MODES):
    dofs = np.sort(np.concatenate([3 * free + c for c in range(3)]))
    Kf = K[dofs][:, dofs].tocsc()
    Mf = M[dofs][:, dofs].tocsc()
    w = spla.eigsh(Kf, k=k, M=Mf, sigma=0.0, which="LM", tol=1e-14, return_eigenvectors=False)
    return np.sort(w)


@pytest.fixture(scope="module", params=sorted(CASES))
def beam(request, meshes, ffr_bin):
    kind = request.param
    kw, exact = CASES[kind]
    work = meshes / f"ccx_{kind}"
    work.mkdir()
    path = meshgen.beam(work / "beam.msh", kind, **kw)
    coords, elements = meshgen.read_msh(path)
    fixed = meshgen.group_nodes(path, "fixed")
    ours = ffr.assemble(ffr_bin, path, work / "out")
    free = np.array([i for i, t in enumerate(ours.tags) if int(t) not in fixed])
    lam_ours = _lowest(ours.K, ours.M, free)
    calculix.write_inp(work / "job.inp", coords, elements, fixed, E, NU, RHO, MODES)
    lam_ccx = calculix.run(work, "job")
    assert len(lam_ccx) == MODES, f"ccx returned {len(lam_ccx)} eigenvalues"
    return kind, exact, path, ours, free, lam_ours, lam_ccx


def _rel(a, b):
    return np.abs(a - b) / np.abs(b)


def test_frequencies_against_calculix(beam):
    kind, exact, path, ours, free, lam_ours, lam_ccx = beam
    if exact:
        err = _rel(lam_ours, lam_ccx)
        assert err.max() <= TOL, (
            f"{kind}: eigenvalues differ from CalculiX by up to {err.max():.2e}\n"
            f"ours {lam_ours}\nccx  {lam_ccx}")
        return
    # reproduce ccx's reduced integration, and integrate exactly, with gmsh's shape functions
    Kc, Mc = gmsh_fem.matrices(path, ours.tags, E, NU, RHO, rule=gmsh_fem.CCX_RULES[kind])
    Kx, Mx = gmsh_fem.matrices(path, ours.tags, E, NU, RHO, rule=gmsh_fem.gmsh_rule(kind, 6))
    lam_c = _lowest(Kc, Mc, free)
    lam_x = _lowest(Kx, Mx, free)
    repro = _rel(lam_c, lam_ccx)
    assert repro.max() <= TOL, (
        f"{kind}: ccx's own quadrature does not reproduce ccx ({repro.max():.2e}): "
        f"the ccx model (node order, BCs, material) differs from the mesh")
    corrected = np.abs(lam_ours - (lam_ccx + lam_x - lam_c)) / lam_ccx
    assert corrected.max() <= TOL, (
        f"{kind}: ours differs from CalculiX by more than its quadrature explains: "
        f"{corrected.max():.2e}\nours {lam_ours}\nccx  {lam_ccx}\n"
        f"quadrature effect (exact − ccx rule) / λ: {(lam_x - lam_c) / lam_ccx}")


def test_exact_integration_reference(beam):
    """Ours against the gmsh-based assembler with an exact rule: identical
    discretisation, so only eigensolver rounding remains (1e-9)."""
    kind, _, path, ours, free, lam_ours, _ = beam
    Kx, Mx = gmsh_fem.matrices(path, ours.tags, E, NU, RHO, rule=gmsh_fem.gmsh_rule(kind, 6))
    assert ffr.rel_fro(ours.K, Kx) <= 1e-10, f"{kind}: K differs from the gmsh-basis reference"
    assert ffr.rel_fro(ours.M, Mx) <= 1e-10, f"{kind}: M differs from the gmsh-basis reference"
    err = _rel(lam_ours, _lowest(Kx, Mx, free))
    assert err.max() <= 1e-9, f"{kind}: eigenvalues differ from the reference by {err.max():.2e}"

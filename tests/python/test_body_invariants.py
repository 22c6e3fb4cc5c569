"""Body files read with the safetensors package; every invariant recomputed
from scikit-fem's scalar mass matrix and the stored full modes.

Bodies come from the main command (`ffr-reduce MESH -o OUT`: a free body in
mean axes, a clamped body) and, for frames it cannot produce (the mesh frame
and an arbitrary rotated frame, which check the frame transformation of the
invariants), from examples/write_body.

* Same mesh, same element, exact quadrature on both sides (straight-sided
  tets, rectangular hexes), so M_s agrees to rounding and every invariant of
  DESIGN.md's table must match to 1e-10 (relative to its natural scale).
* The stored body-frame positions are A (x − o) of the mesh nodes (read
  through gmsh), and the modes are M-orthonormal: Φᵀ M Φ = I.
* Mass, centre of mass and inertia tensor of a box (mean axes from the main
  command and a rotated COM frame) equal the analytic values to 1e-12.
* K_ff = Φᵀ K Φ with scikit-fem's K (1e-10), and
  D_ff follows the stored damping specification.
"""

import numpy as np
import pytest
import scipy.sparse as sp

import meshgen
from test_body_helpers import Body, reduce_body, reference_ms, rel_err, write_body

STEEL = dict(E=210e9, nu=0.3, rho=7850.0)
ALU = dict(E=70e9, nu=0.33, rho=2700.0)

# id: (generator, kwargs, skfem intorder, frame, material, options). Frame "free" / "clamped" / "three-point":
# the main command (options, and the [damping] table as "damping=..."); else write_body --frame.
CASES = {
    "beam-tet10-free": (meshgen.beam, dict(kind="tet10", size=0.05), 4, "free", STEEL,
                        ["damping=ratio = 0.02", "--interface", "tip=rbe2"]),
    "beam-hex8-rotated": (meshgen.beam, dict(kind="hex8", divisions=(10, 2, 2)), 3, "rotated", ALU,
                          ["--rayleigh", "1.5,2e-5", "--interface", "fixed", "--interface", "tip"]),
    "beam-hex20-clamped": (meshgen.beam, dict(kind="hex20", divisions=(6, 2, 1)), 5, "clamped", STEEL,
                           ["--interface", "fixed=rbe2", "--interface", "tip=rbe3", "--reference", "clamped:fixed"]),
    "bracket-tet10-three-point": (meshgen.bracket, dict(kind="tet10", size=0.015), 4, "three-point", ALU,
                                 ["damping=rayleigh = [0.5, 1e-6]", "-n", "6", "--interface", "hole=rbe2",
                                  "--interface", "bolt=rbe3", "--interface", "mount=rbe3",
                                  "--reference", "three-point:hole,bolt,mount"]),
    "beam-tet4-rotated": (meshgen.beam, dict(kind="tet4", size=0.04), 2, "rotated", STEEL, ["--modes", "8"]),
}


def _material_opt(mat, main=False):
    return ["--material", ("default=" if main else "") + f"{mat['E']!r},{mat['nu']!r},{mat['rho']!r}"]


def _main_command(frame) -> bool:
    return frame in ("free", "clamped", "three-point")


def _make_body(mesh, out, frame, mat, opts):
    if not _main_command(frame):
        return write_body(mesh, out, "--frame", frame, *_material_opt(mat), *opts)
    damping = [o.split("=", 1)[1] for o in opts if o.startswith("damping=")]
    rest = [o for o in opts if not o.startswith("damping=")]
    return reduce_body(mesh, out, *_material_opt(mat, main=True), *rest, damping=damping[0] if damping else None)


@pytest.fixture(scope="module", params=sorted(CASES))
def case(request, meshes):
    name = request.param
    gen, kw, intorder, frame, mat, opts = CASES[name]
    mesh = gen(meshes / f"body_{name}.msh", **kw)
    out = _make_body(mesh, meshes / f"body_{name}.ffrb", frame, mat, opts)
    body = Body(out)
    Ms, K = reference_ms(mesh, body, intorder=intorder, **mat)
    return name, mesh, body, Ms, K


def test_header(case):
    name, mesh, body, _, _ = case
    assert body.metadata["format"] == "ffrb" and body.metadata["format_version"] == "3"
    d = body.doc
    assert d["format"] == "ffrb" and d["format_version"] == 3
    assert d["units"] == {"length": "m", "mass": "kg", "time": "s", "angle": "rad", "frequency": "Hz"}
    assert d["mesh"]["name"] == mesh.name
    import hashlib
    assert d["mesh"]["sha256"] == hashlib.sha256(mesh.read_bytes()).hexdigest()
    assert len(d["modes"]) == body.m == body["invariants/K_ff"].shape[0]
    freqs = [mo["frequency_hz"] for mo in d["modes"]]
    assert all(mo["kind"] == "elastic" for mo in d["modes"])
    assert freqs == sorted(freqs) and freqs[0] > 0
    k, mm = np.diag(body["invariants/K_ff"]), np.diag(body["invariants/m_ff"])
    np.testing.assert_allclose(freqs, np.sqrt(k / mm) / (2 * np.pi), rtol=1e-9)


def test_positions_are_the_mesh_in_the_body_frame(case):
    _, mesh, body, _, _ = case
    coords, _ = meshgen.read_msh(mesh)
    x_mesh = np.array([coords[int(t)] for t in body.tags])
    A, o = body.axes, body.origin
    np.testing.assert_allclose(A @ A.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(body.x, (x_mesh - o) @ A.T, rtol=0, atol=1e-13 * np.abs(x_mesh).max())


def test_every_invariant_from_skfem_mass(case):
    name, _, body, Ms, _ = case
    Ms = sp.csr_matrix(Ms)
    n, m = len(body.tags), body.m
    one = np.ones(n)
    X = body.x
    P = [body.phi_k(k) for k in range(3)]
    mass = one @ Ms @ one
    Lc2 = np.trace(X.T @ Ms @ X) / mass  # squared radius of gyration about the origin

    def check(got, want, scale, what):
        err = rel_err(got, want, scale)
        assert err <= 1e-10, f"{name}: {what} differs from the scikit-fem recomputation by {err:.2e} (relative)"

    check(body["invariants/mass"], mass, mass, "m")
    check(body["invariants/first_moment"], X.T @ Ms @ one, mass * np.sqrt(Lc2), "s̄")
    check(body["invariants/second_moment"], X.T @ Ms @ X, mass * Lc2, "I_kl")
    S_bar = np.array([one @ Ms @ P[k] for k in range(3)])
    check(body["invariants/S_bar"], S_bar, np.sqrt(mass), "S̄")
    I_kl = np.array([[X[:, k] @ Ms @ P[l] for l in range(3)] for k in range(3)])
    check(body["invariants/I_kl"], I_kl, np.sqrt(mass * Lc2), "Ī_kl")
    S_kl = np.array([[P[k].T @ Ms @ P[l] for l in range(3)] for k in range(3)])
    check(body["invariants/S_kl"], S_kl, 1.0, "S̄_kl")
    m_ff = sum(S_kl[k, k] for k in range(3))
    check(body["invariants/m_ff"], m_ff, 1.0, "m_ff")
    np.testing.assert_allclose(body["invariants/m_ff"], np.eye(m), atol=1e-9, err_msg="M-orthonormal modes")
    # exact symmetries of the stored tensors
    assert np.array_equal(body["invariants/S_kl"], body["invariants/S_kl"].transpose(1, 0, 3, 2))
    assert np.array_equal(body["invariants/second_moment"], body["invariants/second_moment"].T)


def test_stiffness_and_damping(case):
    name, _, body, _, K = case
    A = body.axes
    n, m = len(body.tags), body.m
    # modes in mesh axes: u_mesh = Aᵀ ū per node
    phi_mesh = np.einsum("ck,ncm->nkm", A, body["modes/full"]).reshape(3 * n, m)
    Kff = phi_mesh.T @ (sp.csr_matrix(K) @ phi_mesh)
    kscale = np.abs(np.diag(body["invariants/K_ff"])).max()
    assert rel_err(body["invariants/K_ff"], Kff, kscale) < 1e-10, f"{name}: K_ff ≠ ΦᵀKΦ"
    d = body.doc["damping"]
    D = body["invariants/D_ff"]
    Mff, Kst = body["invariants/m_ff"], body["invariants/K_ff"]
    if d["kind"] == "none":
        assert not D.any()
    elif d["kind"] == "rayleigh":
        np.testing.assert_allclose(D, d["alpha"] * Mff + d["beta"] * Kst, rtol=1e-14, atol=1e-14 * np.abs(D).max())
    elif d["kind"] == "uniform":
        w = np.sqrt(np.diag(Kst))
        np.testing.assert_allclose(np.diag(D), 2 * d["ratio"] * w * np.sqrt(np.diag(Mff)), rtol=1e-10)


# Centres of the beam's end faces (mesh frame): the masters of the main command's interfaces.
FACE_CENTRES = {"fixed": [0.0, 0.05, 0.025], "tip": [1.0, 0.05, 0.025]}


def test_interfaces_are_rigid_fits_of_the_groups(case, meshes):
    name, mesh, body, _, _ = case
    main = _main_command(CASES[name][3])
    for spec in body.doc["interfaces"]:
        iname = spec["name"]
        pos, tr, rot = body.interface(iname)
        assert tr.shape == (3, body.m) and rot.shape == (3, body.m)
        group = meshgen.group_nodes(mesh, iname)
        idx = np.array([i for i, t in enumerate(body.tags) if int(t) in group])
        u = body["modes/full"][idx]  # (k, 3, m)
        if not main:
            np.testing.assert_allclose(pos, body.x[idx].mean(axis=0), atol=1e-13)
            # the fitted rigid motion t + θ × r reproduces the mean displacement
            np.testing.assert_allclose(tr, u.mean(axis=0), atol=1e-12 * np.abs(u).max())
            continue
        if iname in FACE_CENTRES:
            # master at the face centre (area-weighted centroid), in the body frame
            np.testing.assert_allclose(pos, body.axes @ (np.asarray(FACE_CENTRES[iname]) - body.origin),
                                       atol=1e-12)
        scale = max(np.abs(u).max(), 1e-300)
        if spec["coupling"] == "rbe2":
            # a rigid group: every node moves with the master, u = t + θ × (x − p)
            r = body.x[idx] - pos
            rigid = tr[None, :, :] + np.cross(np.broadcast_to(rot.T[None], (len(idx), body.m, 3)),
                                              r[:, None, :]).transpose(0, 2, 1)
            np.testing.assert_allclose(u, rigid, rtol=0, atol=1e-10 * scale, err_msg=iname)
        else:
            # rbe3: the master translation is a weighted mean of the group's displacements
            assert np.all(tr <= u.max(axis=0) + 1e-12 * scale) and np.all(tr >= u.min(axis=0) - 1e-12 * scale)
            assert np.abs(tr).max() > 1e-6 * scale, f"{iname}: the rbe3 master does not move"


def test_three_point_frame(meshes):
    """Three-point reference A, B, C: origin at A's master, x̄ towards B, C in the x̄ȳ plane."""
    name = "bracket-tet10-three-point"
    gen, kw, _, frame, mat, opts = CASES[name]
    body = Body(meshes / f"body_{name}.ffrb") if (meshes / f"body_{name}.ffrb").exists() else \
        Body(_make_body(gen(meshes / f"body_{name}.msh", **kw), meshes / f"body_{name}.ffrb", frame, mat, opts))
    a, b, c = (body.interface(n)[0] for n in ("hole", "bolt", "mount"))
    np.testing.assert_allclose(a, 0, atol=1e-15)
    assert b[0] > 0 and abs(b[1]) < 1e-15 and abs(b[2]) < 1e-15
    assert c[1] > 0 and abs(c[2]) < 1e-15
    # the hole's master: on the hole's axis (y = 0.03, z = 0.045) in the mesh frame
    np.testing.assert_allclose(body.origin[1:], [0.03, 0.045], atol=1e-5)


BOX_ORIGIN = (0.1, -0.2, 0.3)
BOX_DIMS = (0.3, 0.2, 0.1)
BOX_RHO = 7850.0


@pytest.mark.parametrize("kind,kw", [("hex8", dict(divisions=(6, 4, 2))), ("tet10", dict(size=0.06)),
                                     ("tet4", dict(size=0.05))])
@pytest.mark.parametrize("frame", ["free", "rotated"])
def test_box_mass_properties_are_analytic(kind, kw, frame, meshes):
    mesh = meshgen.block(meshes / f"body_box_{kind}.msh", kind, dims=BOX_DIMS, origin=BOX_ORIGIN,
                         groups=("box", None, None), **kw)
    out = meshes / f"body_box_{kind}_{frame}.ffrb"
    if frame == "free":
        body = Body(reduce_body(mesh, out, "-n", "3", full_modes=False))
    else:
        body = Body(write_body(mesh, out, "--frame", frame, "--modes", "3", "--no-full-modes"))
    assert "modes/full" not in body.tensors
    a, b, c = BOX_DIMS
    m = BOX_RHO * a * b * c
    J = m / 12 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    com_mesh = np.asarray(BOX_ORIGIN) + np.asarray(BOX_DIMS) / 2
    A, o = body.axes, body.origin
    com_body = A @ (com_mesh - o)
    J_body = A @ J @ A.T
    mass = float(body["invariants/mass"])
    assert mass == pytest.approx(m, rel=1e-12)
    c_got = body["invariants/first_moment"] / mass
    np.testing.assert_allclose(c_got, com_body, rtol=0, atol=1e-12 * np.abs(com_mesh).max())
    I = body["invariants/second_moment"] - mass * np.outer(c_got, c_got)
    J_got = np.trace(I) * np.eye(3) - I
    np.testing.assert_allclose(J_got, J_body, rtol=0, atol=1e-12 * np.abs(J).max())

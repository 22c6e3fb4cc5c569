"""The references of the stiffening tests, against analytic solutions (no
ffr-reduce involved): scikit-fem statics and geometric stiffness
(stiffening_reference.py), the Hermite beam (beam_reference.py) and the
matrix-pencil fitter (frequency_fit.py)."""

import math

import numpy as np
import pytest

import beam_reference as br
import frequency_fit as ff
import meshgen
import stiffening_reference as sr

E, RHO = 70e9, 2700.0
L, W, H = 1.0, 0.1, 0.1


@pytest.fixture(scope="module")
def bar(meshes):
    """A 1 × 0.1 × 0.1 box, hex20, 10 × 2 × 2 (straight: trilinear maps)."""
    path = meshgen.block(meshes / "sref_bar.msh", "hex20", dims=(L, W, H), origin=(0, -W / 2, -H / 2),
                         divisions=(10, 2, 2))
    coords, elements = meshgen.read_msh(path)
    tags = np.unique(elements[0][1])
    return path, tags


def _model(bar, nu):
    path, tags = bar
    return sr.model(path, tags, E, nu, RHO, intorder=5)


def _face(m, x):
    return np.flatnonzero(np.abs(m.X[:, 0] - x) < 1e-9)


def test_bar_in_tension_uniform_stress_and_elongation(bar):
    """ν = 0, equal and opposite axial forces F on rigid end ties of a free
    bar: σ_xx = F/A at every quadrature point, every other component 0,
    elongation F L/(E A); the inertia relief leaves the balanced load alone."""
    m = _model(bar, 0.0)
    F = 1.0
    ties = {"a": sr.Tie(_face(m, 0.0), np.zeros(3), np.eye(3)), "b": sr.Tie(_face(m, L), np.array([L, 0, 0]), np.eye(3))}
    T, free = sr.transformation(m.X, [], list(ties.values()))
    g = sr.master_load(T.shape[1], 1, 2, 0) * F - sr.master_load(T.shape[1], 0, 2, 0) * F
    Rz = sr.rigid_in_z(m.X, free, list(ties.values()))
    u = sr.solve_free(m.ref.K, m.ref.M, T, g, Rz)
    s = sr.stress_at_quadrature(m, u)
    A = W * H
    np.testing.assert_allclose(s[0, 0], F / A, rtol=1e-9)
    others = np.abs(s).max(axis=(2, 3))
    others[0, 0] = 0
    assert others.max() < 1e-9 * F / A, others
    ux = u[0::3]
    assert (ux[_face(m, L)].mean() - ux[_face(m, 0.0)].mean()) == pytest.approx(F * L / (E * A), rel=1e-9)
    # G of uniform σ: xᵀ G x = ∫ σ_xx dV = F L (x the nodal x coordinates)
    G = sr.geometric_stiffness(m, s)
    assert m.X[:, 0] @ G @ m.X[:, 0] == pytest.approx(F * L, rel=1e-9)
    assert abs(G - G.T).max() < 1e-12 * abs(G).max()


def test_bar_under_its_own_acceleration(bar):
    """ν = 0, clamped at x = 0, unit acceleration along x (body force −ρ):
    σ_xx = −ρ (L − x) exactly (quadratic u, in the hex20 space)."""
    m = _model(bar, 0.0)
    u = sr.unit_displacement(m, "acceleration_x", np.eye(3), np.zeros(3), fixed=_face(m, 0.0))
    s = sr.stress_at_quadrature(m, u)
    xq = m.ref.vbasis.mapping.F(m.ref.vbasis.X)[0]  # (ne, nq) x of the quadrature points
    np.testing.assert_allclose(s[0, 0], -RHO * (L - xq), rtol=0, atol=1e-9 * RHO * L)


def test_cantilever_tip_load(meshes):
    """A 1 × 0.05 × 0.05 cantilever (hex20, 20 × 2 × 2, ν = 0 so that the
    clamp does not restrain a Poisson contraction), unit force along z at an
    RBE2 tip master: the tip deflection is Timoshenko's
    P L³/(3EI) + P L/(κ G A) within 5e-4, and the stress carries no axial
    force (virial: ∫σ_xx dV = xᵀ G x = 0)."""
    h = 0.05
    path = meshgen.block(meshes / "sref_cantilever.msh", "hex20", dims=(L, h, h), origin=(0, -h / 2, -h / 2),
                         divisions=(20, 2, 2))
    _, elements = meshgen.read_msh(path)
    m = sr.model(path, np.unique(elements[0][1]), E, 0.0, RHO, intorder=5)
    tie = sr.Tie(_face(m, L), np.array([L, 0, 0]), np.eye(3))
    u = sr.unit_displacement(m, "interfaces/tip/force_z", np.eye(3), np.zeros(3), fixed=_face(m, 0.0),
                             ties={"tip": tie})
    I = h**4 / 12
    expect = L**3 / (3 * E * I) + L / (5 / 6 * (E / 2) * h * h)
    tip = u[2::3][_face(m, L)]
    assert tip.mean() == pytest.approx(expect, rel=5e-4)
    Gm = sr.geometric_stiffness(m, sr.stress_at_quadrature(m, u))
    x, z = m.X[:, 0], m.X[:, 2]
    # ∫σ_xz dV = the tip force times L (z-force, lever along x): Σ f_z x
    assert z @ Gm @ x == pytest.approx(L, rel=1e-9)
    assert abs(x @ Gm @ x) < 1e-9 * L


def test_virial_identity_of_a_free_body_under_inertia_relief(bar):
    """Free body, a unit moment about y at the tip tie, inertia relief: the
    nodal forces f̃ = K u balance, and for the linear fields x_k, x_l
    x_kᵀ G x_l = ∫ σ_kl dV = Σ_a f̃_a,k x_a,l (exact for the discrete
    solution, isoparametric elements)."""
    m = _model(bar, 0.3)
    tie = sr.Tie(_face(m, L), np.array([L, 0, 0]), np.eye(3))
    u = sr.unit_displacement(m, "interfaces/tip/moment_y", np.eye(3), np.zeros(3), ties={"tip": tie}, free=True)
    f = (m.ref.K @ u).reshape(-1, 3)
    R = sr.rigid_modes(m.X)
    # the relieved load is balanced (but not zero): Rᵀ f = 0
    assert np.abs(R.T @ f.ravel()).max() < 1e-9 * np.abs(f).max()
    G = sr.geometric_stiffness(m, sr.stress_at_quadrature(m, u))
    virial = f.T @ m.X
    got = np.array([[m.X[:, k] @ G @ m.X[:, l] for l in range(3)] for k in range(3)])
    np.testing.assert_allclose(got, virial, rtol=0, atol=1e-9 * np.abs(virial).max())
    assert np.abs(virial).max() > 0.1  # the moment loads the body (σ_xx z ~ 1 N m)


def test_hermite_beam_reproduces_the_rotating_beam_table():
    """The converged Hermite beam gives the issue's table (Wright et al. 1982
    for flap; chord with the in-plane −Ω² term) to its 4 decimals, and
    ω̄² = ω̄_flap² − Ω̄² for chord."""
    table = {0: (3.5160, 22.0345, 3.5160, 22.0345), 1: (3.6817, 22.1810, 3.5432, 22.1585),
             2: (4.1373, 22.6149, 3.6218, 22.5263), 3: (4.7973, 23.3203, 3.7435, 23.1265),
             5: (6.4495, 25.4461, 4.0739, 24.9500)}
    for ob, row in table.items():
        f = br.rotating_frequencies(ob, "flap")
        c = br.rotating_frequencies(ob, "chord")
        np.testing.assert_allclose(np.r_[f, c], row, rtol=0, atol=1.5e-4)
        np.testing.assert_allclose(c**2, f**2 - ob**2, rtol=1e-7)


def test_hermite_pinned_beam_under_axial_load():
    """ω_n² = ω_n0² (1 + P / P_cr,n) exactly for the pinned–pinned
    Euler–Bernoulli beam, ω_n0 = (nπ/L)² sqrt(EI/ρA)."""
    Lb, EI, rhoA = 2.0, 3.0, 0.7
    for P in (-0.5, 0.0, 0.5):
        Pcr = math.pi**2 * EI / Lb**2
        w = br.pinned_frequencies(P * Pcr, Lb, EI, rhoA)
        n = np.arange(1, 3)
        w0 = (n * math.pi / Lb) ** 2 * math.sqrt(EI / rhoA)
        np.testing.assert_allclose(w**2, w0**2 * (1 + P * Pcr / (n**2 * Pcr)), rtol=1e-6)


def test_spin_up_profile():
    t = np.linspace(0, 20, 2001)
    w, dw = br.spin_up_omega(t, 6.0, 15.0)
    th = br.spin_up_angle(t, 6.0, 15.0)
    assert w[0] == 0 and w[-1] == 6.0 and abs(w[1500] - 6.0) < 1e-12
    np.testing.assert_allclose(np.gradient(th, t)[1:-1], w[1:-1], atol=1e-3)
    np.testing.assert_allclose(np.gradient(w, t)[1:-1], dw[1:-1], atol=1e-3)


def test_matrix_pencil_on_a_sum_of_sinusoids():
    """Three sinusoids, one damped, a constant offset, two channels, less
    than two periods of the slowest: frequencies to 1e-9."""
    dt = 1e-3
    t = np.arange(1200) * dt
    w = np.array([7.3, 31.0, 95.5])
    y1 = 0.3 + np.cos(w[0] * t + 0.2) + 0.01 * np.exp(-2 * t) * np.sin(w[1] * t) + 1e-3 * np.cos(w[2] * t)
    y2 = -0.1 + 0.5 * np.sin(w[0] * t) + 0.2 * np.cos(w[2] * t + 1.0)
    got = ff.frequencies([y1, y2], dt, count=3, order=7)
    np.testing.assert_allclose(got, w, rtol=1e-9)
    # the order found from the singular values: 3 pairs and the constant
    assert len(ff.poles([y1, y2], dt)) == 4
    np.testing.assert_allclose(ff.frequencies([y1, y2], dt, count=3), w, rtol=1e-9)
    decays = {round(p.omega, 6): p.decay for p in ff.poles([y1, y2], dt, order=7)}
    assert decays[31.0] == pytest.approx(-2.0, rel=1e-7)
    assert ff.trapezoidal_period_error(1.0, 0.01) == pytest.approx(0.01**2 / 12, rel=1e-3)

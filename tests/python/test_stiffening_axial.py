"""A pinned–pinned column under an axial load: the bending frequencies
measured from ffr-sim's motion follow ω_n² = ω_n0² (1 + P/P_cr,n),
P_cr,n = n²π²EI/L² (issue 24, validation 4).

Body: a steel beam L = 1 m, section 0.04 m (y) × 0.02 m (z), hex20
40 × 2 × 2 (two layers in z so that a node sits at z = 0 on the x = 0
face). Three-point reference: A = the RBE3 interface `fixed` (x = 0 face),
B = the RBE3 interface `tip` (x = L face), C = the physical point `c` at
(0, 0.02, 0), which fixes the twist; the body frame has its origin at A and
the mesh axes. Supports: A x̄ȳz̄, B ȳz̄, C z̄ — pinned at both ends, B free
to slide along the axis. 6 modes, full modes stored.

Scenario: the body frame fixed to the ground through a body-point marker
at A (the frame origin: a fixed joint at the interface marker would clamp
A's rotation); an axial force P x̄ at B's master (tension P > 0); a small
initial perturbation of the z̄ bending modes; ρ∞ = 1. The modal
equations are linear with constant coefficients and the stiffening load is
the applied force alone (the fixed joint holds the frame, not an
interface), so the matrix-pencil fit gives the frequencies up to the
integrator's period error (≤ 2e-4, checked).

Reference: ω_n² = ω_n0² (1 + P/P_cr,n) for n = 1, 2 of the bending about
ȳ (motion along z̄, I = b h³/12), P = ±0.5 P_cr,1, within 0.5 % (in ω²),
with ω_n0 measured at P = 0. Corrections that this Euler–Bernoulli formula
leaves out are below 0.1 %: shear lowers P_cr,2 by P_cr,2/(κGA) = 0.26 %,
which moves ω_2² by 0.125 × 0.26 % = 0.03 %; ω_10 is within 0.3 % of
Euler–Bernoulli's (asserted: 1 %).
"""

import math

import numpy as np
import pytest

import gmsh

import frequency_fit as ff
import meshgen
import stiffening_sim as ss
from test_body_helpers import Body, reduce_body

E, NU, RHO = 210e9, 0.3, 7850.0
L, B, H = 1.0, 0.04, 0.02
I = B * H**3 / 12
P_CR = math.pi**2 * E * I / L**2
STEP, END, INTERVAL = 2.5e-5, 0.08, 1e-4

SCENARIO = """
[simulation]
end_time = {end}
step = {step}
rho_inf = 1.0
newton_tolerance = 1e-12

[[body]]
name = "column"
file = "{body}"
modal_coordinates = {q0}
stiffening = true

[[joint]]
name = "ground"
type = "fixed"
a = {{ body = "column", point = [0, 0, 0] }}

[[force]]
type = "point"
at = {{ body = "column", interface = "tip" }}
force = [{P!r}, 0, 0]

[output]
file = "out.csv"
interval = {interval}
sensors = [{{ type = "modal_coordinates", body = "column" }}, {{ type = "constraint_violation" }}]
"""


def column_mesh(path, nx=40, ny=2, nz=2):
    """The hex20 column: two transfinite rectangles z ∈ [−H/2, 0], [0, H/2]
    extruded along x; groups 'column', 'fixed', 'tip' and the point 'c'
    at (0, B/2, 0)."""
    geo = gmsh.model.geo
    with meshgen.session("column"):
        y0, y1, z0, z1 = -B / 2, B / 2, -H / 2, H / 2
        p = [geo.addPoint(0, y, z) for y, z in ((y0, z0), (y1, z0), (y1, 0), (y0, 0), (y1, z1), (y0, z1))]
        ln = [geo.addLine(p[a], p[b]) for a, b in ((0, 1), (1, 2), (2, 3), (3, 0), (2, 4), (4, 5), (5, 3))]
        s1 = geo.addPlaneSurface([geo.addCurveLoop([ln[0], ln[1], ln[2], ln[3]])])
        s2 = geo.addPlaneSurface([geo.addCurveLoop([-ln[2], ln[4], ln[5], ln[6]])])
        for k, c in enumerate(ln):
            geo.mesh.setTransfiniteCurve(c, (ny if k in (0, 2, 5) else nz // 2) + 1)
        for s in (s1, s2):
            geo.mesh.setTransfiniteSurface(s)
            geo.mesh.setRecombine(2, s)
        out = geo.extrude([(2, s1), (2, s2)], L, 0, 0, numElements=[nx], recombine=True)
        geo.synchronize()
        vols = [t for d, t in out if d == 3]
        tops = [out[i - 1][1] for i, (d, _) in enumerate(out) if d == 3]
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, vols), "column")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, [s1, s2]), "fixed")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, tops), "tip")
        gmsh.model.setPhysicalName(0, gmsh.model.addPhysicalGroup(0, [p[2]]), "c")
        return meshgen._finish(path, "hex20")


@pytest.fixture(scope="module")
def column(meshes, ffr_bin):
    mesh = column_mesh(meshes / "axial_column.msh")
    path = reduce_body(mesh, meshes / "axial_column.ffrb", "--material", f"default={E!r},{NU!r},{RHO!r}",
                       "--interface", "fixed=rbe3", "--interface", "tip=rbe3",
                       "--reference", "three-point:fixed,tip,c", "--method", "modal", "-n", "6")
    b = Body(path)
    np.testing.assert_allclose(b.origin, [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(b.axes, np.eye(3), atol=1e-12)
    return path, ss.mode_directions(b)


_CACHE: dict = {}


def measure(sim_bin, column, tmp_path_factory, load):
    """ω [rad/s] of the two lowest z̄ bending modes under P = load · P_cr,1."""
    if load in _CACHE:
        return _CACHE[load]
    path, dirs = column
    modes = [k for k, d in enumerate(dirs) if d == "z"]
    assert len(modes) >= 2, dirs
    q0 = [0.0] * len(dirs)
    q0[modes[0]], q0[modes[1]] = 1e-5, 5e-6
    work = tmp_path_factory.mktemp(f"axial_{load}")
    cols, _ = ss.run(sim_bin, work / "s.toml", SCENARIO.format(
        end=END, step=STEP, body=path, q0=q0, P=float(load * P_CR), interval=INTERVAL), stiffened={"column": True})
    viol = [k for k in cols if k.endswith(".violation")]
    assert max(np.abs(cols[k]).max() for k in viol) < 1e-10
    w = ff.frequencies(ss.modal(cols, "column", modes), INTERVAL, count=2, min_amplitude=1e-4)
    assert ff.trapezoidal_period_error(w[-1], STEP) < 2e-4
    _CACHE[load] = w
    return w


def test_unloaded_frequencies(sim_bin, column, tmp_path_factory):
    """P = 0: ω_n0 = (nπ/L)² sqrt(EI/ρA) within 1 % (n = 1, 2)."""
    w0 = measure(sim_bin, column, tmp_path_factory, 0.0)
    n = np.arange(1, 3)
    np.testing.assert_allclose(w0, (n * math.pi / L) ** 2 * math.sqrt(E * I / (RHO * B * H)), rtol=1e-2)


@pytest.mark.parametrize("load", [0.5, -0.5], ids=["tension", "compression"])
def test_axial_load_shifts_the_bending_frequencies(sim_bin, column, tmp_path_factory, load):
    w0 = measure(sim_bin, column, tmp_path_factory, 0.0)
    w = measure(sim_bin, column, tmp_path_factory, load)
    n = np.arange(1, 3)
    expect = w0**2 * (1 + load / n**2)
    err = w**2 / expect - 1
    assert np.all(np.abs(err) < 5e-3), (f"P = {load} P_cr,1: ω² = {w**2}, ω0² (1 + P/P_cr,n) = {expect}, "
                                         f"relative error {err}")

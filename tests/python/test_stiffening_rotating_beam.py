"""A rotating cantilever: the frequencies measured from ffr-sim's motion
rise with the speed as beam theory says (issue 24, validation 2).

Body: a steel beam L = 1 m, section 0.04 m (ȳ, in the plane of rotation:
chordwise) × 0.02 m (z̄, along the rotation axis: flapwise), hex20
40 × 4 × 2, clamped at the RBE2 interface `hub` on its x = 0 face, whose
centre is on the rotation axis (hub radius 0); 8 clamped modes (flap 1–4,
chord 1–3, torsion 1), full modes stored.

Scenario: a revolute joint at `hub` about z with a rotation driver
`angle = Ω t` and the matching initial angular velocity; a small initial
perturbation of the modal coordinates of one direction; ρ∞ = 1 (no
numerical damping). With the frame's motion prescribed the equations of
the modal coordinates are linear with constant coefficients, so their
histories are exact sums of sinusoids: the matrix-pencil fit
(frequency_fit.py) gives the frequencies to rounding, up to the
integrator's period error (ω h)²/12 (trapezoidal rule), kept below 2e-4
by the step (checked below).

Reference: ω / sqrt(EI/(ρAL⁴)) of the issue's table (Euler–Bernoulli,
flapwise from Wright et al. 1982, chordwise with the in-plane −Ω² term;
reproduced by beam_reference.py in test_stiffening_reference.py), with
Ω̄ = Ω / sqrt(EI/(ρAL⁴)) of each direction's own I. Asserted: the ratio
ω(Ω)/ω(0) of flap 1, flap 2, chord 1, chord 2 within 0.5 %.

Mesh and basis, converged offline with the scikit-fem model of
stiffening_reference.py (the stiffened, Coriolis-coupled reduced
eigenproblem K_ff + Ω² (K̄_G − M̄_xy) on the same basis): the ratios differ
from the table by at most 0.13 % (flap 1, Ω̄ = 5) and 0.17 % (chord 2)
with 40 × 4 × 2 elements and 8 modes; 20 × 2 × 1 elements gave 0.3 %
(the single element through the thickness is 0.6 % too stiff in flap 1,
which lowers the ratio), 14 modes instead of 8 changed the ratios by
< 0.03 %.

Without stiffening (`stiffening = false`) linear FFR theory keeps only the
in-plane softening: chord 1 follows ω² = ω0² − Ω² (asserted within 0.5 %
in ω², and that it lies far from the stiffened value), flap 1 is unchanged.
"""

import math

import numpy as np
import pytest

import frequency_fit as ff
import meshgen
import stiffening_sim as ss
from test_body_helpers import Body, reduce_body

E, NU, RHO = 210e9, 0.3, 7850.0
L, B, H = 1.0, 0.04, 0.02  # B along ȳ (chord), H along z̄ (flap)
A = B * H
SCALE = {"flap": math.sqrt(E * B * H**3 / 12 / (RHO * A * L**4)),
         "chord": math.sqrt(E * H * B**3 / 12 / (RHO * A * L**4))}
AXIS = {"flap": "z", "chord": "y"}
TABLE = {0: (3.5160, 22.0345, 3.5160, 22.0345), 1: (3.6817, 22.1810, 3.5432, 22.1585),
         2: (4.1373, 22.6149, 3.6218, 22.5263), 3: (4.7973, 23.3203, 3.7435, 23.1265),
         5: (6.4495, 25.4461, 4.0739, 24.9500)}
STEP, END, INTERVAL = 2.5e-5, 0.1, 1e-4

SCENARIO = """
[simulation]
end_time = {end}
step = {step}
rho_inf = 1.0
newton_tolerance = 1e-12

[[body]]
name = "blade"
file = "{body}"
angular_velocity = [0, 0, {omega!r}]
modal_coordinates = {q0}
{stiffening}

[[joint]]
name = "hub"
type = "revolute"
a = {{ body = "blade", interface = "hub" }}
axis = [0, 0, 1]
angle = {{ type = "polynomial", coefficients = [0, {omega!r}] }}

[output]
file = "out.csv"
interval = {interval}
sensors = [{{ type = "modal_coordinates", body = "blade" }}]
"""


@pytest.fixture(scope="module")
def blade(meshes, ffr_bin):
    mesh = meshgen.block(meshes / "rot_blade.msh", "hex20", dims=(L, B, H), origin=(0, -B / 2, -H / 2),
                         divisions=(40, 4, 2), groups=("blade", "hub", "tip"))
    path = reduce_body(mesh, meshes / "rot_blade.ffrb", "--material", f"default={E!r},{NU!r},{RHO!r}",
                       "--interface", "hub=rbe2", "--reference", "clamped:hub", "--method", "modal", "-n", "8")
    return path, ss.mode_directions(Body(path))


_CACHE: dict = {}


def measure(sim_bin, blade, tmp_path_factory, direction, omega_bar, stiffening=True):
    """ω̄ of the two lowest modes of ``direction`` measured at
    Ω = Ω̄ · SCALE[direction]."""
    key = (direction, omega_bar, stiffening)
    if key in _CACHE:
        return _CACHE[key]
    path, dirs = blade
    modes = [k for k, d in enumerate(dirs) if d == AXIS[direction]]
    assert len(modes) >= 3, f"{direction} modes {modes} of {dirs}"
    q0 = [0.0] * len(dirs)
    q0[modes[0]], q0[modes[1]] = 1e-5, -4e-6
    omega = omega_bar * SCALE[direction]
    work = tmp_path_factory.mktemp(f"rot_{direction}_{omega_bar}_{int(stiffening)}")
    cols, _ = ss.run(sim_bin, work / "s.toml", SCENARIO.format(
        end=END, step=STEP, body=path, omega=float(omega), q0=q0, interval=INTERVAL,
        stiffening=ss.body_key(stiffening)), stiffened={"blade": stiffening})
    t = cols["t"]
    assert abs(t[1] - t[0] - INTERVAL) < 1e-12 and abs(t[-1] - END) < 1e-9
    w = ff.frequencies(ss.modal(cols, "blade", modes), INTERVAL, count=2, min_amplitude=1e-4)
    # the integrator's period error on the highest fitted mode
    assert ff.trapezoidal_period_error(w[-1], STEP) < 2e-4
    _CACHE[key] = w / SCALE[direction]
    return _CACHE[key]


def test_non_rotating_frequencies_match_beam_theory(sim_bin, blade, tmp_path_factory):
    """Ω = 0: ω̄ within 1 % of Euler–Bernoulli's 3.5160 and 22.0345 (the 3D
    solid: shear and the 1-element-coarse section; chord 2 is −0.6 %)."""
    for direction in ("flap", "chord"):
        got = measure(sim_bin, blade, tmp_path_factory, direction, 0)
        np.testing.assert_allclose(got, TABLE[0][:2], rtol=1e-2, err_msg=direction)


@pytest.mark.parametrize("omega_bar", [1, 2, 3, 5])
@pytest.mark.parametrize("direction", ["flap", "chord"])
def test_stiffened_frequency_ratios(sim_bin, blade, tmp_path_factory, direction, omega_bar):
    w0 = measure(sim_bin, blade, tmp_path_factory, direction, 0)
    w = measure(sim_bin, blade, tmp_path_factory, direction, omega_bar)
    col = 0 if direction == "flap" else 2
    expect = np.array(TABLE[omega_bar][col:col + 2]) / np.array(TABLE[0][col:col + 2])
    got = w / w0
    err = got / expect - 1
    assert np.all(np.abs(err) < 5e-3), (f"{direction} Ω̄ = {omega_bar}: ω/ω0 = {got} (ω̄ = {w}), "
                                         f"beam theory {expect}, relative error {err}")


@pytest.mark.parametrize("omega_bar", [1, 2, 3])
def test_without_stiffening_chord_softens(sim_bin, blade, tmp_path_factory, omega_bar):
    """Linear theory: chord 1 ω² = ω0² − Ω² (0.5 % in ω²), far below the
    stiffened value; flap 1 keeps ω0 (0.5 %)."""
    c0 = measure(sim_bin, blade, tmp_path_factory, "chord", 0)[0]
    c = measure(sim_bin, blade, tmp_path_factory, "chord", omega_bar, stiffening=False)[0]
    expect = c0**2 - omega_bar**2
    assert c**2 == pytest.approx(expect, rel=5e-3), f"chord 1 ω̄ = {c}, expected sqrt({expect})"
    stiff = TABLE[omega_bar][2] / TABLE[0][2] * c0
    assert c < 0.97 * stiff, (c, stiff)
    f0 = measure(sim_bin, blade, tmp_path_factory, "flap", 0)[0]
    f = measure(sim_bin, blade, tmp_path_factory, "flap", omega_bar, stiffening=False)[0]
    assert f == pytest.approx(f0, rel=5e-3)

"""Kane, Ryan & Banerjee (1987): a cantilever on a hub spun up from rest
(issue 24, validation 3).

Beam: L = 10 m, ρ = 3000 kg/m³, E = 7e10 Pa (ν = 0.3), a solid section
0.07746 m in the plane of rotation (ȳ) × 5.164 mm (z̄): A = 4e-4 m²,
in-plane I = 2e-7 m⁴. hex20 40 × 2 × 1, clamped at the RBE2 interface
`hub` (x = 0 face, its centre on the rotation axis), an RBE3 interface
`tip` (x = L face) whose master translation rows give the tip deflection
δ = Φ_tip,ȳ q_f (body axes, the frame turns with the hub); 14 clamped
modes asked for, 13 kept (the reduction drops the lowest, 0.04 Hz, as
near-zero: the strip is that floppy across): the three lowest in-plane
modes (3.8, 23.8 and 66.8 rad/s; the mesh makes ω_1 0.2 % stiff, against
0.44 % with 20 elements) and out-of-plane ones, which the in-plane load
does not excite. Checked offline with the scikit-fem model of this mesh
(stiffening_reference.py: its in-plane modes, K̄_G of omega_zz and
angular_acceleration_z, Coriolis and −Ω² M_xy, integrated by DOP853):
with 3 in-plane modes the history is within 0.41 % (Ω_s = 6) and 0.47 %
(Ω_s = 10) of the peak from the reference below; with 2 it is 0.9 % and
2.0 % (the reference itself moves by 1.7 % from 2 to 6 modes).

Hub: a revolute joint at `hub` about z driven by θ(t) = ∫Ω, with
Ω(t) = (Ω_s/T)(t − (T/2π) sin(2πt/T)) for t < T = 15 s, then Ω_s.

Reference (beam_reference.spin_up): the linear Euler–Bernoulli beam in the
rotating frame, ρA (v̈ + Ω̇ x − Ω² v) + EI v'''' − (N v')' = 0 with the
centrifugal tension N = ρAΩ²(L² − x²)/2 (without stiffening: N dropped),
on its 4 lowest modes (within 0.11 % of peak of 6 modes), integrated by
DOP853 to 1e-10.

Asserted, with stiffening (Ω_s = 6 and 10 rad/s, to t = 20 s):

* the history follows the reference within 2 % of its peak |δ| (0.57 m
  and 0.86 m near t = 6.5 s, when Ω̇ is largest);
* a physical bound independent of the reference: |δ| never exceeds the
  quasi-static deflection of the non-rotating beam under the peak angular
  acceleration Ω̇_max = 2Ω_s/T, δ_qs = 11 ρA Ω̇_max L⁵ / (120 EI) (0.63 m
  and 1.05 m): the net in-plane stiffness of the rotating beam is never
  below the non-rotating one (chord 1's ω(Ω) ≥ ω(0) in the table of
  test_stiffening_rotating_beam), and the load rises over T/2 = 7.5 s,
  4.5 periods of the first mode, so it is followed quasi-statically;
* after the spin-up (t > T, Ω̇ = 0, no in-plane load) only the residual
  vibration is left: |δ| < 2 cm (reference: 3.6 and 6.3 mm).

Without stiffening at Ω_s = 10 rad/s the linear theory's in-plane
stiffness K − Ω² M is lost once Ω passes ω_1 = 3.8 rad/s (t ≈ 6.6 s) and
the deflection grows exponentially: asserted |δ| > 1 m (more than the
stiffened run's peak), reached within 0.1 s of the reference's time
(4.95 s), and |δ(8 s)| > 100 m (reference: 181 m). The run stops at 8 s:
the equations are linear in q_f, so nothing limits the growth, and by
t ≈ 9.7 s (|δ| ~ 1e5 m) the Newton matrix becomes numerically singular,
which ffr-sim reports cleanly (measured with the previous release, which
has no stiffening); here a Newton failure would fail the test.

tools/plot_spinup.py plots the histories of both runs into a PNG.
"""

import math

import numpy as np
import pytest

import beam_reference as br
import meshgen
import stiffening_sim as ss
from test_body_helpers import Body, reduce_body

E, NU, RHO = 7e10, 0.3, 3000.0
L, B, H = 10.0, 0.07746, 0.005164
A, I = B * H, H * B**3 / 12
T_SPIN = 15.0
STEP, INTERVAL = 2e-3, 0.02
DIVISIONS = (40, 2, 1)



# The rotation driver's spin-up profile: the angle θ(t) of the module
# documentation (checked below against beam_reference.spin_up_angle).
SPIN_UP = '{{ type = "spin_up", omega = {omega_s!r}, duration = {T!r} }}'

SCENARIO = """
[simulation]
end_time = {end}
step = {step}
rho_inf = 1.0

[[body]]
name = "beam"
file = "{body}"
{stiffening}

[[joint]]
name = "hub"
type = "revolute"
a = {{ body = "beam", interface = "hub" }}
axis = [0, 0, 1]
angle = {angle}

[output]
file = "out.csv"
interval = {interval}
sensors = [
  {{ type = "modal_coordinates", body = "beam" }},
  {{ type = "joint_angle", joint = "hub" }},
]
"""


def reduce(mesh, out):
    """The body file of the beam (also used by tools/plot_spinup.py)."""
    return reduce_body(mesh, out, "--material", f"default={E!r},{NU!r},{RHO!r}", "--interface", "hub=rbe2",
                       "--interface", "tip=rbe3", "--reference", "clamped:hub", "--method", "modal", "-n", "14")


@pytest.fixture(scope="module")
def beam(meshes, ffr_bin):
    mesh = meshgen.block(meshes / "krb_beam.msh", "hex20", dims=(L, B, H), origin=(0, -B / 2, -H / 2),
                         divisions=DIVISIONS, groups=("beam", "hub", "tip"))
    return reduce(mesh, meshes / "krb_beam.ffrb")


def simulate(sim_bin, body, work, omega_s, stiffening, end):
    """(t, δ) of one run: the tip master's ȳ displacement from the modal
    coordinates (body axes)."""
    text = SCENARIO.format(end=end, step=STEP, body=body, stiffening=ss.body_key(stiffening),
                           angle=SPIN_UP.format(omega_s=float(omega_s), T=T_SPIN), interval=INTERVAL)
    cols, _ = ss.run(sim_bin, work / "spinup.toml", text, stiffened={"beam": stiffening})
    b = Body(body)
    q = ss.modal(cols, "beam", range(b.m))
    delta = b["interfaces/tip/translation"][1] @ q
    (work / "spinup.csv").write_bytes((work / "out.csv").read_bytes())
    return cols["t"], delta, cols


def _reference(t, omega_s, stiffening):
    return br.spin_up(t, L=L, EI=E * I, rhoA=RHO * A, omega_s=omega_s, T=T_SPIN, stiffening=stiffening)


@pytest.mark.parametrize("omega_s", [6.0, 10.0])
def test_stiffened_spin_up_stays_bounded(sim_bin, beam, tmp_path, omega_s):
    t, d, cols = simulate(sim_bin, beam, tmp_path, omega_s, True, end=20.0)
    # the driver turned the hub by θ(t)
    np.testing.assert_allclose(np.unwrap(cols["hub.angle"]), br.spin_up_angle(t, omega_s, T_SPIN), rtol=0,
                               atol=1e-9 * omega_s * 20)
    ref = _reference(t, omega_s, True)
    peak = np.abs(ref).max()
    err = np.abs(d - ref).max()
    assert err <= 0.02 * peak, f"Ω_s = {omega_s}: max |δ − δ_ref| = {err:.4f} m, peak {peak:.4f} m"
    bound = 11 * RHO * A * (2 * omega_s / T_SPIN) * L**5 / (120 * E * I)
    assert np.abs(d).max() < bound, f"|δ| max {np.abs(d).max():.3f} m above the quasi-static {bound:.3f} m"
    after = np.abs(d[t > T_SPIN]).max()
    assert after < 0.02, f"residual vibration after the spin-up {after:.4f} m"


def test_without_stiffening_the_spin_up_diverges(sim_bin, beam, tmp_path):
    t, d, _ = simulate(sim_bin, beam, tmp_path, 10.0, False, end=8.0)
    ref = _reference(t, 10.0, False)
    big = np.abs(d) > 1.0
    assert big.any(), f"|δ| stayed below 1 m (max {np.abs(d).max():.3f} m)"
    t_cross, t_ref = t[np.argmax(big)], t[np.argmax(np.abs(ref) > 1.0)]
    assert abs(t_cross - t_ref) <= 0.1 + 1e-9, f"|δ| passed 1 m at {t_cross} s, the reference at {t_ref} s"
    assert abs(d[-1]) > 100.0, f"δ(8 s) = {d[-1]:.3g} m (reference {ref[-1]:.3g} m)"
    assert math.isfinite(d[-1])

"""`ffr-sim` on the command line: a flexible pendulum from a body file with
its animations (gmsh .msh opened with the gmsh API, VTU series + .pvd opened
with meshio) checked against the displacement computed here from the CSV
and the body file's full modes (TR05 eq. 5); errors for bad scenario files
(every message names the file, the key path and what was expected, exit
status 1, no panic); Newton failure reported with time and residual; no
panic on closed output pipes.

The binary: the `sim_bin` fixture of conftest.py.
"""

import math
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest

import ffr
import meshgen
from test_body_helpers import Body, write_body

@pytest.fixture(scope="module")
def beam_body(meshes) -> Path:
    """A 1 m hex8 beam, 4 free-free modes, interfaces "fixed" and "tip", full modes."""
    mesh = meshgen.beam(meshes / "sim_beam.msh", "hex8", divisions=(8, 2, 2))
    return write_body(mesh, meshes / "sim_beam.ffrb", "--modes", "4", "--interface", "fixed",
                      "--interface", "tip")


def sim(sim_bin, *args, cwd=None, **kw):
    env = dict(os.environ)
    env.pop("RUST_BACKTRACE", None)
    return subprocess.run([str(sim_bin), *map(str, args)], capture_output=True, text=True,
                          timeout=120, env=env, cwd=cwd, **kw)


PENDULUM = """
[simulation]
end_time = 0.2
step = 1e-3
rho_inf = 0.8
gravity = [0, 0, -9.81]

[[body]]
name = "beam"
file = "{body}"
modal_coordinates = [1e-4, 0, -2e-5, 0]
damping_ratio = 0.01

[[joint]]
name = "hinge"
type = "revolute"
a = {{ body = "beam", interface = "fixed" }}
axis = [0, 1, 0]

[output]
file = "out.csv"
interval = 0.02
sensors = [
  {{ type = "position", body = "beam" }},
  {{ type = "orientation", body = "beam" }},
  {{ type = "modal_coordinates", body = "beam" }},
  {{ type = "node_position", body = "beam", interface = "tip" }},
  {{ type = "constraint_violation" }},
  {{ type = "energy" }},
]

[animation]
file = "{anim}"
interval = 0.02
scale = {scale}
"""


def rotation(e):
    e0, e1, e2, e3 = e / np.linalg.norm(e)
    return np.array([
        [e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3, 2 * (e1 * e2 - e0 * e3), 2 * (e1 * e3 + e0 * e2)],
        [2 * (e1 * e2 + e0 * e3), e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3, 2 * (e2 * e3 - e0 * e1)],
        [2 * (e1 * e3 - e0 * e2), 2 * (e2 * e3 + e0 * e1), e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3],
    ])


def read_csv(path):
    lines = path.read_text().splitlines()
    head = lines[0].split(",")
    rows = np.array([[float(x) for x in l.split(",")] for l in lines[1:]])
    return head, rows


def expected_frames(body_path, csv_path, scale):
    """Times, deformed nodal positions r_i = R + A (x_i + s Φ_i q_f) and
    displacements from the initial placement, per CSV row."""
    b = Body(body_path)
    x = b["modes/positions"]
    phi = b["modes/full"]  # (n, 3, m)
    head, rows = read_csv(csv_path)
    col = {h: i for i, h in enumerate(head)}
    m = phi.shape[2]
    out = []
    base = None
    for r in rows:
        R = np.array([r[col[f"beam.{c}"]] for c in "xyz"])
        A = rotation(np.array([r[col[f"beam.e{k}"]] for k in range(4)]))
        qf = np.array([r[col[f"beam.q{k + 1}"]] for k in range(m)])
        pos = R + (x + scale * phi @ qf) @ A.T
        if base is None:
            base = R + x @ A.T
        out.append((r[0], pos, pos - base))
    return out, head, rows


def run_pendulum(sim_bin, tmp_path, body, anim, scale=1.0):
    (tmp_path / "p.toml").write_text(PENDULUM.format(body=body, anim=anim, scale=scale))
    proc = sim(sim_bin, tmp_path / "p.toml")
    assert proc.returncode == 0, proc.stderr
    assert "panicked" not in proc.stderr
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name], "temporary files left"
    return proc


def test_csv_and_gmsh_animation(sim_bin, beam_body, tmp_path):
    import gmsh

    run_pendulum(sim_bin, tmp_path, beam_body, "anim.msh", scale=3.0)
    frames, head, rows = expected_frames(beam_body, tmp_path / "out.csv", 3.0)
    assert len(rows) == 11 and abs(rows[-1][0] - 0.2) < 1e-12
    viol = [i for i, h in enumerate(head) if h.endswith(".violation")]
    assert np.abs(rows[:, viol]).max() <= 1e-10
    # The node_position sensor at "tip" is the interface master: inside the
    # tip face, which moved down by the swing.
    tip_z = rows[:, head.index("beam.tip.z")]
    assert tip_z[-1] < tip_z[0] - 0.1
    # Master node position p = R + A (ū₀ + Φ_t q_f), strain energy
    # ½ q_fᵀ K_ff q_f and gravity potential m g z_c from the body file.
    b = Body(beam_body)
    col = {h: i for i, h in enumerate(head)}
    m = float(b["invariants/mass"])
    for r in rows:
        R = np.array([r[col[f"beam.{c}"]] for c in "xyz"])
        A = rotation(np.array([r[col[f"beam.e{k}"]] for k in range(4)]))
        qf = np.array([r[col[f"beam.q{k + 1}"]] for k in range(4)])
        p = R + A @ (b["interfaces/tip/position"] + b["interfaces/tip/translation"] @ qf)
        # (A from normalised θ here; |θ|² − 1 is within the constraint tolerance 1e-12.)
        np.testing.assert_allclose([r[col[f"beam.tip.{c}"]] for c in "xyz"], p, rtol=0, atol=1e-12)
        strain = 0.5 * qf @ b["invariants/K_ff"] @ qf
        assert abs(r[col["strain"]] - strain) <= 1e-12 * strain
        zc = (R + A @ (b["invariants/first_moment"] + b["invariants/S_bar"] @ qf) / m)[2]
        assert abs(r[col["potential"]] - m * 9.81 * zc) <= 1e-12 * m * 9.81
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(tmp_path / "anim.msh"))
        tags, coords, _ = gmsh.model.mesh.getNodes()
        b = Body(beam_body)
        order = np.argsort(b.tags)
        pos0 = frames[0][1]
        got0 = coords.reshape(-1, 3)[np.argsort(tags)]
        np.testing.assert_allclose(got0, (frames[0][1] - frames[0][2])[order], atol=1e-12)
        views = gmsh.view.getTags()
        assert len(views) == 1
        v = views[0]
        n_steps = int(gmsh.option.getNumber(f"View[{gmsh.view.getIndex(v)}].NbTimeStep"))
        assert n_steps == len(frames) == 11
        worst = 0.0
        for k, (t, pos, disp) in enumerate(frames):
            kind, ntags, data, time, ncomp = gmsh.view.getModelData(v, k)
            assert kind == "NodeData" and ncomp == 3 and abs(time - t) < 1e-12
            d = np.array(data).reshape(-1, 3)[np.argsort(ntags)]
            worst = max(worst, np.abs(d - disp[order]).max())
        scale = max(np.abs(f[2]).max() for f in frames)
        assert scale > 0.05, "the pendulum should have swung"
        assert worst < 1e-10 * scale, f"displacement off by {worst:.3e} (scale {scale:.3e})"
        assert np.abs(pos0 - frames[0][1]).max() == 0.0
    finally:
        gmsh.finalize()


def test_vtu_series_animation(sim_bin, beam_body, tmp_path):
    run_pendulum(sim_bin, tmp_path, beam_body, "anim.pvd", scale=2.0)
    frames, _, _ = expected_frames(beam_body, tmp_path / "out.csv", 2.0)
    sets = ET.parse(tmp_path / "anim.pvd").getroot().find("Collection").findall("DataSet")
    assert len(sets) == len(frames) == 11
    b = Body(beam_body)
    worst = 0.0
    scale = max(np.abs(f[2]).max() for f in frames)
    for ds, (t, pos, disp) in zip(sets, frames):
        assert abs(float(ds.get("timestep")) - t) < 1e-12
        m = meshio.read(tmp_path / ds.get("file"))
        np.testing.assert_array_equal(m.point_data["gmsh_node_tag"], b.tags)
        worst = max(worst, np.abs(m.points - pos).max(), np.abs(m.point_data["displacement"] - disp).max())
        assert [c.type for c in m.cells] == ["hexahedron"] and len(m.cells[0].data) == 8 * 2 * 2
    assert scale > 0.05 and worst < 1e-10 * scale, f"off by {worst:.3e}"


def test_vtu_cells_match_the_mesh(sim_bin, beam_body, tmp_path, meshes):
    """The VTU connectivity (gmsh → VTK order) equals meshio's reading of the
    source mesh, node indices mapped through the gmsh node tags."""
    run_pendulum(sim_bin, tmp_path, beam_body, "anim.pvd")
    src = meshio.read(meshes / "sim_beam.msh")
    b = Body(beam_body)
    index = {int(t): i for i, t in enumerate(b.tags)}
    tag_of = src.point_data.get("gmsh:node_tag")
    first = ET.parse(tmp_path / "anim.pvd").getroot().find("Collection").find("DataSet").get("file")
    got = meshio.read(tmp_path / first)
    want = [c.data for c in src.cells if c.type == "hexahedron"][0]
    if tag_of is not None:
        want = np.vectorize(lambda i: index[int(tag_of[i])])(want)
    else:
        want = np.vectorize(lambda i: index[i + 1])(want)
    g = got.cells[0].data
    assert sorted(map(tuple, g)) == sorted(map(tuple, want))


BAD = [
    # (replace, with, key path, words)
    ('file = "{body}"', 'file = "missing.ffrb"', "body[0].file", "cannot load body file"),
    ('file = "{body}"', 'file = "garbage.ffrb"', "body[0].file", "is not an ffr-reduce body file"),
    ('file = "{body}"', 'file = "truncated.ffrb"', "body[0].file", "is truncated"),
    ('a = { body = "beam", interface = "fixed" }', 'a = { body = "bem", interface = "fixed" }',
     "joint[0].a.body", 'no body called "bem"'),
    ('axis = [0, 1, 0]', 'axis = [0, 1, 0]\nb = { body = "wall" }', "joint[0].b.body", 'no body called "wall"'),
    ('interface = "fixed"', 'interface = "fixd"', "joint[0].a.interface", 'has no interface "fixd"'),
    ("end_time = 0.2", "end_time = 0.0", "simulation.end_time", "expected an end time after the start time"),
    ("end_time = 0.2", "end_time = 0.2\nstart_time = 0.5", "simulation.end_time", "after the start time 0.5"),
    ("step = 1e-3", "step = 0.0", "simulation.step", "expected a positive time step"),
    ("step = 1e-3", "step = -1e-3", "simulation.step", "expected a positive time step"),
    ("step = 1e-3", "step = nan", "simulation.step", "finite"),
    ("step = 1e-3", 'step = "1ms"', "simulation.step", "expected f64"),
    ("rho_inf = 0.8", "rho_inf = -0.1", "simulation.rho_inf", "in [0, 1]"),
    ('{ type = "constraint_violation" }', '{ type = "stress" }', "output.sensors[4].type", "unknown variant `stress`"),
    ('{ type = "position", body = "beam" }', '{ type = "position", body = "arm" }', "output.sensors[0].body",
     'no body called "arm"'),
    ('{ type = "modal_coordinates", body = "beam" }', '{ type = "modal_coordinates", body = "beam", modes = [5] }',
     "output.sensors[2].modes", "mode numbers run from 1 to 4, got 5"),
    ('interface = "tip" }', 'interface = "top" }', "output.sensors[3].interface", 'has no interface "top"'),
    ('file = "anim.msh"', 'file = "anim.vtk"', "animation.file", "ending in .msh or"),
    ("interval = 0.02\nsensors", "interval = 0.0125\nsensors", "output.interval", "multiple of the step"),
    ("modal_coordinates = [1e-4, 0, -2e-5, 0]", "modal_coordinates = [1e-4]", "body[0].modal_coordinates",
     "expected 4 values"),
    ("damping_ratio = 0.01", 'damping_ratio = 0.01\nstiffening = "yes"', "body[0].stiffening", "expected a boolean"),
    ("axis = [0, 1, 0]", 'axis = [0, 1, 0]\nangle = { type = "spin_up", omega = 6.0 }', "joint[0].angle.duration",
     "missing key `duration`"),
    ("axis = [0, 1, 0]", 'axis = [0, 1, 0]\nangle = { type = "spin_up", omega = 6.0, duration = -1.0 }',
     "joint[0].angle", "positive duration"),
]


@pytest.mark.parametrize("old,new,key,words", BAD, ids=[b[2] + ":" + b[1][:20] for b in BAD])
def test_bad_scenarios(sim_bin, beam_body, tmp_path, old, new, key, words):
    data = Path(beam_body).read_bytes()
    (tmp_path / "garbage.ffrb").write_bytes(b"not a body file at all\n" * 10)
    (tmp_path / "truncated.ffrb").write_bytes(data[: len(data) // 2])
    text = PENDULUM.format(body="{body}", anim="anim.msh", scale=1.0)
    assert old in text, old
    text = text.replace(old, new).replace("{body}", str(beam_body))
    path = tmp_path / "bad.toml"
    path.write_text(text)
    proc = sim(sim_bin, path)
    assert proc.returncode == 1, f"exit {proc.returncode}: {proc.stderr}"
    assert "panicked" not in proc.stderr
    assert str(path) in proc.stderr, proc.stderr
    assert f"`{key}`" in proc.stderr and words in proc.stderr, proc.stderr
    assert proc.stdout == ""
    assert not (tmp_path / "out.csv").exists() and not (tmp_path / "anim.msh").exists()


def test_unreadable_and_malformed_scenarios(sim_bin, tmp_path):
    proc = sim(sim_bin, tmp_path / "none.toml")
    assert proc.returncode == 1 and "none.toml" in proc.stderr and "cannot read the scenario" in proc.stderr
    (tmp_path / "syntax.toml").write_text("[simulation]\nend_time = 1.0\nstep = \n")
    proc = sim(sim_bin, tmp_path / "syntax.toml")
    assert proc.returncode == 1 and "panicked" not in proc.stderr
    assert "syntax.toml:3:" in proc.stderr and "simulation.step" in proc.stderr, proc.stderr
    proc = sim(sim_bin, "--no-such-flag")
    assert proc.returncode == 2 and "panicked" not in proc.stderr


def test_newton_failure_is_reported_with_time_and_residual(sim_bin, beam_body, tmp_path):
    text = PENDULUM.format(body=beam_body, anim="anim.msh", scale=1.0)
    text = text.replace("rho_inf = 0.8", "rho_inf = 0.8\nmax_iterations = 1\nnewton_tolerance = 1e-14")
    (tmp_path / "p.toml").write_text(text)
    proc = sim(sim_bin, tmp_path / "p.toml")
    assert proc.returncode == 1 and "panicked" not in proc.stderr, proc.stderr
    assert "did not converge at t = 0.001000000 s" in proc.stderr, proc.stderr
    assert "relative residual of the equations of motion" in proc.stderr
    assert "the output up to t = 0.000000 s is in" in proc.stderr
    # The CSV up to the failure was committed: header and the initial row.
    head, rows = read_csv(tmp_path / "out.csv")
    assert head[0] == "t" and rows.shape[0] == 1 and rows[0][0] == 0.0
    assert (tmp_path / "anim.msh").exists()
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]


def closed_pipe_run(sim_bin, *args, cwd=None):
    """Runs ffr-sim with stdout and stderr on a pipe whose reading end is closed."""
    r, w = os.pipe()
    os.close(r)
    try:
        proc = subprocess.run([str(sim_bin), *map(str, args)], stdout=w, stderr=w, timeout=120, cwd=cwd)
    finally:
        os.close(w)
    return proc.returncode


def test_closed_pipes_do_not_panic(sim_bin, beam_body, tmp_path):
    (tmp_path / "p.toml").write_text(PENDULUM.format(body=beam_body, anim="anim.msh", scale=1.0))
    # A panic exits with status 101; writes to the closed pipe must be ignored.
    assert closed_pipe_run(sim_bin, tmp_path / "p.toml") == 0
    assert (tmp_path / "out.csv").exists()
    assert closed_pipe_run(sim_bin, tmp_path / "none.toml") == 1
    assert closed_pipe_run(sim_bin, "--check", tmp_path / "p.toml") == 0
    assert closed_pipe_run(sim_bin, "--help") in (0, 1)
    assert closed_pipe_run(sim_bin, "--version") in (0, 1)


@pytest.fixture(scope="module")
def free_body(meshes) -> Path:
    """The hex8 beam with its frame at the centre of mass (S̄ = 0, first moment 0)."""
    mesh = meshgen.beam(meshes / "sim_free.msh", "hex8", divisions=(8, 2, 2))
    return write_body(mesh, meshes / "sim_free.ffrb", "--modes", "4", "--frame", "com",
                      "--interface", "fixed", "--interface", "tip")


FREE = """
[simulation]
end_time = 0.05
step = 1e-4
rho_inf = 1.0
newton_tolerance = 1e-12

[[body]]
name = "beam"
file = "{body}"
position = [0.3, -0.2, 0.1]
orientation = {{ axis = [1, 2, 2], angle = 0.6 }}
velocity = [0.5, -0.25, 2.0]
angular_velocity = [0.3, -1.2, 0.8]
{modal}

{force}

[output]
file = "free.csv"
interval = 0.01
sensors = [
  {{ type = "position", body = "beam" }},
  {{ type = "orientation", body = "beam" }},
  {{ type = "velocity", body = "beam" }},
  {{ type = "angular_velocity", body = "beam" }},
  {{ type = "modal_coordinates", body = "beam" }},
  {{ type = "momentum" }},
  {{ type = "energy" }},
]
"""


def run_free(sim_bin, tmp_path, body, modal="", force=""):
    (tmp_path / "free.toml").write_text(FREE.format(body=body, modal=modal, force=force))
    proc = sim(sim_bin, tmp_path / "free.toml")
    assert proc.returncode == 0, proc.stderr
    head, rows = read_csv(tmp_path / "free.csv")
    return {h: rows[:, i] for i, h in enumerate(head)}


def test_initial_conditions_and_kinetic_energy(sim_bin, free_body, tmp_path):
    """Every initial condition of the scenario is the state at t = 0; the
    frame (at the centre of mass) moves at the given velocity; T(0) =
    ½ m v² + ½ ωᵀ J ω from the body file's mass and second moment."""
    c = run_free(sim_bin, tmp_path, free_body,
                 modal="modal_coordinates = [2e-5, -1e-5, 5e-6, 0]\nmodal_velocities = [0, 0, 0, 0]")
    n = np.array([1.0, 2.0, 2.0]) / 3.0
    e = np.r_[math.cos(0.3), math.sin(0.3) * n]
    np.testing.assert_allclose([c[f"beam.e{k}"][0] for k in range(4)], e, rtol=0, atol=1e-15)
    np.testing.assert_allclose([c[f"beam.w{a}"][0] for a in "xyz"], [0.3, -1.2, 0.8], rtol=0, atol=1e-14)
    np.testing.assert_allclose([c[f"beam.q{k}"][0] for k in range(1, 5)], [2e-5, -1e-5, 5e-6, 0], rtol=0, atol=0)
    np.testing.assert_allclose([c[f"beam.{a}"][0] for a in "xyz"], [0.3, -0.2, 0.1], rtol=0, atol=0)
    np.testing.assert_allclose([c[f"beam.v{a}"][0] for a in "xyz"], [0.5, -0.25, 2.0], rtol=0, atol=1e-15)
    # The centre of mass r_c = R + A (first moment + S̄ q_f) / m moves
    # uniformly at p / m (the body file's S̄ is small but not zero).
    b = Body(free_body)
    m = float(b["invariants/mass"])
    t = c["t"]
    rc = []
    for k in range(len(t)):
        A = rotation(np.array([c[f"beam.e{j}"][k] for j in range(4)]))
        qf = np.array([c[f"beam.q{j}"][k] for j in range(1, 5)])
        R = np.array([c[f"beam.{a}"][k] for a in "xyz"])
        rc.append(R + A @ (b["invariants/first_moment"] + b["invariants/S_bar"] @ qf) / m)
    rc = np.array(rc)
    vc = np.array([c["px"][0], c["py"][0], c["pz"][0]]) / m
    np.testing.assert_allclose(rc, rc[0] + np.outer(t, vc), rtol=0, atol=1e-13)
    # Kinetic energy at t = 0 with q_f = 0 (second run).
    c = run_free(sim_bin, tmp_path, free_body)
    S = b["invariants/second_moment"]
    assert np.abs(b["invariants/first_moment"]).max() < 1e-12 * m
    J = np.trace(S) * np.eye(3) - S
    A = rotation(e)
    w_body = A.T @ np.array([0.3, -1.2, 0.8])
    T = 0.5 * m * np.dot([0.5, -0.25, 2.0], [0.5, -0.25, 2.0]) + 0.5 * w_body @ J @ w_body
    assert abs(c["kinetic"][0] - T) < 1e-12 * T, (c["kinetic"][0], T)
    # No loads, no damping: energy and momenta conserved (ρ∞ = 1).
    p = np.c_[c["px"], c["py"], c["pz"]]
    h = np.c_[c["hx"], c["hy"], c["hz"]]
    assert np.abs(p - p[0]).max() < 1e-9 * np.linalg.norm(p[0])
    assert np.abs(h - h[0]).max() < 1e-9 * np.linalg.norm(h[0])
    assert np.abs(c["total"] - c["total"][0]).max() < 1e-7 * c["total"][0]


def test_constant_and_tabulated_loads_on_master_nodes(sim_bin, free_body, tmp_path):
    """Free body (frame at the centre of mass), no gravity: a constant force
    at the tip master node changes the linear momentum by F t, a tabulated
    ramp force by ∫F dt, and a pure torque changes the angular momentum
    about the origin by T t (impulse theorems)."""
    F = np.array([3.0, -1.0, 5.0])
    const = f"""[[force]]
type = "point"
at = {{ body = "beam", interface = "tip" }}
force = [{F[0]}, {F[1]}, {F[2]}]"""
    c = run_free(sim_bin, tmp_path, free_body, force=const)
    t = c["t"]
    p = np.c_[c["px"], c["py"], c["pz"]]
    np.testing.assert_allclose(p - p[0], np.outer(t, F), rtol=0, atol=1e-10 * np.abs(F).max())
    table = f"""[[force]]
type = "point"
at = {{ body = "beam", interface = "tip" }}
force_table = [[0, 0, 0, 0], [0.05, {F[0]}, {F[1]}, {F[2]}]]"""
    c = run_free(sim_bin, tmp_path, free_body, force=table)
    p = np.c_[c["px"], c["py"], c["pz"]]
    np.testing.assert_allclose(p - p[0], np.outer(t * t / (2 * 0.05), F), rtol=0, atol=1e-10 * np.abs(F).max())
    Tq = np.array([0.5, 2.0, -1.0])
    torque = f"""[[force]]
type = "point"
at = {{ body = "beam", interface = "tip" }}
torque = [{Tq[0]}, {Tq[1]}, {Tq[2]}]
scale = {{ type = "constant", value = 1.0 }}"""
    c = run_free(sim_bin, tmp_path, free_body, force=torque)
    h = np.c_[c["hx"], c["hy"], c["hz"]]
    p = np.c_[c["px"], c["py"], c["pz"]]
    assert np.abs(p - p[0]).max() < 1e-12 * np.abs(p).max()
    dh = h - h[0] - np.outer(t, Tq)
    assert np.abs(dh).max() < 1e-6 * np.abs(h).max(), np.abs(dh).max()


def test_stiffening_is_reported_per_body(sim_bin, beam_body, tmp_path):
    """One line per flexible body at start: stiffened with its number of
    load cases, or why not (no tensors in the body file, or `stiffening =
    false`); nothing with -q. A spin-up driver checks."""
    text = PENDULUM.format(body=beam_body, anim="anim.msh", scale=1.0)
    for extra, expect in [("", None), ("stiffening = false", "not stiffened: ")]:
        path = tmp_path / "s.toml"
        path.write_text(text.replace("damping_ratio = 0.01", "damping_ratio = 0.01\n" + extra))
        proc = sim(sim_bin, path, "--check")
        assert proc.returncode == 0, proc.stderr
        lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("body 'beam': ")]
        assert len(lines) == 1, proc.stderr
        if expect is None:
            assert ("stiffened, " in lines[0] and "load cases" in lines[0]) or \
                "not stiffened: the body file has no stiffening tensors" in lines[0], lines[0]
        else:
            assert lines[0].startswith("body 'beam': " + expect), lines[0]
        quiet = sim(sim_bin, path, "--check", "-q")
        assert quiet.returncode == 0 and "body 'beam'" not in quiet.stderr, quiet.stderr
    path = tmp_path / "spin.toml"
    path.write_text(text.replace("axis = [0, 1, 0]", 'axis = [0, 0, 1]\nangle = { type = "spin_up", omega = 6.0, duration = 0.1 }'))
    proc = sim(sim_bin, path, "--check")
    assert proc.returncode == 0, proc.stderr

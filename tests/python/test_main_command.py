"""The main command `ffr-reduce MESH [--config] [-o]`: a body file from a
shipped mesh whose summary equals `inspect`'s, the output path rules, the
errors (exit codes, no partial or clobbered files) and printing into a
closed pipe without a panic."""

import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest

import ffr
from test_body_helpers import Body

SHIPPED = ffr.REPO / "meshes" / "bracket_tet10.msh"
SHIPPED_CONFIG = ffr.REPO / "meshes" / "bracket_tet10.toml"


@pytest.fixture(scope="module")
def shipped(ffr_bin, tmp_path_factory):
    d = tmp_path_factory.mktemp("main")
    table = ffr.run(ffr_bin, SHIPPED, "--config", SHIPPED_CONFIG, "-o", d / "table.ffrb").stdout
    out = json.loads(ffr.run(ffr_bin, SHIPPED, "--config", SHIPPED_CONFIG, "-o", d / "b.ffrb", "--json").stdout)
    return d, table, out


def test_summary_equals_inspect(shipped, ffr_bin):
    d, table, out = shipped
    path = d / "b.ffrb"
    insp = json.loads(ffr.run(ffr_bin, "inspect", path, "--json").stdout)
    # the same summary, but inspect verified the digests the main command wrote
    assert insp["content_hash"] == {"algorithm": "blake3", "status": "verified"}
    assert out["content_hash"] == {"algorithm": "blake3", "status": "written"}
    insp["content_hash"]["status"] = "written"
    for key, value in insp.items():
        assert out[key] == value, key
    assert out["file"] == str(path) and out["size_bytes"] == path.stat().st_size
    # the same bytes for the same input, whatever the output name
    assert (d / "table.ffrb").read_bytes() == path.read_bytes()
    # the table contains inspect's table verbatim (for the file it wrote)
    insp_table = ffr.run(ffr_bin, "inspect", d / "table.ffrb").stdout
    assert "content hash     blake3 (verified: every tensor and the header document)\n" in insp_table
    assert insp_table.replace("(verified:", "(written:") in table
    for words in ("mass ", "centre of mass", "inertia tensor", "frequency [Hz]", "interfaces       2",
                  "bolt", "hole", f"file size        {path.stat().st_size} bytes", "time ", "read ",
                  "assemble ", "invariants ", "write ", "total "):
        assert words in table, f"{words!r} missing from:\n{table}"


def test_body_content(shipped, ffr_bin):
    d, _, out = shipped
    b = Body(d / "b.ffrb")
    # the configuration of meshes/bracket_tet10.toml: Craig-Bampton, 2 interfaces, Rayleigh, full modes
    assert [i["name"] for i in out["interfaces"]] == ["bolt", "hole"]
    assert out["damping"] == {"kind": "rayleigh", "alpha": 0.0, "beta": 2e-6}
    assert out["full_modes"]["node_count"] == len(b.tags) > 0
    assert b.doc["config"]["reduction"]["method"] == "craig-bampton"
    assert b.doc["config"]["output"]["file"] is None, "the output path must not be recorded"
    # mass and inertia tensor equal `info`'s (mesh frame) rotated into the body axes
    info = ffr.info(ffr_bin, SHIPPED, "--youngs-modulus", "70e9", "--poisson-ratio", "0.33", "--density", "2700")
    assert out["mass"] == pytest.approx(info["mass"], rel=1e-12)
    A = np.asarray(out["frame"]["axes"])
    np.testing.assert_allclose(out["inertia"], A @ np.asarray(info["inertia"]) @ A.T, rtol=0,
                               atol=1e-10 * np.abs(info["inertia"]).max())
    np.testing.assert_allclose(out["center_of_mass"], A @ (np.asarray(info["center_of_mass"]) -
                                                           np.asarray(out["frame"]["origin"])), atol=1e-12)
    stages = [t["stage"] for t in out["timings"]]
    assert stages[:2] == ["read", "assemble"] and stages[-2:] == ["invariants", "write"] and len(stages) > 4
    assert out["total_seconds"] >= sum(t["seconds"] for t in out["timings"]) * 0.99


def test_output_paths(ffr_bin, tmp_path):
    mesh = tmp_path / "part.msh"
    shutil.copy(ffr.REPO / "meshes" / "beam_tet10.msh", mesh)
    ffr.run(ffr_bin, mesh, "--no-config", "-n", "2", "-q")
    assert Body(tmp_path / "part.ffrb").m == 2, "default: MESH with extension .ffrb"
    cfg_dir = tmp_path / "cfg"
    cfg_dir.mkdir()
    (cfg_dir / "c.toml").write_text('[reduction]\nmodes = 3\n[output]\nfile = "sub.ffrb"\nstore_full_modes = true\n')
    ffr.run(ffr_bin, mesh, "--config", cfg_dir / "c.toml", "-q")
    b = Body(cfg_dir / "sub.ffrb")
    assert b.m == 3 and "modes/full" in b.tensors, "[output] file is relative to the configuration file"
    ffr.run(ffr_bin, mesh, "--config", cfg_dir / "c.toml", "-q", "-o", tmp_path / "o.ffrb", "-n", "1")
    assert Body(tmp_path / "o.ffrb").m == 1 and Body(cfg_dir / "sub.ffrb").m == 3, "-o wins"


def _fails(proc, code=1):
    assert proc.returncode == code, f"exit {proc.returncode}\n{proc.stderr}"
    assert "panicked" not in proc.stderr and proc.stdout == ""
    return proc.stderr


def test_errors_leave_files_alone(ffr_bin, tmp_path):
    mesh = tmp_path / "beam.msh"
    shutil.copy(ffr.REPO / "meshes" / "beam_tet10.msh", mesh)
    good = tmp_path / "good.ffrb"
    ffr.run(ffr_bin, mesh, "--no-config", "-n", "2", "-q", "-o", good)
    before = (good.read_bytes(), good.stat().st_mtime_ns)
    # missing mesh
    err = _fails(ffr.run(ffr_bin, tmp_path / "nope.msh", "-o", good, check=False))
    assert "nope.msh" in err and err.count("No such file") == 1, err
    err = _fails(ffr.run(ffr_bin, "inspect", tmp_path / "nope.ffrb", check=False))
    assert "nope.ffrb" in err and err.count("No such file") == 1, err
    # bad configuration: names the file, the line and the key
    bad = tmp_path / "bad.toml"
    bad.write_text('[reduction]\nmodez = 4\n')
    err = _fails(ffr.run(ffr_bin, mesh, "--config", bad, "-o", good, check=False))
    assert "bad.toml:2" in err and "reduction.modez" in err
    # a group the mesh does not have: fails after reading the mesh
    err = _fails(ffr.run(ffr_bin, mesh, "--no-config", "--interface", "nosuch=rbe2", "-o", good, check=False))
    assert "nosuch" in err
    assert (good.read_bytes(), good.stat().st_mtime_ns) == before, "a failed run touched the existing file"
    # the mesh itself as output
    mesh_bytes = mesh.read_bytes()
    err = _fails(ffr.run(ffr_bin, mesh, "--no-config", "-n", "1", "-o", tmp_path / "." / "beam.msh", check=False))
    assert "it is the mesh" in err and mesh.read_bytes() == mesh_bytes
    # unwritable output: a missing directory, a regular file as directory, a directory as file
    for out in (tmp_path / "missing" / "x.ffrb", good / "x.ffrb", tmp_path):
        err = _fails(ffr.run(ffr_bin, mesh, "--no-config", "-n", "1", "-o", out, check=False))
        assert f"cannot write {out}" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml", "beam.msh", "good.ffrb"], \
        "no partial or temporary files"
    # usage errors exit 2
    _fails(ffr.run(ffr_bin, check=False), code=2)
    _fails(ffr.run(ffr_bin, mesh, "--no-such-option", check=False), code=2)


def _into_closed_pipe(args, stream="stdout"):
    """Runs the command with stdout (or stderr) a pipe whose reader is already gone."""
    r, w = os.pipe()
    os.close(r)
    try:
        kw = {stream: w, "stderr" if stream == "stdout" else "stdout": subprocess.PIPE}
        proc = subprocess.run([str(a) for a in args], timeout=120, **kw)
    finally:
        os.close(w)
    return proc


@pytest.mark.parametrize("cmd", ["info", "info-json", "main", "inspect", "config", "modes", "reduce"])
def test_closed_pipe_is_not_a_panic(cmd, ffr_bin, tmp_path):
    mesh = ffr.REPO / "meshes" / "beam_tet10.msh"
    body = tmp_path / "b.ffrb"
    ffr.run(ffr_bin, mesh, "--no-config", "-n", "2", "-q", "-o", body)
    args = {
        "info": ["info", mesh], "info-json": ["info", "--json", mesh],
        "main": [mesh, "--no-config", "-n", "2", "-o", tmp_path / "c.ffrb", "--json"],
        "inspect": ["inspect", body], "config": ["config", "--example"],
        "modes": ["modes", mesh, "-n", "2"], "reduce": ["reduce", mesh, "--no-config", "-n", "2"],
    }[cmd]
    proc = _into_closed_pipe([ffr_bin, *args])
    err = proc.stderr.decode()
    assert "panicked" not in err and proc.returncode == 0, f"exit {proc.returncode}: {err}"


def test_closed_stderr_is_not_a_panic(ffr_bin, tmp_path):
    for args in ([ffr_bin, tmp_path / "nope.msh"],
                 [ffr_bin.parent / "ffr-sim", tmp_path / "nope.toml"]):
        proc = _into_closed_pipe(args, stream="stderr")
        assert proc.returncode == 1, f"{args[0].name}: exit {proc.returncode} (101 = panic)"


def test_verbose_adds_the_eigen_solves(ffr_bin, tmp_path):
    mesh = ffr.REPO / "meshes" / "beam_tet10.msh"
    plain = ffr.run(ffr_bin, mesh, "--no-config", "-n", "2", "-o", tmp_path / "a.ffrb").stdout
    verbose = ffr.run(ffr_bin, mesh, "--no-config", "-n", "2", "-o", tmp_path / "b.ffrb", "-v").stdout
    assert "eigen " not in plain
    line = [x for x in verbose.splitlines() if x.startswith("eigen ")]
    assert len(line) == 1 and "modal: 8 modes" in line[0] and "Sturm passed" in line[0], verbose


LOG_LINE = re.compile(r"^\[\s*(\d+\.\d\d) s\] ([a-z]+): (.+)$")


def _progress_log(stderr: str) -> list[tuple[float, str, str]]:
    """(seconds, phase, message) of the progress lines on stderr."""
    return [(float(m[1]), m[2], m[3]) for m in map(LOG_LINE.match, stderr.splitlines()) if m]


def test_verbose_logs_progress_when_stderr_is_not_a_terminal(ffr_bin, tmp_path):
    """-v with stderr captured (not a terminal): one timestamped line per
    progress message, in time order, in the solver's own words (not a dump of
    the event); none without -v or with -q."""
    mesh = ffr.REPO / "meshes" / "beam_tet10.msh"
    out = tmp_path / "a.ffrb"
    log = _progress_log(ffr.run(ffr_bin, mesh, "--no-config", "-n", "2", "-o", out, "-v").stderr)
    times = [t for t, _, _ in log]
    assert times and times == sorted(times), log
    phases = [p for _, p, _ in log]
    assert phases[0] == "read" and {"assemble", "reduce", "body"} <= set(phases), log
    text = "\n".join(m for _, _, m in log)
    for words in ("modal: factorised K", "modal: Lanczos cycle", "modal: Sturm count at"):
        assert words in text, text
    assert "{" not in text, text
    modes = _progress_log(ffr.run(ffr_bin, "modes", mesh, "-n", "2", "-v").stderr)
    assert [p for _, p, _ in modes] == ["eigen"] * len(modes) and len(modes) >= 3, modes
    assert any(m.startswith("Sturm count at") for _, _, m in modes), modes
    for flags in ([], ["-v", "-q"]):
        proc = ffr.run(ffr_bin, mesh, "--no-config", "-n", "2", "-o", tmp_path / "b.ffrb", *flags)
        assert _progress_log(proc.stderr) == [], proc.stderr

"""The recipe of examples/pendulum/README.md, run as written (in a copy of the
example directory): the main command makes the body, ffr-sim simulates it,
tools/plot_sim.py plots the CSV; the results are what the README says."""

import re
import shlex
import shutil
import subprocess
import sys

import numpy as np
import pytest

import ffr
from test_body_helpers import Body

README = ffr.REPO / "examples" / "pendulum" / "README.md"


def _commands():
    """The shell lines of the README's sh block (continuations joined, comments dropped)."""
    block = re.search(r"```sh\n(.*?)```", README.read_text(), re.S).group(1)
    lines = block.replace("\\\n", " ").splitlines()
    return [shlex.split(x) for x in lines if x.strip() and not x.lstrip().startswith("#")]


def _local(argv, ffr_bin):
    """`cargo run --release --bin X --` → the built binary X; the venv python → this python."""
    if argv[:2] == ["cargo", "run"]:
        name = argv[argv.index("--bin") + 1]
        return [str(ffr_bin.parent / name), *argv[argv.index("--") + 1:]]
    if argv[0].endswith("/python"):
        return [sys.executable, *argv[1:]]
    raise AssertionError(f"unexpected command in the README: {argv}")


def test_readme_recipe(ffr_bin, tmp_path):
    cmds = _commands()
    assert len(cmds) == 3, cmds
    assert cmds[0][cmds[0].index("--") + 1:] == ["meshes/beam_tet10.msh", "--config", "examples/pendulum/beam.toml",
                                                 "-o", "examples/pendulum/beam.ffrb"], "step 1 is the main command"
    (tmp_path / "examples").mkdir()
    shutil.copytree(README.parent, tmp_path / "examples" / "pendulum",
                    ignore=shutil.ignore_patterns("*.ffrb", "*.csv", "*.png", "*.msh"))
    (tmp_path / "meshes").symlink_to(ffr.REPO / "meshes")
    (tmp_path / "tools").symlink_to(ffr.REPO / "tools")
    for argv in cmds:
        proc = subprocess.run(_local(argv, ffr_bin), cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0 and "panicked" not in proc.stderr, f"{argv}:\n{proc.stderr}"
    d = tmp_path / "examples" / "pendulum"
    body = Body(d / "beam.ffrb")
    assert body.m == 8 and "modes/full" in body.tensors and body.doc["damping"]["kind"] == "uniform"
    csv = d / "pendulum.csv"
    names = csv.read_text().splitlines()[0].split(",")
    data = dict(zip(names, np.loadtxt(csv, delimiter=",", skiprows=1).T))
    t, angle = data["t"], data["hinge.angle"]
    # released horizontally: vertical at t ≈ 0.48 s, the other horizontal (angle π) at t ≈ 0.96 s
    assert abs(angle.max() - np.pi) < 0.02
    assert t[np.argmax(angle)] == pytest.approx(0.96, abs=0.03)
    first = t < t[np.argmax(angle)]
    assert t[first][np.argmin(np.abs(angle[first] - np.pi / 2))] == pytest.approx(0.48, abs=0.03)
    total = data["total"]
    scale = np.abs(data["kinetic"]).max()
    assert np.all(np.diff(total) <= 1e-6 * scale), "the total energy must not grow"
    assert (d / "pendulum.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (d / "pendulum.msh").stat().st_size > 0

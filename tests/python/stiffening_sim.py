"""Helpers of the stiffening simulations (no tests here): run a scenario
through ffr-sim, read its CSV as columns, and classify a body's modes by
the direction they move in."""

from __future__ import annotations

import numpy as np

from test_body_helpers import Body
from test_sim_cli import read_csv, sim


def run(sim_bin, path, text: str, *, stiffened: dict[str, bool], allow_failure: bool = False):
    """Writes ``text`` to ``path``, runs ffr-sim on it; returns (columns,
    the completed process). A failure raises unless ``allow_failure``.
    ``stiffened``: body name → whether ffr-sim must report it stiffened."""
    path.write_text(text)
    proc = sim(sim_bin, path, cwd=path.parent)
    assert "panicked" not in proc.stderr, proc.stderr
    if proc.returncode != 0 and not allow_failure:
        raise AssertionError(f"ffr-sim {path.name} exited {proc.returncode}:\n{proc.stderr}")
    for name, on in stiffened.items():
        line = [ln for ln in proc.stderr.splitlines() if ln.startswith(f"body '{name}': ")]
        assert line, f"ffr-sim does not say whether body '{name}' is stiffened:\n{proc.stderr}"
        said = line[0].split(": ", 1)[1]
        assert said.startswith("stiffened") == on, f"body '{name}': {said!r}, expected stiffened = {on}"
    csv = path.parent / "out.csv"
    if not csv.exists():
        return {}, proc
    head, rows = read_csv(csv)
    rows = np.atleast_2d(rows)
    return {h: rows[:, i] for i, h in enumerate(head)}, proc


def body_key(stiffening: bool) -> str:
    """The scenario body line: `stiffening = true` (the default, stated so
    that a body file without the tensors is an error) or `false`."""
    return f"stiffening = {str(stiffening).lower()}"


def mode_directions(body: Body) -> list[str]:
    """'x', 'y' or 'z': the body axis of each mode's largest nodal
    displacement component (full modes, body axes)."""
    phi = body["modes/full"]  # (n, 3, m)
    big = np.abs(phi).max(axis=0)  # (3, m)
    return ["xyz"[int(np.argmax(big[:, k]))] for k in range(phi.shape[2])]


def modal(cols, body: str, modes) -> np.ndarray:
    """Modal coordinate histories (len(modes) × samples), modes 0-based."""
    return np.array([cols[f"{body}.q{k + 1}"] for k in modes])

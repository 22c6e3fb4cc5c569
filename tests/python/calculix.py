"""Writing a CalculiX (ccx) *FREQUENCY job from a gmsh mesh and reading its
eigenvalues.

Node orders: CalculiX uses Abaqus' element node numbering. The corners agree
with gmsh for every kind used here; the midside nodes are listed edge by
edge in a different order. ``CCX_ORDER[kind][k]`` is the gmsh local index of
the node that CalculiX expects at position k; it is derived below from the
Abaqus edge lists and gmsh's edge table (meshgen.GMSH_EDGES), so both tables
are spelled out once:

* C3D10: midside nodes on edges 1-2, 2-3, 3-1, 1-4, 2-4, 3-4
  → gmsh [0,1,2,3, 4,5,6,7,9,8]  (gmsh lists 3-2 before 3-1);
* C3D15: 1-2, 2-3, 3-1, 4-5, 5-6, 6-4, 1-4, 2-5, 3-6
  → gmsh [0..5, 6,9,7, 12,14,13, 8,10,11];
* C3D20: 1-2, 2-3, 3-4, 4-1, 5-6, 6-7, 7-8, 8-5, 1-5, 2-6, 3-7, 4-8
  → gmsh [0..7, 8,11,13,9, 16,18,19,17, 10,12,14,15].
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np

import meshgen

CCX_TYPE = {"tet4": "C3D4", "tet10": "C3D10", "hex8": "C3D8", "hex20": "C3D20",
            "wedge6": "C3D6", "wedge15": "C3D15"}

# Abaqus/CalculiX midside nodes as the corner pairs (0-based) they sit between.
_ABAQUS_EDGES = {
    "tet10": [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)],
    "wedge15": [(0, 1), (1, 2), (2, 0), (3, 4), (4, 5), (5, 3), (0, 3), (1, 4), (2, 5)],
    "hex20": [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
              (0, 4), (1, 5), (2, 6), (3, 7)],
}
_CORNERS = {"tet4": 4, "tet10": 4, "hex8": 8, "hex20": 8, "wedge6": 6, "wedge15": 6}


def _ccx_order(kind: str) -> list[int]:
    nc = _CORNERS[kind]
    order = list(range(nc))
    if kind in _ABAQUS_EDGES:
        gm = {frozenset(e): nc + j for j, e in enumerate(meshgen.GMSH_EDGES[kind])}
        order += [gm[frozenset(e)] for e in _ABAQUS_EDGES[kind]]
    return order


CCX_ORDER = {k: _ccx_order(k) for k in CCX_TYPE}
assert CCX_ORDER["tet10"] == [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]
assert CCX_ORDER["wedge15"] == [0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11]
assert CCX_ORDER["hex20"] == list(range(8)) + [8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15]


def available() -> bool:
    return shutil.which("ccx") is not None


def _lines(values, per_line: int = 8):
    values = list(values)
    for i in range(0, len(values), per_line):
        yield ", ".join(str(v) for v in values[i:i + per_line])


def write_inp(path, coords, elements, fixed, E, nu, rho, modes: int) -> Path:
    """A *FREQUENCY job: the mesh, one material, `fixed` nodes clamped (all 3 DOFs)."""
    path = Path(path)
    used = sorted({int(t) for _, conn in elements for t in conn.ravel()})
    out = ["*HEADING", "ffr-reduce cross-check", "*NODE, NSET=NALL"]
    out += [f"{t}, {coords[t][0]:.17g}, {coords[t][1]:.17g}, {coords[t][2]:.17g}" for t in used]
    eid = 0
    for kind, conn in elements:
        out.append(f"*ELEMENT, TYPE={CCX_TYPE[kind]}, ELSET=EALL")
        order = CCX_ORDER[kind]
        for e in conn:
            eid += 1
            nodes = [str(int(e[i])) for i in order]
            # at most 16 entries per line; a trailing comma continues the record
            out.append(f"{eid}, " + ", ".join(nodes[:10]) + ("," if len(nodes) > 10 else ""))
            if len(nodes) > 10:
                out.append(", ".join(nodes[10:]))
    if fixed:
        out.append("*NSET, NSET=NFIX")
        out += list(_lines(sorted(fixed)))
        out += ["*BOUNDARY", "NFIX, 1, 3"]
    out += ["*MATERIAL, NAME=MAT", "*ELASTIC", f"{E:.17g}, {nu:.17g}", "*DENSITY", f"{rho:.17g}",
            "*SOLID SECTION, ELSET=EALL, MATERIAL=MAT",
            "*STEP", "*FREQUENCY", f"{modes}", "*END STEP"]
    path.write_text("\n".join(out) + "\n")
    return path


_ROW = re.compile(r"^\s*(\d+)\s+([-+0-9.Ee]+)\s+([-+0-9.Ee]+)\s+([-+0-9.Ee]+)\s+([-+0-9.Ee]+)\s*$")


def parse_eigenvalues(dat_text: str) -> np.ndarray:
    """Eigenvalues λ = ω² (rad²/s²) of the first EIGENVALUE OUTPUT table of a .dat file."""
    lines = dat_text.splitlines()
    try:
        start = next(i for i, l in enumerate(lines) if "E I G E N V A L U E   O U T P U T" in l)
    except StopIteration:
        raise ValueError("no eigenvalue table in the .dat file") from None
    vals = []
    for l in lines[start + 1:]:
        m = _ROW.match(l)
        if m:
            vals.append(float(m.group(2)))
        elif vals and l.strip():
            break
    if not vals:
        raise ValueError("empty eigenvalue table")
    return np.array(vals)


def run(workdir, job: str = "job", timeout: float = 300) -> np.ndarray:
    """Run `ccx -i job` in workdir; returns the eigenvalues."""
    workdir = Path(workdir)
    proc = subprocess.run(["ccx", "-i", job], cwd=workdir, capture_output=True, text=True,
                          timeout=timeout, env=dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1"))
    dat = workdir / f"{job}.dat"
    if proc.returncode != 0 or not dat.exists() or "*ERROR" in proc.stdout:
        raise RuntimeError(f"ccx failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-2000:]}")
    return parse_eigenvalues(dat.read_text())

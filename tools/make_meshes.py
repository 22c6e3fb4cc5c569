#!/usr/bin/env python3
"""Regenerate the shipped example meshes in meshes/ (deterministic).

    tools/.venv/bin/python tools/make_meshes.py            # rewrite meshes/*.msh
    tools/.venv/bin/python tools/make_meshes.py --check    # compare, write nothing
    tools/.venv/bin/python tools/make_meshes.py --all DIR  # also box and cylinder

The geometry lives in tests/python/meshgen.py (the tests build their other
meshes from the same functions):

* beam_tet10.msh — the 1 × 0.1 × 0.05 m beam, tet10, mesh size 0.025;
  physical groups: volume 'beam', surfaces 'fixed' (x = 0) and 'tip' (x = 1).
* bracket_tet10.msh — an L-bracket with a fillet and two holes (OCC), tet10
  with midside nodes on the curved faces, mesh size 0.01; groups: volume
  'bracket', surfaces 'hole' (Ø16 mm through the upright), 'bolt' (Ø12 mm
  through the base) and 'mount' (the bottom face z = 0).

With --all, DIR also receives box_hex8.msh (0.3 × 0.2 × 0.1 m box at
(0.1, −0.2, 0.3)) and cylinder_tet10.msh (R 0.05 m, L 0.2 m), the solids of
the mass-property tests.
"""

import argparse
import filecmp
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))

import meshgen  # noqa: E402

SHIPPED = {
    "beam_tet10.msh": lambda p: meshgen.beam(p, "tet10", size=0.025),
    "bracket_tet10.msh": lambda p: meshgen.bracket(p, "tet10", size=0.01),
}
EXTRA = {
    "box_hex8.msh": lambda p: meshgen.block(p, "hex8", dims=(0.3, 0.2, 0.1),
                                            origin=(0.1, -0.2, 0.3), divisions=(6, 4, 2),
                                            groups=("box", None, None)),
    "cylinder_tet10.msh": lambda p: meshgen.cylinder(p, "tet10", 0.05, 0.2, size=0.02),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=ROOT / "meshes", help="output directory (default: meshes/)")
    ap.add_argument("--check", action="store_true", help="regenerate in a temporary directory and compare")
    ap.add_argument("--all", type=Path, metavar="DIR", help="also write the box and cylinder to DIR")
    a = ap.parse_args()
    if a.check:
        with tempfile.TemporaryDirectory() as tmp:
            bad = []
            for name, make in SHIPPED.items():
                make(Path(tmp) / name)
                if not filecmp.cmp(Path(tmp) / name, a.out / name, shallow=False):
                    bad.append(name)
            for name in bad:
                print(f"{a.out / name} differs from a fresh generation")
            print("ok" if not bad else "shipped meshes are out of date")
            return 1 if bad else 0
    for name, make in SHIPPED.items():
        print(make(a.out / name))
    if a.all:
        for name, make in EXTRA.items():
            print(make(a.all / name))
    return 0


if __name__ == "__main__":
    sys.exit(main())

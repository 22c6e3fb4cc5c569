"""The example meshes in meshes/ are reproducible and readable.

tools/make_meshes.py regenerates them from tests/python/meshgen.py with the
pinned gmsh; a fresh generation must give the shipped bytes, and `info`
must see the documented physical groups.
"""

import importlib.util
from pathlib import Path

import pytest

import ffr

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("make_meshes", ROOT / "tools" / "make_meshes.py")
make_meshes = importlib.util.module_from_spec(spec)
spec.loader.exec_module(make_meshes)

GROUPS = {
    "beam_tet10.msh": {(3, "beam"), (2, "fixed"), (2, "tip")},
    "bracket_tet10.msh": {(3, "bracket"), (2, "hole"), (2, "bolt"), (2, "mount")},
}


@pytest.mark.parametrize("name", sorted(make_meshes.SHIPPED))
def test_shipped_mesh_is_reproducible(name, tmp_path):
    fresh = make_meshes.SHIPPED[name](tmp_path / name)
    assert fresh.read_bytes() == (ROOT / "meshes" / name).read_bytes(), \
        f"meshes/{name} is not what tools/make_meshes.py generates; rerun it"


@pytest.mark.parametrize("name", sorted(GROUPS))
def test_shipped_mesh_info(name, ffr_bin):
    got = ffr.info(ffr_bin, ROOT / "meshes" / name)
    assert set(got["elements"]) == {"tet10"}
    assert got["nodes"] <= 5000
    assert GROUPS[name] <= {(g["dim"], g["name"]) for g in got["groups"]}

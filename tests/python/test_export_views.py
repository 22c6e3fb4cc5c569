"""Mode-shape views: the `.msh` export opens in gmsh (Python API) with one
view per mode holding the stored mode shapes; the `.vtu` export reads with
meshio (VTK node order, cell types, one vector per mode). Both in mesh
coordinates by default (overlaying the source mesh) and in the body frame
with --frame body. Without full modes both exports fail cleanly."""

import meshio
import numpy as np
import pytest

import gmsh

import ffr
import meshgen
from test_body_helpers import Body, reduce_body, write_body

# VTK node order of gmsh's tet10 (src/fem/element/tet.rs TET10_TO_VTK): vtk[i] = gmsh[perm[i]]
TET10_TO_VTK = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]


@pytest.fixture(scope="module")
def body(meshes):
    mesh = meshgen.beam(meshes / "views_beam.msh", "tet10", size=0.05)
    # write_body: an arbitrary rotated body frame (the main command gives mean axes or
    # interface-based frames), so that the export's frame transformation is exercised.
    path = write_body(mesh, meshes / "views_beam.ffrb", "--frame", "rotated", "--modes", "4")
    return mesh, path, Body(path)


def _mesh_frame(b: Body):
    """Positions and modes in mesh coordinates: x = o + Aᵀ x̄, u = Aᵀ ū."""
    A, o = b.axes, b.origin
    x = b.x @ A + o
    u = np.einsum("ck,ncm->nkm", A, b["modes/full"])
    return x, u


@pytest.mark.parametrize("frame", ["mesh", "body"])
def test_msh_opens_in_gmsh_with_one_view_per_mode(body, frame, ffr_bin, tmp_path):
    mesh, path, b = body
    out = tmp_path / f"modes_{frame}.msh"
    ffr.run(ffr_bin, "export", path, "--to", "msh", "-o", out, "--frame", frame)
    x, u = _mesh_frame(b) if frame == "mesh" else (b.x, b["modes/full"])
    coords, elements = meshgen.read_msh(mesh)
    with meshgen.session("views"):
        gmsh.open(str(out))
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        pos = dict(zip(map(int, tags), np.asarray(xyz).reshape(-1, 3)))
        got = np.array([pos[int(t)] for t in b.tags])
        np.testing.assert_allclose(got, x, rtol=0, atol=1e-15 * np.abs(x).max() + 1e-300)
        if frame == "mesh":
            src = np.array([coords[int(t)] for t in b.tags])
            np.testing.assert_allclose(got, src, rtol=0, atol=1e-13)
        etypes, _, enodes = gmsh.model.mesh.getElements(3)
        assert list(etypes) == [11]
        np.testing.assert_array_equal(np.asarray(enodes[0]).reshape(-1, 10), elements[0][1])
        views = gmsh.view.getTags()
        assert len(views) == b.m
        for j, v in enumerate(views):
            name = gmsh.option.getString(f"View[{gmsh.view.getIndex(v)}].Name")
            assert name.startswith(f"mode {j + 1} (") and name.endswith(" Hz)")
            kind, ntags, data, _, ncomp = gmsh.view.getModelData(v, 0)
            assert kind == "NodeData" and ncomp == 3
            d = dict(zip(map(int, ntags), (np.asarray(row) for row in data)))
            np.testing.assert_allclose(np.array([d[int(t)] for t in b.tags]), u[:, :, j], rtol=0,
                                       atol=1e-15 * np.abs(u).max())


def test_vtu_reads_with_meshio(body, ffr_bin, tmp_path):
    mesh, path, b = body
    out = tmp_path / "modes.vtu"
    ffr.run(ffr_bin, "export", path, "--to", "vtu", "-o", out)
    v = meshio.read(out)
    x, u = _mesh_frame(b)
    np.testing.assert_allclose(v.points, x, rtol=0, atol=1e-15 * np.abs(x).max())
    assert [c.type for c in v.cells] == ["tetra10"]
    conn = b["mesh/elements/tet10/connectivity"]
    np.testing.assert_array_equal(v.cells[0].data, conn[:, TET10_TO_VTK])
    for j in range(b.m):
        np.testing.assert_array_equal(v.point_data[f"mode_{j + 1}"], u[:, :, j])
    np.testing.assert_array_equal(v.point_data["gmsh_node_tag"], b.tags)
    np.testing.assert_array_equal(v.cell_data["gmsh_element_tag"][0], b["mesh/elements/tet10/tags"])


def test_views_need_full_modes(meshes, ffr_bin, tmp_path):
    mesh = meshgen.beam(meshes / "views_small.msh", "hex8", divisions=(4, 1, 1))
    path = reduce_body(mesh, tmp_path / "small.ffrb", "-n", "2", full_modes=False)
    for fmt in ("msh", "vtu"):
        out = tmp_path / f"x.{fmt}"
        proc = ffr.run(ffr_bin, "export", path, "--to", fmt, "-o", out, check=False)
        assert proc.returncode != 0 and "--store-full-modes" in proc.stderr, proc.stderr
        assert not out.exists()

"""The export contract of `ffr-reduce assemble --export-mtx` and `info --json`.

* K.mtx, M.mtx: 3n × 3n, `%%MatrixMarket matrix coordinate real symmetric`,
  lower triangle only, 1-based; Ms.mtx: n × n.
* nodes.txt: one gmsh node tag per line, in node order = the file order of
  the nodes that volume elements use (others are dropped and counted).
* info: the documented JSON keys, SI units, steel by default.
"""

import json
import re

import numpy as np
import pytest

import gmsh

import ffr
import meshgen


def _ascii41_node_order(path):
    """Node tags in the order of the $Nodes section of an ASCII MSH 4.1 file."""
    lines = iter(open(path).read().split("$Nodes\n", 1)[1].splitlines())
    nblocks, _, _, _ = map(int, next(lines).split())
    order = []
    for _ in range(nblocks):
        _, _, param, n = map(int, next(lines).split())
        order += [int(next(lines)) for _ in range(n)]
        for _ in range(n):
            next(lines)
    return order


@pytest.fixture(scope="module")
def shuffled(meshes):
    """A tet10 beam whose node tags are shuffled (file order ≠ tag order),
    plus one node used by no volume element (a physical point far away)."""
    src = meshgen.beam(meshes / "contract_src.msh", "tet10", size=0.05)
    dst = meshes / "contract_shuffled.msh"
    with meshgen.session("shuffle"):
        gmsh.open(str(src))
        tags, _, _ = gmsh.model.mesh.getNodes()
        new = np.random.default_rng(7).permutation(len(tags)) + 1
        gmsh.model.mesh.renumberNodes(list(map(int, tags)), list(map(int, new)))
        e = gmsh.model.addDiscreteEntity(0)
        extra = len(tags) + 5
        gmsh.model.mesh.addNodes(0, e, [extra], [5.0, 5.0, 5.0])
        gmsh.model.mesh.addElements(0, e, [15], [[10 ** 6]], [[extra]])
        gmsh.model.setPhysicalName(0, gmsh.model.addPhysicalGroup(0, [e]), "probe")
        meshgen.save(dst)
    return dst, extra


def test_matrix_market_files(shuffled, meshes, ffr_bin):
    path, _ = shuffled
    out = ffr.assemble(ffr_bin, path, meshes / "contract_out")
    n = len(out.tags)
    for name, dim in (("K", 3 * n), ("M", 3 * n), ("Ms", n)):
        text = (out.dir / f"{name}.mtx").read_text()
        lines = [l for l in text.splitlines() if l.strip()]
        assert lines[0].split() == ["%%MatrixMarket", "matrix", "coordinate", "real", "symmetric"], \
            f"{name}.mtx header: {lines[0]!r}"
        body = [l for l in lines[1:] if not l.startswith("%")]
        rows, cols, nnz = map(int, body[0].split())
        assert (rows, cols) == (dim, dim), f"{name}.mtx is {rows}×{cols}, expected {dim}×{dim}"
        assert nnz == len(body) - 1, f"{name}.mtx announces {nnz} entries, has {len(body) - 1}"
        ij = np.array([l.split()[:2] for l in body[1:]], dtype=np.int64)
        assert ij.min() >= 1 and ij.max() <= dim, f"{name}.mtx indices are not 1-based within 1..{dim}"
        assert np.all(ij[:, 0] >= ij[:, 1]), f"{name}.mtx stores entries above the diagonal"
        assert len({tuple(r) for r in ij}) == len(ij), f"{name}.mtx repeats entries"
        diag = {i for i, j in ij if i == j}
        assert len(diag) == dim, f"{name}.mtx lacks diagonal entries"


def test_node_order_is_file_order_of_used_nodes(shuffled, meshes, ffr_bin):
    path, extra = shuffled
    out = ffr.assemble(ffr_bin, path, meshes / "contract_order")
    file_order = _ascii41_node_order(path)
    assert file_order != sorted(file_order), "test mesh should have shuffled tags"
    _, elements = meshgen.read_msh(path)
    used = {int(t) for _, c in elements for t in c.ravel()}
    expected = [t for t in file_order if t in used]
    assert extra not in out.tags, "a node used by no volume element was kept"
    assert list(out.tags) == expected, "nodes.txt is not the file order of the used nodes"
    got = ffr.info(ffr_bin, path)
    assert got["nodes"] == len(expected)
    assert got["dropped_nodes"] == 1


def test_info_json_keys_and_defaults(shuffled, ffr_bin):
    path, _ = shuffled
    got = ffr.info(ffr_bin, path)
    for key in ("file", "nodes", "dropped_nodes", "elements", "groups", "bounding_box",
                "volume", "mass", "center_of_mass", "inertia", "materials"):
        assert key in got, f"info --json lacks '{key}'"
    assert got["elements"].get("tet10", 0) > 0
    assert set(got["elements"]) <= set(meshgen.KINDS), got["elements"]
    names = {(g["dim"], g["name"]) for g in got["groups"]}
    assert {(3, "beam"), (2, "fixed"), (2, "tip"), (0, "probe")} <= names, names
    fixed = next(g for g in got["groups"] if g["name"] == "fixed")
    assert fixed["nodes"] == len(meshgen.group_nodes(path, "fixed"))
    assert fixed["elements"] > 0
    np.testing.assert_allclose(got["bounding_box"]["min"], [0, 0, 0], atol=1e-15)
    np.testing.assert_allclose(got["bounding_box"]["max"], [1, 0.1, 0.05], rtol=1e-15)
    assert got["volume"] == pytest.approx(0.005, rel=1e-12)
    assert got["mass"] == pytest.approx(7850 * 0.005, rel=1e-12), "default density is not steel"
    text = json.dumps(got["materials"])
    assert re.search(r"2\.1e\+?11|210000000000", text) and "7850" in text, \
        f"materials do not show the steel default: {text}"


def test_info_human_output(shuffled, ffr_bin):
    path, _ = shuffled
    proc = ffr.run(ffr_bin, "info", path)
    assert proc.stdout.strip(), "info without --json printed nothing"
    assert "tet10" in proc.stdout


def test_material_options_scale_matrices(meshes, ffr_bin):
    path = meshgen.beam(meshes / "contract_mat.msh", "hex8", divisions=(4, 1, 1))
    a = ffr.assemble(ffr_bin, path, meshes / "contract_mat_a")
    b = ffr.assemble(ffr_bin, path, meshes / "contract_mat_b",
                     *ffr.material_opts(E=2 * 210e9, nu=0.3, rho=2 * 7850.0))
    assert ffr.rel_fro(b.K, 2 * a.K) <= 1e-14
    assert ffr.rel_fro(b.M, 2 * a.M) <= 1e-14
    # per-group material overrides the default for the elements of that group
    c = ffr.assemble(ffr_bin, path, meshes / "contract_mat_c",
                     "--material", f"beam={2 * 210e9!r},0.3,{2 * 7850.0!r}")
    assert ffr.rel_fro(c.K, 2 * a.K) <= 1e-14
    assert ffr.rel_fro(c.M, 2 * a.M) <= 1e-14

"""The same mesh in MSH 2.2 / 4.1, ASCII / binary gives byte-identical exports.

gmsh writes ASCII coordinates with 16 significant digits, which does not
always round-trip a double. So every variant is written by gmsh from one
canonical ASCII 4.1 file read back in: then all variants hold the same
doubles (a 16-digit decimal read and printed again is stable), and any
difference in K.mtx / M.mtx / Ms.mtx / nodes.txt / info is the reader's.

The exports name their source mesh in a comment line, so each variant is
stored as `mesh.msh` in a directory of its own and read by that relative
name from inside it: the files must then be identical byte for byte.
"""

import json

import pytest

import ffr
import meshgen

VARIANTS = [(2.2, False), (2.2, True), (4.1, False), (4.1, True)]

MESHES = {
    "bracket-tet10": lambda p: meshgen.bracket(p, "tet10", size=0.015),
    "beam-hex20": lambda p: meshgen.beam(p, "hex20", divisions=(6, 2, 1)),
    "beam-wedge15": lambda p: meshgen.beam(p, "wedge15", size=0.05, divisions=(5, 1, 1)),
    "beam-hex27": lambda p: meshgen.beam(p, "hex27", divisions=(3, 1, 1)),
}


@pytest.fixture(scope="module", params=sorted(MESHES))
def variants(request, meshes):
    name = request.param
    raw = MESHES[name](meshes / f"enc_{name}_raw.msh")
    canonical = meshgen.convert(raw, meshes / f"enc_{name}_canonical.msh", 4.1, False)
    files = {}
    for version, binary in VARIANTS:
        tag = f"{version}-{'bin' if binary else 'ascii'}"
        files[tag] = meshgen.convert(canonical, meshes / f"enc_{name}_{tag}" / "mesh.msh",
                                     version, binary)
    return name, files


def test_exports_are_byte_identical(variants, ffr_bin):
    name, files = variants
    outs = {}
    for tag, path in files.items():
        ffr.run(ffr_bin, "assemble", path.name, "--export-mtx", "out", cwd=path.parent)
        outs[tag] = path.parent / "out"
    ref_tag = "4.1-ascii"
    for fname in ("nodes.txt", "K.mtx", "M.mtx", "Ms.mtx"):
        want = (outs[ref_tag] / fname).read_bytes()
        for tag, out in outs.items():
            got = (out / fname).read_bytes()
            assert got == want, f"{name}: {fname} from MSH {tag} differs from MSH {ref_tag}"


def test_info_is_identical(variants, ffr_bin):
    name, files = variants
    infos = {}
    for tag, path in files.items():
        infos[tag] = json.loads(ffr.run(ffr_bin, "info", path.name, "--json", cwd=path.parent).stdout)
    for tag, d in infos.items():
        assert d == infos["4.1-ascii"], f"{name}: info of MSH {tag} differs from MSH 4.1 ASCII"


def test_matrices_agree_with_an_absolute_path(variants, ffr_bin, tmp_path):
    """Only the provenance comment may depend on how the mesh is named."""
    name, files = variants
    path = files["2.2-bin"]
    ffr.run(ffr_bin, "assemble", path.resolve(), "--export-mtx", tmp_path / "abs")
    for fname in ("K.mtx", "M.mtx", "Ms.mtx"):
        strip = lambda p: [l for l in p.read_text().splitlines() if not l.startswith("% ")]
        assert strip(tmp_path / "abs" / fname) == strip(files["4.1-ascii"].parent / "out" / fname), \
            f"{name}: {fname} data depends on the mesh path"


def test_repeated_runs_are_deterministic(variants, ffr_bin):
    """Parallel assembly must not change the result from run to run."""
    name, files = variants
    path = files["4.1-bin"]
    a, b = path.parent / "det_a", path.parent / "det_b"
    ffr.run(ffr_bin, "assemble", path.name, "--export-mtx", a.name, cwd=path.parent)
    ffr.run(ffr_bin, "assemble", path.name, "--export-mtx", b.name, cwd=path.parent)
    for fname in ("K.mtx", "M.mtx", "Ms.mtx"):
        assert (a / fname).read_bytes() == (b / fname).read_bytes(), f"{name}: {fname} differs between runs"

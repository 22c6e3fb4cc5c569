"""The same mesh in MSH 2.2 / 4.1, ASCII / binary gives byte-identical exports.

gmsh writes ASCII coordinates with 16 significant digits, which does not
always round-trip a double. So every variant is written by gmsh from one
canonical ASCII 4.1 file read back in: then all variants hold the same
doubles (a 16-digit decimal read and printed again is stable), and any
difference in K.mtx / M.mtx / Ms.mtx / nodes.txt / info is the reader's.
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
        files[tag] = meshgen.convert(canonical, meshes / f"enc_{name}_{tag}.msh", version, binary)
    return name, files


def test_exports_are_byte_identical(variants, meshes, ffr_bin):
    name, files = variants
    outs = {}
    for tag, path in files.items():
        out = meshes / f"enc_{name}_{tag}_out"
        ffr.run(ffr_bin, "assemble", path, "--export-mtx", out)
        outs[tag] = out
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
        d = json.loads(ffr.run(ffr_bin, "info", path, "--json").stdout)
        d.pop("file", None)
        infos[tag] = d
    for tag, d in infos.items():
        assert d == infos["4.1-ascii"], f"{name}: info of MSH {tag} differs from MSH 4.1 ASCII"


def test_repeated_runs_are_deterministic(variants, meshes, ffr_bin):
    """Parallel assembly must not change the result from run to run."""
    name, files = variants
    path = files["4.1-bin"]
    a, b = meshes / f"enc_{name}_det_a", meshes / f"enc_{name}_det_b"
    ffr.run(ffr_bin, "assemble", path, "--export-mtx", a)
    ffr.run(ffr_bin, "assemble", path, "--export-mtx", b)
    for fname in ("K.mtx", "M.mtx", "Ms.mtx"):
        assert (a / fname).read_bytes() == (b / fname).read_bytes(), f"{name}: {fname} differs between runs"

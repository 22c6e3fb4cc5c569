"""Bad input: a clear error, never a panic.

Every malformed mesh must make both `info` and `assemble` exit non-zero with
a message on stderr that names the file, the place (line for ASCII, byte
offset for binary data) and what was expected — and no Rust panic message
or backtrace. `assemble` must not leave partial or temporary files behind.
"""

import re

import pytest

import ffr
import meshgen

TET = """$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
{nnodes}
1 0 0 0
2 1 0 0
3 0 1 0
4 0 0 1
{extra}$EndNodes
$Elements
1
{element}
$EndElements
"""


def tet22(element="1 4 2 1 1 1 2 3 4", extra="", nnodes=4):
    return TET.format(element=element, extra=extra, nnodes=nnodes)


def _truncated(meshes, binary):
    src = meshgen.beam(meshes / f"err_src_{binary}.msh", "tet10", size=0.05, binary=binary)
    data = src.read_bytes()
    cut = data.find(b"$Elements") + (len(data) - data.find(b"$Elements")) // 2
    return data[:cut]


# name: (content or callable(meshes) -> bytes, words that must appear in stderr, needs a location)
CASES = {
    "empty": (b"", ["$MeshFormat"], False),
    "not-a-mesh": (b"solid cube\n  facet normal 0 0 1\nendsolid\n", ["$MeshFormat"], True),
    "binary-garbage": (bytes(range(256)) * 4, ["$MeshFormat"], True),
    "version-3": (tet22().replace("2.2 0 8", "3.0 0 8").encode(), ["2.2", "4.1"], True),
    "unknown-element-type": (tet22("1 99 2 1 1 1 2 3 4").encode(), ["99", "expected"], True),
    "missing-node": (tet22("1 4 2 1 1 1 2 3 7").encode(), ["7", "node"], True),
    "bad-number": (tet22().replace("2 1 0 0", "2 1 zero 0").encode(), ["zero", "expected"], True),
    "too-few-nodes": (tet22(nnodes=5).encode(), ["5", ("expected", "announced")], True),
    "truncated-ascii-4.1": (lambda m: _truncated(m, False), [("expected", "truncated")], True),
    "truncated-binary-4.1": (lambda m: _truncated(m, True), [("expected", "truncated")], True),
    "only-pyramids": (tet22("1 7 2 1 1 1 2 3 4 5", extra="5 0.2 0.2 0.2\n", nnodes=5).encode(),
                      ["pyramid"], False),
}

PANIC = re.compile(r"panicked at|stack backtrace|RUST_BACKTRACE|thread '.*' panicked", re.I)


def _assert_clean_failure(proc, path, words, located, what):
    assert proc.returncode != 0, f"{what}: exit code 0 for a bad mesh\nstdout: {proc.stdout}"
    assert proc.returncode != 101, f"{what}: exit code 101 (a Rust panic)\n{proc.stderr}"
    err = proc.stderr
    assert not PANIC.search(err), f"{what}: panic output on stderr:\n{err}"
    assert path.name in err, f"{what}: stderr does not name the file {path.name}:\n{err}"
    for w in words:  # a word, or a tuple of alternatives
        alts = (w,) if isinstance(w, str) else w
        assert any(a.lower() in err.lower() for a in alts), \
            f"{what}: stderr does not mention {' or '.join(map(repr, alts))}:\n{err}"
    if located:
        loc = re.escape(path.name) + r"(:\d+| \(byte offset \d+\)|.*line \d+|.*byte offset \d+)"
        assert re.search(loc, err), f"{what}: stderr gives no line or byte offset:\n{err}"


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("command", ["info", "assemble"])
def test_malformed_mesh(name, command, meshes, ffr_bin, tmp_path):
    content, words, located = CASES[name]
    data = content(meshes) if callable(content) else content
    path = tmp_path / f"bad_{name}.msh"
    path.write_bytes(data)
    out = tmp_path / "out"
    args = ["info", path] if command == "info" else ["assemble", path, "--export-mtx", out]
    proc = ffr.run(ffr_bin, *args, check=False)
    _assert_clean_failure(proc, path, words, located, f"{command} {name}")
    if command == "assemble":
        assert not out.exists() or not any(out.iterdir()), \
            f"assemble {name} left files behind: {sorted(p.name for p in out.iterdir())}"


@pytest.mark.parametrize("command", ["info", "assemble"])
def test_inverted_tet(command, ffr_bin, tmp_path):
    path = tmp_path / "inverted.msh"
    path.write_text(tet22("17 4 2 1 1 1 3 2 4"))
    out = tmp_path / "out"
    args = ["info", path] if command == "info" else ["assemble", path, "--export-mtx", out]
    proc = ffr.run(ffr_bin, *args, check=False)
    _assert_clean_failure(proc, path, ["17"], False, f"{command} inverted tet")
    assert re.search(r"jacobian|inverted|orientation|negative", proc.stderr, re.I), proc.stderr
    if command == "assemble":
        assert not out.exists() or not any(out.iterdir())


def test_missing_file(ffr_bin, tmp_path):
    path = tmp_path / "does_not_exist.msh"
    proc = ffr.run(ffr_bin, "info", path, check=False)
    _assert_clean_failure(proc, path, [], False, "missing file")


def test_good_tet_passes(ffr_bin, tmp_path):
    """The hand-written mesh the error cases are made from is itself valid."""
    path = tmp_path / "good.msh"
    path.write_text(tet22())
    got = ffr.info(ffr_bin, path)
    assert got["volume"] == pytest.approx(1 / 6, rel=1e-14)
    out = ffr.assemble(ffr_bin, path, tmp_path / "out")
    assert out.K.shape == (12, 12)


def test_bad_options(ffr_bin, tmp_path):
    path = tmp_path / "good.msh"
    path.write_text(tet22())
    for args in (["--length-unit", "furlong"], ["--poisson-ratio", "0.5"],
                 ["--youngs-modulus", "-1"], ["--density", "abc"],
                 ["--material", "nogroup"], ["--material", "beam=1,2"]):
        proc = ffr.run(ffr_bin, "assemble", path, "--export-mtx", tmp_path / "o", *args, check=False)
        assert proc.returncode != 0, f"{args} accepted"
        assert not PANIC.search(proc.stderr), proc.stderr
        assert proc.stderr.strip(), f"{args}: no message"


def test_unknown_material_group(ffr_bin, tmp_path):
    path = tmp_path / "good.msh"
    path.write_text(tet22())
    proc = ffr.run(ffr_bin, "assemble", path, "--export-mtx", tmp_path / "o",
                   "--material", "housing=70e9,0.33,2700", check=False)
    assert proc.returncode != 0, "a material for a group the mesh lacks was accepted"
    assert "housing" in proc.stderr and not PANIC.search(proc.stderr)


def test_export_failure_leaves_no_partial_files(meshes, ffr_bin, tmp_path):
    """M.mtx cannot be written (a directory is in the way): the command fails,
    names the file, and leaves no temporary or truncated file behind."""
    path = meshgen.beam(meshes / "err_export.msh", "tet4", size=0.1)
    out = tmp_path / "out"
    out.mkdir()
    (out / "M.mtx").mkdir()
    proc = ffr.run(ffr_bin, "assemble", path, "--export-mtx", out, check=False)
    assert proc.returncode not in (0, 101), proc.stderr
    assert not PANIC.search(proc.stderr), proc.stderr
    assert "M.mtx" in proc.stderr, proc.stderr
    left = sorted(p.name for p in out.iterdir())
    assert set(left) <= {"M.mtx", "K.mtx", "Ms.mtx", "nodes.txt"}, f"temporary files left: {left}"
    for name in ("K.mtx", "Ms.mtx"):
        if (out / name).is_file():  # if written at all, then completely
            ffr.read_mtx(out / name)


@pytest.mark.parametrize("blocked", ["K.mtx", "M.mtx", "Ms.mtx", "nodes.txt"])
def test_failed_export_does_not_mix_with_previous_files(blocked, meshes, ffr_bin, tmp_path):
    """All or nothing: DIR holds a complete export of mesh A; exporting mesh B
    into it fails on one file (`blocked` is a directory). Afterwards every file
    in DIR must still be A's — never B's K next to A's nodes.txt."""
    a = meshgen.beam(meshes / "err_mix_a.msh", "tet4", size=0.1)
    b = meshgen.beam(meshes / "err_mix_b.msh", "tet4", size=0.05)
    out = tmp_path / "out"
    ffr.run(ffr_bin, "assemble", a, "--export-mtx", out)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    (out / blocked).unlink()
    (out / blocked).mkdir()
    proc = ffr.run(ffr_bin, "assemble", b, "--export-mtx", out, check=False)
    assert proc.returncode not in (0, 101) and not PANIC.search(proc.stderr), proc.stderr
    assert blocked in proc.stderr, proc.stderr
    for p in out.iterdir():
        if p.is_file():
            assert p.name in before, f"unexpected file {p.name} left behind"
            assert p.read_bytes() == before[p.name], (
                f"{p.name} was replaced by the failed export of another mesh while "
                f"{blocked} could not be written: DIR now mixes two exports")


def test_export_into_a_file_path(meshes, ffr_bin, tmp_path):
    path = meshgen.beam(meshes / "err_export2.msh", "tet4", size=0.1)
    target = tmp_path / "a_file"
    target.write_text("keep me")
    proc = ffr.run(ffr_bin, "assemble", path, "--export-mtx", target, check=False)
    assert proc.returncode not in (0, 101) and not PANIC.search(proc.stderr), proc.stderr
    assert "a_file" in proc.stderr
    assert target.read_text() == "keep me"


DEFAULT_E = re.compile(r"210000000000|2\.1e\+?11|210e9|210 ?GPa", re.I)


def _help(ffr_bin, *cmd):
    proc = ffr.run(ffr_bin, *cmd, "--help")
    return proc.stdout


def test_help_mentions_units_and_defaults(ffr_bin):
    top = _help(ffr_bin)
    assert "info" in top and "assemble" in top
    for cmd in ("info", "assemble"):
        h = _help(ffr_bin, cmd)
        assert "--length-unit" in h and "mm" in h, f"{cmd} --help: no length unit"
        assert re.search(r"default: m\b|default m\b|\(default\)|\[default: m\]", h), \
            f"{cmd} --help does not say the default length unit is m:\n{h}"
    h = _help(ffr_bin, "assemble")
    assert "--export-mtx" in h
    assert DEFAULT_E.search(h), f"assemble --help lacks the default E:\n{h}"
    assert "0.3" in h and "7850" in h, f"assemble --help lacks the default ν, ρ:\n{h}"
    assert "Pa" in h and re.search(r"kg/m(3|³|\^3)", h), f"assemble --help lacks units:\n{h}"
    assert "--material" in h

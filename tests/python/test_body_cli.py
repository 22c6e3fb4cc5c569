"""`ffr-reduce inspect` and the command-line errors for bad body files;
byte-identical body files from the main command across runs and thread
counts; the json export."""

import json
import struct

import numpy as np
import pytest

import ffr
import meshgen
from test_body_helpers import Body, reduce_body


@pytest.fixture(scope="module")
def body_file(meshes):
    mesh = meshgen.beam(meshes / "cli_beam.msh", "hex8", divisions=(10, 2, 2))
    return mesh, reduce_body(mesh, meshes / "cli_beam.ffrb", *BODY_OPTS, damping=BODY_DAMPING)


BODY_OPTS = ["-n", "5", "--interface", "fixed=rbe2", "--interface", "tip=rbe3"]
BODY_DAMPING = "rayleigh = [0.1, 1e-6]"


def test_inspect_json(body_file, ffr_bin):
    _, path = body_file
    b = Body(path)
    out = json.loads(ffr.run(ffr_bin, "inspect", path, "--json").stdout)
    mass = float(b["invariants/mass"])
    assert out["mass"] == mass
    c = b["invariants/first_moment"] / mass
    np.testing.assert_allclose(out["center_of_mass"], c, rtol=0, atol=1e-15)
    I = b["invariants/second_moment"] - mass * np.outer(c, c)
    np.testing.assert_allclose(out["inertia"], np.trace(I) * np.eye(3) - I, rtol=1e-14, atol=1e-14 * I.max())
    assert out["mode_count"] == 5 and [m["index"] for m in out["modes"]] == [1, 2, 3, 4, 5]
    assert [m["frequency_hz"] for m in out["modes"]] == [m["frequency_hz"] for m in b.doc["modes"]]
    assert [i["name"] for i in out["interfaces"]] == ["fixed", "tip"]
    assert out["damping"] == {"kind": "rayleigh", "alpha": 0.1, "beta": 1e-6}
    assert out["full_modes"]["node_count"] == len(b.tags)
    assert out["format"] == "ffrb" and out["format_version"] == 3
    assert out["content_hash"] == {"algorithm": "blake3", "status": "verified"}


def test_inspect_table(body_file, ffr_bin):
    _, path = body_file
    text = ffr.run(ffr_bin, "inspect", path).stdout
    for words in ("mass", "centre of mass", "inertia tensor about the centre of mass", "modes            5",
                  "interfaces       2", "fixed", "tip", "RBE3", "Rayleigh", "full modes"):
        assert words in text, f"{words!r} missing from:\n{text}"


def _header(path):
    data = path.read_bytes()
    n = struct.unpack("<Q", data[:8])[0]
    return json.loads(data[8:8 + n]), data[8 + n:]


def _write(path, head, rest):
    text = json.dumps(head).encode()
    text += b" " * (-len(text) % 8)
    path.write_bytes(struct.pack("<Q", len(text)) + text + rest)


def test_bad_body_files(body_file, ffr_bin, tmp_path):
    mesh, path = body_file
    data = path.read_bytes()
    head, rest = _header(path)
    newer = dict(head, __metadata__=dict(head["__metadata__"], format_version="7"))
    shape = dict(head)
    shape["invariants/K_ff"] = dict(head["invariants/K_ff"], shape=[1, 25])
    cases = {
        "truncated.ffrb": (data[: len(data) // 2], "is truncated"),
        "mesh.ffrb": (mesh.read_bytes(), "is not an ffr-reduce body file"),
        "empty.ffrb": (b"", "is not an ffr-reduce body file"),
        "newer.ffrb": (None, "written by a newer ffr-reduce (format_version 7 > 3)"),
        "shape.ffrb": (None, "'invariants/K_ff' has shape [1, 25], expected [5, 5]"),
    }
    for name, (content, words) in cases.items():
        p = tmp_path / name
        if content is not None:
            p.write_bytes(content)
        elif name == "newer.ffrb":
            _write(p, newer, rest)
        else:
            _write(p, shape, rest)
        for cmd in (["inspect", p], ["export", p, "--to", "sid", "-o", tmp_path / "x.sid"]):
            proc = ffr.run(ffr_bin, *cmd, check=False)
            assert proc.returncode == 1, f"{name}: exit {proc.returncode}"
            assert words in proc.stderr and str(p) in proc.stderr, f"{name}: {proc.stderr}"
            assert "panicked" not in proc.stderr and proc.stdout == ""
    assert not (tmp_path / "x.sid").exists()


def test_body_files_are_byte_identical(body_file, meshes):
    mesh, path = body_file
    runs = [reduce_body(mesh, meshes / f"cli_again{t}.ffrb", *BODY_OPTS, damping=BODY_DAMPING,
                        env={"RAYON_NUM_THREADS": str(t)}).read_bytes() for t in (1, 2)]
    assert runs[0] == path.read_bytes() == runs[1]


def test_json_export(body_file, ffr_bin, tmp_path):
    _, path = body_file
    out = tmp_path / "body.json"
    ffr.run(ffr_bin, "export", path, "--to", "json", "-o", out)
    j = json.loads(out.read_text())
    b = Body(path)
    for name in ("mass", "first_moment", "second_moment", "S_bar", "I_kl", "S_kl", "m_ff", "K_ff", "D_ff"):
        np.testing.assert_array_equal(np.array(j["invariants"][name]), b[f"invariants/{name}"], err_msg=name)
    pos, tr, rot = b.interface("tip")
    assert j["interfaces"][1]["name"] == "tip"
    np.testing.assert_array_equal(np.array(j["interfaces"][1]["rotation"]), rot)
    assert j["modes"] == b.doc["modes"] and j["mesh"] == b.doc["mesh"]
    assert "modes/full" not in json.dumps(j)

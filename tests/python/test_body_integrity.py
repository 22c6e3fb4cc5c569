"""Body-file integrity on the command line: `ffr-reduce inspect` shows the
content hash (verified for a format-3 file, absent for the committed
format-1 file tests/data/body_v1_beam_tet10.ffrb); corrupt body files — a
changed byte, or (with the digests updated here, as SHA-256 through
hashlib, which the reader accepts too) a non-finite value, an asymmetric
m_ff, a mass ≤ 0, an inertia tensor that is not positive definite, shapes
that do not follow the mode count — are refused by `inspect` and by
`ffr-sim` on a scenario that uses them, with exit status 1 and a message
naming the file and the tensor. The stock safetensors reader still reads
format-3 files."""

import hashlib
import json
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ffr
from test_body_helpers import SCENARIO, Body

V1 = ffr.REPO / "tests" / "data" / "body_v1_beam_tet10.ffrb"
MESH = ffr.REPO / "meshes" / "beam_tet10.msh"
CONFIG = ffr.REPO / "meshes" / "beam_tet10.toml"



@pytest.fixture(scope="module")
def v2_body(ffr_bin, meshes) -> Path:
    """The current-format file of the v1 fixture's input (same mesh, configuration, -n 4)."""
    out = meshes / "integrity_beam.ffrb"
    ffr.run(ffr_bin, MESH, "--config", CONFIG, "-n", "4", "-q", "-o", out)
    return out


def split(data: bytes):
    n = struct.unpack("<Q", data[:8])[0]
    return json.loads(data[8:8 + n]), bytearray(data[8 + n:])


def join(head: dict, rest: bytes) -> bytes:
    text = json.dumps(head).encode()
    text += b" " * (-len(text) % 8)
    return struct.pack("<Q", len(text)) + text + bytes(rest)


def redigest_sha256(head: dict, rest: bytes) -> bytes:
    """The file with SHA-256 digests of its current header document and tensors."""
    md = head["__metadata__"]
    digests = {k: hashlib.sha256(rest[v["data_offsets"][0]:v["data_offsets"][1]]).hexdigest()
               for k, v in head.items() if k != "__metadata__"}
    md.update(hash="sha256", tensor_digests=json.dumps(digests, sort_keys=True),
              ffrb_digest=hashlib.sha256(md["ffrb"].encode()).hexdigest())
    return join(head, rest)


def f64_view(head: dict, rest: bytearray, name: str) -> np.ndarray:
    """A writable float64 view of tensor `name` in `rest`, in its shape."""
    a, b = head[name]["data_offsets"]
    return np.frombuffer(memoryview(rest)[a:b], dtype="<f8").reshape(head[name]["shape"])


def edit_doc(head: dict, f) -> None:
    doc = json.loads(head["__metadata__"]["ffrb"])
    f(doc)
    head["__metadata__"]["ffrb"] = json.dumps(doc)


def test_inspect_shows_the_content_hash(ffr_bin, v2_body):
    assert V1.stat().st_size < 200_000
    text = ffr.run(ffr_bin, "inspect", v2_body).stdout
    assert "format           ffrb 3 (written by" in text, text
    assert "content hash     blake3 (verified: every tensor and the header document)\n" in text, text
    text = ffr.run(ffr_bin, "inspect", V1).stdout
    assert "format           ffrb 1 (written by" in text, text
    assert ("content hash     none (format version 1 files carry no content hash: the data cannot be checked)\n"
            in text), text
    j1 = json.loads(ffr.run(ffr_bin, "inspect", V1, "--json").stdout)
    j2 = json.loads(ffr.run(ffr_bin, "inspect", v2_body, "--json").stdout)
    assert j1["format_version"] == 1 and j1["content_hash"] == {"algorithm": None, "status": "absent"}
    assert j2["format_version"] == 3 and j2["content_hash"] == {"algorithm": "blake3", "status": "verified"}
    # the same body: everything else of the summary is equal (format 1 holds
    # no stiffening)
    assert j1["stiffening"] is None
    for key in set(j1) | set(j2):
        if key not in ("file", "format_version", "content_hash", "stiffening"):
            assert j1[key] == j2[key], key


def test_stock_safetensors_reads_format_3(v2_body):
    b1, b2 = Body(V1), Body(v2_body)
    assert b1.metadata["format_version"] == "1" and "tensor_digests" not in b1.metadata
    md = b2.metadata
    assert md["format_version"] == "3" and md["hash"] == "blake3"
    digests = json.loads(md["tensor_digests"])
    assert sorted(digests) == sorted(b2.tensors)
    assert sorted(n for n in b2.tensors if not n.startswith("stiffening/")) == sorted(b1.tensors)
    assert all(len(d) == 64 and int(d, 16) >= 0 and d == d.lower() for d in digests.values())
    assert len(md["ffrb_digest"]) == 64
    for name, t in b1.tensors.items():
        np.testing.assert_array_equal(t, b2[name], err_msg=name)


def test_sha256_digests_written_here_are_verified(ffr_bin, v2_body, tmp_path):
    head, rest = split(v2_body.read_bytes())
    p = tmp_path / "sha.ffrb"
    p.write_bytes(redigest_sha256(head, rest))
    text = ffr.run(ffr_bin, "inspect", p).stdout
    assert "content hash     sha256 (verified: every tensor and the header document)" in text, text


def _flip(head, rest):
    a, _ = head["invariants/D_ff"]["data_offsets"]
    rest[a + 13] ^= 0x04
    return join(head, rest)


def _nan(head, rest):
    f64_view(head, rest, "invariants/K_ff")[0, 3] = np.nan
    return redigest_sha256(head, rest)


def _asymmetric(head, rest):
    m = f64_view(head, rest, "invariants/m_ff")
    m[0, 1] += 1e-6 * np.abs(m).max()
    return redigest_sha256(head, rest)


def _mass(head, rest):
    f64_view(head, rest, "invariants/mass")[()] = -1.0
    return redigest_sha256(head, rest)


def _inertia(head, rest):
    i = f64_view(head, rest, "invariants/second_moment")
    i[0, 0] = -2.0 * (i[1, 1] + i[2, 2])
    return redigest_sha256(head, rest)


def _mode_count(head, rest):
    def fewer(doc):
        doc["mode_count"] = 9
        doc["modes"].pop()
    edit_doc(head, fewer)
    return redigest_sha256(head, rest)


CORRUPT = {
    "flipped_byte": (_flip, "the bytes of tensor 'invariants/D_ff' do not match its blake3 digest"),
    "nan": (_nan, "tensor 'invariants/K_ff' holds a non-finite value (NaN) at flat index 3"),
    "asymmetric": (_asymmetric, "invariants/m_ff is not symmetric: |m_ff[0,1] − m_ff[1,0]| = "),
    "mass": (_mass, "invariants/mass is -1 kg, not positive"),
    "inertia": (_inertia, "inertia tensor about the centre of mass (from invariants/mass, "
                          "invariants/first_moment and invariants/second_moment) is not positive definite"),
    "mode_count": (_mode_count, "tensor 'invariants/I_kl' has shape [3, 3, 10], expected [3, 3, 9] "
                                "(mode_count 9 in the header)"),
}


def test_the_scenario_runs_with_the_good_body(sim_bin, v2_body, tmp_path):
    (tmp_path / "ok.toml").write_text(SCENARIO.format(body=v2_body))
    proc = subprocess.run([str(sim_bin), str(tmp_path / "ok.toml")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "out.csv").is_file()


@pytest.mark.parametrize("case", sorted(CORRUPT))
def test_corrupt_bodies_are_refused(ffr_bin, sim_bin, v2_body, tmp_path, case):
    make, words = CORRUPT[case]
    head, rest = split(v2_body.read_bytes())
    bad = tmp_path / f"{case}.ffrb"
    bad.write_bytes(make(head, rest))
    for cmd in (["inspect", bad], ["inspect", bad, "--json"]):
        proc = ffr.run(ffr_bin, *cmd, check=False)
        assert proc.returncode == 1, f"exit {proc.returncode}: {proc.stderr}"
        assert f"{bad} is a corrupt body file: " in proc.stderr and words in proc.stderr, proc.stderr
        assert "panicked" not in proc.stderr and proc.stdout == ""
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO.format(body=bad))
    proc = subprocess.run([str(sim_bin), str(scenario)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 1, f"exit {proc.returncode}: {proc.stderr}"
    assert str(scenario) in proc.stderr and str(bad) in proc.stderr and words in proc.stderr, proc.stderr
    assert "panicked" not in proc.stderr and proc.stdout == ""
    assert not (tmp_path / "out.csv").exists()

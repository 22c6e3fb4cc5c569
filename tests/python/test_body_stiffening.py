"""Geometric stiffening in the body file (format 3) on the command line.

* The committed format-2 file tests/data/body_v2_tet10.ffrb (written by the
  format-2 build from tests/data/tet10_41a.msh with
  tests/data/body_v2_tet10.toml, beside it) and the format-1 file load,
  verify and simulate in ffr-sim, without stiffening.
* A format-3 file whose `stiffening/` tensors are written here with the
  stock safetensors package (hand-made symmetric matrices, SHA-256 digests
  through hashlib) is read by `inspect` (the stiffening line, `--json`), the
  `json` export gives back its matrices bit for bit, ffr-sim simulates it,
  and inconsistent variants are refused naming the file and the tensor.
* The tensor table and the load-case table of the README match what is
  written: every tensor of a body file matches exactly one documented row
  (name pattern, dtype, shape), every row is used, and the documented case
  names are the stored ones in storage order.
"""

import hashlib
import json
import re
import subprocess

import numpy as np
import pytest
from safetensors.numpy import load_file, save_file

import ffr
from test_body_helpers import SCENARIO, Body

DATA = ffr.REPO / "tests" / "data"
V1 = DATA / "body_v1_beam_tet10.ffrb"
V2 = DATA / "body_v2_tet10.ffrb"
MESH = DATA / "tet10_41a.msh"
CONFIG = DATA / "body_v2_tet10.toml"
INTERFACES = ["fixed", "tip"]



def case_names(interfaces):
    """The load cases in storage order (the README's definition)."""
    names = [f"acceleration_{a}" for a in "xyz"] + [f"angular_acceleration_{a}" for a in "xyz"]
    names += [f"omega_{'xyz'[i]}{'xyz'[j]}" for i in range(3) for j in range(i, 3)]
    for name in interfaces:
        names += [f"interfaces/{name}/{w}_{a}" for w in ("force", "moment") for a in "xyz"]
    return names


def simulate(sim_bin, body, tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text(SCENARIO.format(body=body))
    return subprocess.run([str(sim_bin), str(scenario)], capture_output=True, text=True, timeout=120, cwd=tmp_path)


@pytest.fixture(scope="module")
def current(ffr_bin, meshes):
    """This build's file of the v2 fixture's input."""
    out = meshes / "stiffening_v3.ffrb"
    ffr.run(ffr_bin, MESH, "--config", CONFIG, "-q", "-o", out)
    return out


def write_stiffened(src, out, edit=None):
    """`src` with stiffening matrices of all cases for INTERFACES, written with
    safetensors.numpy and SHA-256 digests; `edit(tensors, names)` may change
    them first. Returns the matrices by case name."""
    tensors = {k: v for k, v in load_file(str(src)).items() if not k.startswith("stiffening/")}
    md = dict(Body(src).metadata)
    doc = json.loads(md["ffrb"])
    m = doc["mode_count"]
    rng = np.random.default_rng(24)
    names = case_names(INTERFACES)
    mats = {}
    for k, name in enumerate(names):
        # magnitudes 1e-8 .. 1e-4: under the scenario's loads (gravity, the
        # hinge's reaction ~ m g = 1.5e5 N) the stiffening stays far below the
        # lowest k_ii (~1e5), so that the random (unphysical, indefinite)
        # matrices keep K_eff positive definite and the motion bounded
        a = rng.standard_normal((m, m)) * 10.0 ** (k % 5 - 8)
        mats[name] = a + a.T
        tensors[f"stiffening/{name}"] = mats[name]
    if edit is not None:
        edit(tensors, names)
    doc["stiffening"] = names
    doc["format_version"] = 3
    md["ffrb"] = json.dumps(doc)
    digests = {k: hashlib.sha256(np.ascontiguousarray(v).astype(v.dtype.newbyteorder("<")).tobytes()).hexdigest()
               for k, v in tensors.items()}
    md.update(format_version="3", hash="sha256", tensor_digests=json.dumps(digests, sort_keys=True),
              ffrb_digest=hashlib.sha256(md["ffrb"].encode()).hexdigest())
    save_file(tensors, str(out), metadata=md)
    return mats


def test_older_formats_load_verify_and_simulate_without_stiffening(ffr_bin, sim_bin, tmp_path):
    assert V2.stat().st_size < 300_000
    b = Body(V2)
    assert b.metadata["format_version"] == "2" and "stiffening" not in b.doc
    assert not any(n.startswith("stiffening/") for n in b.tensors)
    text = ffr.run(ffr_bin, "inspect", V2).stdout
    assert "format           ffrb 2 (written by" in text, text
    assert "content hash     blake3 (verified: every tensor and the header document)\n" in text, text
    assert "stiffening       none\n" in text, text
    for path, version in ((V1, 1), (V2, 2)):
        j = json.loads(ffr.run(ffr_bin, "inspect", path, "--json").stdout)
        assert j["format_version"] == version and j["stiffening"] is None
        proc = simulate(sim_bin, path, tmp_path)
        assert proc.returncode == 0, proc.stderr
        rows = (tmp_path / "out.csv").read_text().splitlines()
        assert len(rows) == 1 + 6, rows  # header, t = 0 … 5 ms
        (tmp_path / "out.csv").unlink()


def test_stiffening_written_by_safetensors_is_read_exported_and_simulated(ffr_bin, sim_bin, current, tmp_path):
    path = tmp_path / "stiff.ffrb"
    mats = write_stiffened(current, path)
    # the stock reader reads it back as written
    back = load_file(str(path))
    for name, a in mats.items():
        assert back[f"stiffening/{name}"].dtype == np.float64
        np.testing.assert_array_equal(back[f"stiffening/{name}"], a)
    text = ffr.run(ffr_bin, "inspect", path).stdout
    assert "content hash     sha256 (verified: every tensor and the header document)" in text, text
    assert "stiffening       24 load cases (12 inertial, 2 interfaces × 6)\n" in text, text
    j = json.loads(ffr.run(ffr_bin, "inspect", path, "--json").stdout)
    assert j["format_version"] == 3 and j["stiffening"] == case_names(INTERFACES)
    out = tmp_path / "body.json"
    ffr.run(ffr_bin, "export", path, "--to", "json", "-o", out)
    exported = json.loads(out.read_text())["stiffening"]
    assert [e["case"] for e in exported] == case_names(INTERFACES)
    for e in exported:
        np.testing.assert_array_equal(np.array(e["K_G"]), mats[e["case"]], err_msg=e["case"])
    proc = simulate(sim_bin, path, tmp_path)
    assert proc.returncode == 0, proc.stderr


def _asymmetric(tensors, names):
    a = tensors["stiffening/omega_xy"]
    a[0, 2] += 1e-6 * np.abs(a).max()


def _nan(tensors, names):
    tensors["stiffening/interfaces/tip/moment_y"][1, 1] = np.nan


def _missing(tensors, names):
    del tensors["stiffening/acceleration_z"]


def _unknown_interface(tensors, names):
    names[names.index("interfaces/tip/force_x")] = "interfaces/hub/force_x"
    tensors["stiffening/interfaces/hub/force_x"] = tensors.pop("stiffening/interfaces/tip/force_x")


def _shape(tensors, names):
    tensors["stiffening/omega_zz"] = tensors["stiffening/omega_zz"][:, :-1].copy()


CORRUPT = {
    "asymmetric": (_asymmetric, "stiffening/omega_xy is not symmetric: |K_G[0,2] − K_G[2,0]| = "),
    "nan": (_nan, "tensor 'stiffening/interfaces/tip/moment_y' holds a non-finite value (NaN) at flat index 13"),
    "missing": (_missing, "tensor 'stiffening/acceleration_z' is missing (the header lists stiffening case "
                          "'acceleration_z')"),
    "interface": (_unknown_interface, "stiffening/interfaces/hub/force_x is a load case of interface 'hub', "
                                      "which the body does not have (interfaces: fixed, tip)"),
    "shape": (_shape, "tensor 'stiffening/omega_zz' has shape [12, 11], expected [12, 12] (mode_count 12, "
                      "node_count 325 in the header)"),
}


@pytest.mark.parametrize("case", sorted(CORRUPT))
def test_inconsistent_stiffening_is_refused(ffr_bin, sim_bin, current, tmp_path, case):
    edit, words = CORRUPT[case]
    bad = tmp_path / f"{case}.ffrb"
    write_stiffened(current, bad, edit)
    proc = ffr.run(ffr_bin, "inspect", bad, check=False)
    assert proc.returncode == 1, f"exit {proc.returncode}: {proc.stderr}"
    assert f"{bad} is a corrupt body file: " in proc.stderr and words in proc.stderr, proc.stderr
    assert "panicked" not in proc.stderr and proc.stdout == ""
    proc = simulate(sim_bin, bad, tmp_path)
    assert proc.returncode == 1 and str(bad) in proc.stderr and words in proc.stderr, proc.stderr
    assert not (tmp_path / "out.csv").exists()


def readme_tables():
    """The README's tensor rows (pattern, dtype, shape) and load-case names."""
    text = (ffr.REPO / "README.md").read_text()
    section = text.split("## Using body files from code", 1)[1].split("\n## ", 1)[0]
    rows, cases = [], []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 4 and re.fullmatch(r"`[a-z_/<>A-Z]+`", cells[0]) and cells[1] in ("F64", "I64"):
            rows.append((cells[0].strip("`"), cells[1], cells[2].strip("`")))
        elif len(cells) == 3 and cells[0].startswith("`") and cells[0] != "`<case>`":
            full = []
            for tok in re.findall(r"`([^`]+)`", cells[0]):
                full.append(full[-1][: -len(tok)] + tok if tok.startswith("_") else tok)
            cases += full
    return rows, cases


CASE = r"(acceleration_[xyz]|angular_acceleration_[xyz]|omega_(xx|xy|xz|yy|yz|zz)|interfaces/[^/]+/(force|moment)_[xyz])"


def row_regex(pattern):
    out = re.escape(pattern)
    for key, rx in (("<name>", r"[^/]+"), ("<kind>", r"[a-z0-9]+"), ("<case>", CASE)):
        out = out.replace(re.escape(key), rx)
    return re.compile(out + "$")


def test_readme_tables_match_the_written_tensors(current, tmp_path):
    rows, cases = readme_tables()
    assert len(rows) == 19, rows
    stiff = tmp_path / "stiff.ffrb"
    write_stiffened(current, stiff)
    used = set()
    for path in (current, stiff):
        b = Body(path)
        m = b.doc["mode_count"]
        n = b.doc["full_modes"]["node_count"]
        counts = {blk["kind"]: blk["count"] for blk in b.doc["full_modes"]["element_blocks"]}
        with open(path, "rb") as f:
            head = json.loads(f.read(int.from_bytes(f.read(8), "little")))
        for name, info in head.items():
            if name == "__metadata__":
                continue
            hits = [r for r in rows if row_regex(r[0]).match(name)]
            assert len(hits) == 1, (name, hits)
            pattern, dtype, shape = hits[0]
            used.add(pattern)
            assert info["dtype"] == dtype, name
            kind = name.split("/")[2] if name.startswith("mesh/") else None
            sizes = {"m": m, "n": n, "e": counts.get(kind), "nodes": int(re.sub(r"\D", "", kind or "0") or 0)}
            want = [sizes[s] if s in sizes else int(s) for s in re.findall(r"[a-z]+|\d+", shape)]
            assert info["shape"] == want, (name, info["shape"], shape)
    assert used == {r[0] for r in rows}, {r[0] for r in rows} - used
    # the documented cases, in documented order, are the stored ones
    documented = []
    for c in cases:
        documented += [c.replace("<name>", i) for i in INTERFACES] if "<name>" in c else [c]
    inertial = [c for c in documented if not c.startswith("interfaces/")]
    per_interface = [[c for c in documented if c.startswith(f"interfaces/{i}/")] for i in INTERFACES]
    assert inertial + sum(per_interface, []) == case_names(INTERFACES)
    assert Body(stiff).doc["stiffening"] == case_names(INTERFACES)
    written = Body(current).doc["stiffening"]
    assert written is None or written == case_names(INTERFACES), written

"""`ffr-reduce export --to mbdyn`: the MBDyn modal FEM file parsed back by
record group and compared with the body file (safetensors) and with
scikit-fem's M_s (rigid-body inertia of group 12, HRZ lumped masses of
group 11)."""

import numpy as np
import pytest
import scipy.sparse as sp

import ffr
import meshgen
from test_body_helpers import Body, reduce_body, reference_ms


def parse_fem(text: str) -> dict[int, list[str]]:
    groups, current = {}, None
    for line in text.splitlines():
        if line.startswith("** RECORD GROUP "):
            current = int(line[len("** RECORD GROUP "):].split(",")[0])
            groups[current] = []
        elif line.startswith("**") or current is None:
            continue
        else:
            groups[current] += line.split()
    return groups


@pytest.fixture(scope="module")
def body(meshes):
    mesh = meshgen.beam(meshes / "mbdyn_beam.msh", "tet10", size=0.05)
    path = reduce_body(mesh, meshes / "mbdyn_beam.ffrb", "-n", "5", "--interface", "fixed=rbe3",
                       "--interface", "tip=rbe3", damping="ratio = 0.01")
    return mesh, path, Body(path)


@pytest.mark.parametrize("only", [False, True])
def test_record_groups(body, only, ffr_bin, tmp_path):
    mesh, path, b = body
    out = tmp_path / "beam.fem"
    ffr.run(ffr_bin, "export", path, "--to", "mbdyn", "-o", out, *(["--interface-nodes-only"] if only else []))
    text = out.read_text()
    g = parse_fem(text)
    m, tags = b.m, b.tags
    fe = 0 if only else len(tags)
    nodes = 2 + fe
    assert sorted(g) == list(range(1, 14))
    assert g[1] == ["REV0", str(nodes), str(m), "0", "0", "0"]
    labels = [int(x) for x in g[2]]
    base = 0 if only else int(tags.max())
    assert labels[:2] == [base + 1, base + 2]
    assert labels[2:] == [int(t) for t in tags][:fe]
    assert f"** interface tip = FEM node {base + 2}" in text
    f = lambda grp: np.array([float(x) for x in g[grp]])
    xyz = np.stack([f(5), f(6), f(7)], axis=1)
    for k, name in enumerate(["fixed", "tip"]):
        pos, tr, rot = b.interface(name)
        assert np.array_equal(xyz[k], pos)
    if not only:
        assert np.array_equal(xyz[2:], b.x)
    shapes = f(8).reshape(m, nodes, 6)
    for k, name in enumerate(["fixed", "tip"]):
        _, tr, rot = b.interface(name)
        assert np.array_equal(shapes[:, k, :3], tr.T) and np.array_equal(shapes[:, k, 3:], rot.T)
    if not only:
        assert np.array_equal(shapes[:, 2:, :3], b["modes/full"].transpose(2, 0, 1))
        assert not shapes[:, 2:, 3:].any()
    assert np.array_equal(f(9).reshape(m, m), b["invariants/m_ff"])
    assert np.array_equal(f(10).reshape(m, m), b["invariants/K_ff"])
    assert np.array_equal(f(13).reshape(m, m), b["invariants/D_ff"])
    assert not f(3).any() and not f(4).any() and len(g[3]) == m

    # groups 11 and 12 against scikit-fem's scalar mass
    Ms, _ = reference_ms(mesh, b, intorder=4, **ffr.STEEL)
    Ms = sp.csr_matrix(Ms)
    lumped = f(11).reshape(nodes, 6)
    assert not lumped[:2].any()
    mass = Ms.sum()
    if not only:
        d = Ms.diagonal()
        np.testing.assert_allclose(lumped[2:, 0], d * mass / d.sum(), rtol=1e-10)
        assert np.array_equal(lumped[2:, 0], lumped[2:, 2]) and not lumped[2:, 3:].any()
    r12 = f(12)
    assert r12[0] == pytest.approx(mass, rel=1e-10)
    X = b.x
    c = (np.asarray(Ms.sum(axis=0)).ravel() @ X) / mass
    np.testing.assert_allclose(r12[1:4], c, atol=1e-10 * 0.5)
    I = X.T @ (Ms @ X) - mass * np.outer(c, c)
    J = np.trace(I) * np.eye(3) - I
    np.testing.assert_allclose(r12[4:].reshape(3, 3), J, atol=1e-10 * np.abs(J).max())

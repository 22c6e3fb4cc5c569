"""`ffr-reduce export --to sid`: the SID_FEM file parsed back by a small
independent reader, every modal object compared with the same quantity
recomputed from scikit-fem's M_s and the stored full modes (physical
definitions, not ffr-reduce's formulas):

    mdCM = ∫ (x + Φq) dm                 J  = ∫ (|r|² 1 − r rᵀ) dm, r = x + Φq (1st order)
    Ct   = ∫ Φᵀ dm                       Cr = ∫ Φᵀ r̃ᵀ dm: Cr0_i = ∫ x × φ_i, Cr1_ijk = ∫ (φ_j × φ_i)_k
    Me   = ∫ Φᵀ Φ dm                     Gr_j = 2 ∫ ((r·φ_j) 1 − φ_j rᵀ) dm
    Ge_ij,k = 2 ∫ (φ_j × φ_i)_k dm       Oe_i = coefficients of ω-products in −∫ φ_iᵀ ω̃ω̃ r dm

and the frame nodes with the interface tensors of the body file.
"""

import re

import numpy as np
import pytest
import scipy.sparse as sp

import ffr
import meshgen
from test_body_helpers import Body, reference_ms, write_body

ALU = dict(E=70e9, nu=0.33, rho=2700.0)


def parse_sid(text: str):
    """{name: (fields, M0 (nrow, ncol), M1 (nrow, nq, ncol) or None)}; frame
    nodes as 'node<id>/<object>'. Also returns the refmod dict."""
    lines = [l.rstrip() for l in text.splitlines()]
    objs, refmod = {}, {"ielastq": []}
    node, i = None, 0
    taylor = {"origin", "phi", "psi", "AP", "mdCM", "J", "Ct", "Cr", "Me", "Gr", "Ge", "Oe", "ksigma", "Ke", "De"}
    num = lambda s: float(s.strip().replace("D", "e"))
    while i < len(lines):
        t = lines[i].strip()
        if t.startswith("new node"):
            node = int(t.split("=")[1])
        elif t == "end frame":
            node = None
        elif t.startswith("mass") and "=" in t:
            refmod["mass"] = num(t.split("=")[1])
        elif t.startswith("ielastq"):
            refmod["ielastq"].append(t.split("=", 1)[1].strip())
        elif t in taylor:
            name = f"node{node}/{t}" if node is not None and t in ("origin", "phi", "psi", "AP") else t
            fields, entries0, entries1 = {}, [], []
            i += 1
            while lines[i].strip() != f"end {t}":
                key, val = (s.strip() for s in lines[i].split("=", 1))
                m = re.fullmatch(r"m([01])\(([\d ,]+)\)", key.replace(" ", ""))
                if m:
                    idx = [int(x) - 1 for x in m.group(2).split(",")]
                    (entries0 if m.group(1) == "0" else entries1).append((idx, num(val)))
                else:
                    fields[key] = int(val)
                i += 1
            nrow, ncol, nq = fields["nrow"], fields["ncol"], fields["nq"]
            M0 = np.zeros((nrow, ncol))
            for (r, c), v in entries0:
                M0[r, c] = v
            M1 = None
            if fields["order"] == 1:
                M1 = np.zeros((nrow, nq, ncol))
                for (r, q, c), v in entries1:
                    M1[r, q, c] = v
            objs[name] = (fields, M0, M1)
        i += 1
    return objs, refmod


@pytest.fixture(scope="module")
def exported(meshes, ffr_bin):
    mesh = meshgen.beam(meshes / "sid_beam.msh", "hex8", divisions=(12, 2, 2))
    # write_body: an arbitrary rotated body frame (the main command gives mean axes or
    # interface-based frames), so that the export's frame transformation is exercised.
    body_path = write_body(mesh, meshes / "sid_beam.ffrb", "--frame", "rotated", "--modes", "6",
                           "--interface", "fixed", "--interface", "tip", "--rayleigh", "0.3,1e-5",
                           "--material", f"{ALU['E']!r},{ALU['nu']!r},{ALU['rho']!r}")
    out = meshes / "sid_beam.SID_FEM"
    ffr.run(ffr_bin, "export", body_path, "--to", "sid", "-o", out)
    body = Body(body_path)
    Ms, _ = reference_ms(mesh, body, intorder=3, **ALU)
    objs, refmod = parse_sid(out.read_text())
    return body, sp.csr_matrix(Ms), objs, refmod, out.read_text()


def integrals(body, Ms):
    """∫ f(a) g(b) dm = Σ_ab M_s[a, b] f_a g_b for nodal fields (n, 3, ...)."""
    X = body.x  # (n, 3)
    U = body["modes/full"]  # (n, 3, m)
    return X, U


def close(got, want, scale, what):
    err = np.abs(np.asarray(got) - np.asarray(want)).max() / scale
    assert err <= 1e-10, f"{what}: max error {err:.2e} relative to {scale:.3e}"


def test_layout(exported):
    body, _, objs, refmod, text = exported
    m = body.m
    first = text.splitlines()[0]
    assert first.split()[:2] == ["2", str(m)] and ":No. nodes, No. modes:" in first
    assert text.splitlines()[1].strip() == "part" and text.rstrip().endswith("end part")
    assert refmod["mass"] == pytest.approx(float(body["invariants/mass"]), rel=1e-15)
    assert len(refmod["ielastq"]) == m and refmod["ielastq"][0].startswith("Eigen Mode")
    freq = [float(s.split(":")[1].split("Hz")[0]) for s in refmod["ielastq"]]
    np.testing.assert_allclose(freq, [mo["frequency_hz"] for mo in body.doc["modes"]], atol=1e-3)
    shapes = {"mdCM": (1, 3, 1), "J": (1, 6, 1), "Ct": (0, m, 3), "Cr": (1, m, 3), "Me": (0, m, m),
              "Gr": (1, 3, 3 * m), "Ge": (0, m, 3 * m), "Oe": (1, m, 6), "ksigma": (0, m, 1),
              "Ke": (0, m, m), "De": (0, m, m)}
    for name, (order, nrow, ncol) in shapes.items():
        f = objs[name][0]
        assert (f["order"], f["nrow"], f["ncol"], f["nq"], f["nqn"]) == (order, nrow, ncol, m, 0), name
    assert objs["ksigma"][0]["structure"] == 0
    # numbers are Fortran D-format with 17 significant digits
    assert re.search(r"= ?-?\d\.\d{16}D[+-]\d\d$", text, re.M)


def test_rigid_and_coupling_objects(exported):
    body, Ms, objs, _, _ = exported
    X, U = integrals(body, Ms)
    n, m = X.shape[0], body.m
    mass = float(body["invariants/mass"])
    MX = Ms @ X  # (n, 3)
    MU = np.stack([Ms @ U[:, :, j] for j in range(m)], axis=2)  # (n, 3, m)  M_s applied per component
    L = np.sqrt(np.trace(X.T @ MX) / mass)

    md0 = Ms.sum(axis=0) @ X  # 1ᵀ M_s x
    close(objs["mdCM"][1][:, 0], np.asarray(md0).ravel(), mass * L, "mdCM0")
    Sbar = np.einsum("n,ncj->cj", np.asarray(Ms.sum(axis=0)).ravel(), U)
    close(objs["mdCM"][2][:, :, 0], Sbar, np.sqrt(mass), "mdCM1")
    close(objs["Ct"][1], Sbar.T, np.sqrt(mass), "Ct")

    I0 = X.T @ MX
    J0 = np.trace(I0) * np.eye(3) - I0
    voigt = lambda A: np.array([A[0, 0], A[1, 1], A[2, 2], A[0, 1], A[0, 2], A[1, 2]])
    close(objs["J"][1][:, 0], voigt(J0), mass * L * L, "J0")
    for j in range(m):
        # d/dq_j of ∫(|r|²1 − r rᵀ): ∫ 2 x·φ_j 1 − x φ_jᵀ − φ_j xᵀ
        C = X.T @ MU[:, :, j]  # ∫ x_a φ_jb
        J1 = 2 * np.trace(C) * np.eye(3) - C - C.T
        close(objs["J"][2][:, j, 0], voigt(J1), np.sqrt(mass) * L, f"J1 mode {j}")
        cr0 = np.array([C[1, 2] - C[2, 1], C[2, 0] - C[0, 2], C[0, 1] - C[1, 0]])  # ∫ x × φ_j
        close(objs["Cr"][1][j], cr0, np.sqrt(mass) * L, f"Cr0 mode {j}")
        Gr0 = 2 * (np.trace(C) * np.eye(3) - C.T)  # 2∫ (x·φ) 1 − φ xᵀ
        close(objs["Gr"][1][:, 3 * j:3 * j + 3], Gr0, np.sqrt(mass) * L, f"Gr0 mode {j}")
        oe0 = [-(C[2, 2] + C[1, 1]), -(C[2, 2] + C[0, 0]), -(C[1, 1] + C[0, 0]),
               C[0, 1] + C[1, 0], C[1, 2] + C[2, 1], C[2, 0] + C[0, 2]]
        close(objs["Oe"][1][j], oe0, np.sqrt(mass) * L, f"Oe0 mode {j}")


def test_elastic_objects(exported):
    body, Ms, objs, _, _ = exported
    U = body["modes/full"]
    m = body.m
    # S[a, b][i, j] = ∫ φ_ia φ_jb
    S = np.einsum("nai,nbj->abij", U, np.stack([np.stack([Ms @ U[:, b, j] for j in range(m)], 1)
                                                for b in range(3)], 1))
    Me = sum(S[k, k] for k in range(3))
    close(objs["Me"][1], Me, 1.0, "Me")
    cross = lambda a, b, i, j: S[a, b][j, i] - S[b, a][j, i]  # ∫ (φ_j × φ_i)_k for (a, b) cyclic
    for i in range(m):
        for j in range(m):
            crij = [cross(1, 2, i, j), cross(2, 0, i, j), cross(0, 1, i, j)]
            close(objs["Cr"][2][i, j], crij, 1.0, "Cr1")
            close(objs["Ge"][1][i, 3 * j:3 * j + 3], 2 * np.array(crij), 1.0, "Ge")
            P = np.array([[S[a, b][j, i] for b in range(3)] for a in range(3)])  # ∫ φ_ja φ_ib
            oe1 = [-(P[2, 2] + P[1, 1]), -(P[2, 2] + P[0, 0]), -(P[1, 1] + P[0, 0]),
                   P[0, 1] + P[1, 0], P[1, 2] + P[2, 1], P[2, 0] + P[0, 2]]
            close(objs["Oe"][2][i, j], oe1, 1.0, "Oe1")
            # Gr first order: block j, expansion mode i: 2∫ (φ_i·φ_j) 1 − φ_j φ_iᵀ
            Q = np.array([[S[a, b][j, i] for b in range(3)] for a in range(3)])  # ∫ φ_ja φ_ib
            close(objs["Gr"][2][:, i, 3 * j:3 * j + 3], 2 * (np.trace(Q) * np.eye(3) - Q), 1.0, "Gr1")
    close(objs["Ke"][1], body["invariants/K_ff"], np.abs(body["invariants/K_ff"]).max(), "Ke")
    close(objs["De"][1], body["invariants/D_ff"], np.abs(body["invariants/D_ff"]).max(), "De")


def test_frame_nodes_are_the_interfaces(exported):
    body, _, objs, _, _ = exported
    for k, itf in enumerate(body.doc["interfaces"], start=1):
        pos, tr, rot = body.interface(itf["name"])
        f, O0, O1 = objs[f"node{k}/origin"]
        assert np.array_equal(O0[:, 0], pos) and np.array_equal(O1[:, :, 0], tr)
        assert np.array_equal(objs[f"node{k}/phi"][1], tr)
        assert np.array_equal(objs[f"node{k}/psi"][1], rot)
        _, A0, A1 = objs[f"node{k}/AP"]
        assert np.array_equal(A0, np.eye(3))
        for j in range(body.m):
            t = rot[:, j]
            assert np.array_equal(A1[:, j, :], np.array([[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]]))

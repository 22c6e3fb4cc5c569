"""`ffr-reduce reduce` and `ffr-reduce config` on gmsh meshes (tet10, curved
faces): reference conditions, RBE2/RBE3 interfaces, modal, Craig-Bampton
and Guyan bases, the configuration file and its error messages.

References are independent of ffr-reduce's eigen solver where possible:
scipy's ARPACK on the exported K, M (free-free; nodes clamped directly);
the Timoshenko beam (pinned-pinned, closed form). Craig-Bampton is compared
with the full constrained model (`--method modal`, same interfaces and
reference condition), which no other code reproduces.
"""

from __future__ import annotations

import json
import math
import shutil
import tomllib

import numpy as np
import pytest

import gmsh

import eigen_reference as ref
import ffr
import meshgen

E, NU, RHO = ffr.STEEL["E"], ffr.STEEL["nu"], ffr.STEEL["rho"]


def reduce_json(ffr_bin, mesh, *opts, cwd=None) -> dict:
    proc = ffr.run(ffr_bin, "reduce", mesh, "--json", "-q", *opts, cwd=cwd, timeout=300)
    return json.loads(proc.stdout)


def freqs(out) -> np.ndarray:
    return np.array([m["frequency_hz"] for m in out["modes"]])


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))


@pytest.fixture(scope="module")
def beam(meshes):
    """The 1 × 0.1 × 0.05 beam, tet10, h = 0.025, plus a physical point
    'corner' at the CAD vertex (0, 0, 0)."""
    path = meshes / "reduce_beam.msh"
    with meshgen.session("reduce_beam"):
        occ = gmsh.model.occ
        vol = occ.addBox(0, 0, 0, 1.0, 0.1, 0.05)
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.025)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.025)
        eps = 1e-6
        fixed = meshgen._surfaces_at(0, 0.0, eps)
        tip = meshgen._surfaces_at(0, 1.0, eps)
        corner = [t for _, t in gmsh.model.getEntitiesInBoundingBox(-eps, -eps, -eps, eps, eps, eps, dim=0)]
        gmsh.model.setPhysicalName(3, gmsh.model.addPhysicalGroup(3, [vol]), "beam")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, fixed), "fixed")
        gmsh.model.setPhysicalName(2, gmsh.model.addPhysicalGroup(2, tip), "tip")
        gmsh.model.setPhysicalName(0, gmsh.model.addPhysicalGroup(0, corner), "corner")
        return meshgen._finish(path, "tet10")


@pytest.fixture(scope="module")
def bracket(meshes):
    return meshgen.bracket(meshes / "reduce_bracket.msh", "tet10", size=0.01)


def test_config_example_is_commented_valid_toml(ffr_bin, beam, tmp_path):
    text = ffr.run(ffr_bin, "config", "--example").stdout
    assert sum(1 for line in text.splitlines() if line.lstrip().startswith("#")) > 20
    doc = tomllib.loads(text)
    for section in ("mesh", "material", "interfaces", "reference", "reduction", "damping", "output"):
        assert section in doc, section
    path = tmp_path / "example.toml"
    path.write_text(text)
    eff = json.loads(ffr.run(ffr_bin, "config", path, "--mesh", beam).stdout)
    assert eff["reduction"] == {"method": "craig-bampton", "modes": 12, "fmax": None, "orthonormalize": True,
                                "sturm_check": False}
    assert [i["name"] for i in eff["interfaces"]] == ["fixed", "tip"]
    assert eff["material"]["default"] == {"E": E, "nu": NU, "rho": RHO}


def test_free_body_matches_scipy_free_free(ffr_bin, beam, meshes):
    out = reduce_json(ffr_bin, beam)
    assert out["config"]["reference"] == {"condition": "free"}
    assert len(out["modes"]) == 12 and all(m["kind"] == "elastic" for m in out["modes"])
    assert len(out["dropped_rigid_hz"]) == 6
    assert out["mean_axis"]["translation"] < 1e-10 and out["mean_axis"]["rotation"] < 1e-10
    ex = ffr.assemble(ffr_bin, beam, meshes / "reduce_beam_mtx")
    lam = ref.lowest(ex.K, ex.M, 18, sigma=ref.free_sigma(ex.K, ex.M))
    _, elastic = ref.split_rigid(lam, 6)
    np.testing.assert_allclose(freqs(out), ref.hz(elastic), rtol=1e-7)
    # Frame at the centre of mass, principal axes (the beam axis first).
    info = ffr.info(ffr_bin, beam)
    com = info.get("center_of_mass") or info.get("centre_of_mass")
    if com is not None:
        np.testing.assert_allclose(out["frame"]["origin"], com, atol=1e-12)
    axes = np.array(out["frame"]["axes"])
    np.testing.assert_allclose(np.abs(axes), np.eye(3), atol=1e-9)
    assert np.linalg.det(axes) == pytest.approx(1.0)


def test_rbe2_clamp_equals_clamping_the_nodes(ffr_bin, bracket, meshes):
    out = reduce_json(ffr_bin, bracket, "--interface", "mount=rbe2", "--reference", "clamped:mount", "-n", "8")
    ex = ffr.assemble(ffr_bin, bracket, meshes / "reduce_bracket_mtx")
    dofs = ref.free_dofs(ex.tags, meshgen.group_nodes(bracket, "mount"))
    lam = ref.lowest(ex.K, ex.M, 8, dofs=dofs)
    np.testing.assert_allclose(freqs(out), ref.hz(lam), rtol=1e-8)


def test_craig_bampton_bracket_converges_to_the_full_model(ffr_bin, bracket):
    # Two interfaces: the bracket clamped at its bolt (rbe2), the hole (rbe2)
    # the Craig-Bampton boundary.
    common = ["--interface", "bolt=rbe2", "--interface", "hole=rbe2", "--reference", "clamped:bolt"]
    full = freqs(reduce_json(ffr_bin, bracket, *common, "--method", "modal", "-n", "10"))
    previous = None
    for n in (0, 10, 20, 30):
        method = ["--method", "guyan"] if n == 0 else ["--method", "craig-bampton", "-n", str(n)]
        out = reduce_json(ffr_bin, bracket, *common, *method)
        assert out["dofs"]["boundary"] == 6
        f = freqs(out)
        k = min(10, len(f))
        err = (f[:k] - full[:k]) / full[:k]
        assert np.all(err > -1e-8), f"n = {n}: below the full model: {err}"
        if previous is not None:
            j = min(k, len(previous))
            assert np.all(err[:j] <= previous[:j] * (1 + 1e-6) + 1e-12), f"n = {n}: {err} vs {previous}"
        previous = err
    assert len(previous) == 10 and np.all(previous < 1e-3), previous


def test_rbe3_sharing_nodes_with_a_clamped_rbe2_adds_no_stiffness(ffr_bin, bracket):
    # The bolt hole's edge lies on the mount face: the RBE3 group shares nodes
    # with the clamped RBE2 group. An RBE3 adds six DOFs and six equations,
    # no stiffness and no mass: the frequencies are those without it.
    base = ["--interface", "mount=rbe2", "--reference", "clamped:mount", "-n", "8"]
    plain = freqs(reduce_json(ffr_bin, bracket, *base))
    both = reduce_json(ffr_bin, bracket, *base, "--interface", "bolt=rbe3", "--interface", "hole=rbe3")
    np.testing.assert_allclose(freqs(both), plain, rtol=1e-8)
    assert [i["name"] for i in both["interfaces"]] == ["mount", "bolt", "hole"]


def test_craig_bampton_interface_shapes_and_kinds(ffr_bin, bracket):
    out = reduce_json(ffr_bin, bracket, "--interface", "mount=rbe2", "--interface", "hole=rbe2",
                      "--reference", "clamped:mount", "--method", "craig-bampton", "-n", "4",
                      "--orthonormalize", "false")
    kinds = [(m["kind"], m["interface"], m["dof"]) for m in out["modes"]]
    assert kinds[:6] == [("constraint", "hole", d) for d in range(6)]
    assert [k[0] for k in kinds[6:]] == ["fixed-interface"] * 4
    np.testing.assert_allclose([m["frequency_hz"] for m in out["modes"][6:]], out["normal_mode_hz"], rtol=1e-9)
    hole = [i for i in out["interfaces"] if i["name"] == "hole"][0]
    # Master at the area-weighted centroid of the hole: on its axis (y = 0.03, z = 0.045).
    assert hole["master_mesh"][1] == pytest.approx(0.03, abs=1e-5)
    assert hole["master_mesh"][2] == pytest.approx(0.045, abs=1e-5)
    # Cylinder area 2π r t = 2π · 0.008 · 0.01, to the mesh's approximation.
    assert hole["measure"] == pytest.approx(2 * math.pi * 0.008 * 0.01, rel=2e-3)
    assert hole["weights"] == "area"


def _pinned_timoshenko_hz(n, L, b, h):
    """Bending of a pinned-pinned Timoshenko beam, section b × h, motion along h."""
    G = E / (2 * (1 + NU))
    kappa = ref.square_shear_coefficient(NU)
    A, I = b * h, b * h ** 3 / 12
    k = n * math.pi / L
    qa = RHO * RHO * I / (kappa * G)
    qb = -(RHO * A + RHO * I * k * k * (1 + E / (kappa * G)))
    qc = E * I * k ** 4
    w2 = (-qb - math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)
    return math.sqrt(w2) / (2 * math.pi)


def test_three_point_gives_pinned_pinned(ffr_bin, beam):
    out = reduce_json(ffr_bin, beam, "--interface", "fixed=rbe3", "--interface", "tip=rbe3",
                      "--reference", "three-point:fixed,tip,corner", "-n", "4")
    f = freqs(out)
    expected = sorted([_pinned_timoshenko_hz(1, 1.0, 0.1, 0.05), _pinned_timoshenko_hz(2, 1.0, 0.1, 0.05),
                       _pinned_timoshenko_hz(1, 1.0, 0.05, 0.1)])
    np.testing.assert_allclose(f[:3], expected, rtol=5e-3)
    # Frame: A = centre of the x = 0 face, x̄ along the beam.
    np.testing.assert_allclose(out["frame"]["origin"], [0, 0.05, 0.025], atol=1e-9)
    np.testing.assert_allclose(out["frame"]["axes"][0], [1, 0, 0], atol=1e-12)


def test_clamped_free_cantilever(ffr_bin, beam):
    out = reduce_json(ffr_bin, beam, "--interface", "fixed=rbe2", "--reference", "clamped:fixed", "-n", "3")
    t = ref.timoshenko_cantilever(1.0, 0.1, 0.05, E, NU, RHO, ref.square_shear_coefficient(NU), modes=2)
    # Bending along the thin direction: modes 1 and 3 (mode 2 is the stiff direction).
    np.testing.assert_allclose(freqs(out)[[0, 2]], t, rtol=1e-2)


def test_configuration_beside_the_mesh_and_overrides(ffr_bin, beam, tmp_path):
    mesh = tmp_path / "part.msh"
    shutil.copy(beam, mesh)
    (tmp_path / "ffr.toml").write_text(
        '[interfaces.tip]\ncoupling = "rbe3"\n[interfaces.fixed]\ncoupling = "rbe2"\n'
        '[reference]\ncondition = "clamped"\ninterface = "fixed"\n'
        '[reduction]\nmethod = "craig-bampton"\nmodes = 6\n')
    out = reduce_json(ffr_bin, mesh)
    assert out["config_file"] == str(tmp_path / "ffr.toml")
    assert [i["name"] for i in out["interfaces"]] == ["tip", "fixed"]
    assert len(out["modes"]) == 6 + 6 and out["dofs"]["boundary"] == 6
    out = reduce_json(ffr_bin, mesh, "-n", "2", "--interface", "tip=rbe2")
    assert len(out["modes"]) == 6 + 2
    assert out["config"]["interfaces"][0] == {"name": "tip", "coupling": "rbe2", "master": None}
    out = reduce_json(ffr_bin, mesh, "--no-config")
    assert out["config_file"] is None and out["config"]["reduction"]["method"] == "modal"
    assert len(out["modes"]) == 12


def test_length_unit_and_master_position(ffr_bin, meshes, tmp_path):
    m = meshgen.beam(meshes / "reduce_beam_m.msh", "tet10", size=0.05)
    mm = meshes / "reduce_beam_mm.msh"
    with meshgen.session("mm"):  # the same mesh, coordinates × 1000
        gmsh.open(str(m))
        gmsh.model.mesh.affineTransform([1000, 0, 0, 0, 0, 1000, 0, 0, 0, 0, 1000, 0])
        meshgen.save(mm)
    cfg = tmp_path / "mm.toml"
    cfg.write_text('[mesh]\nlength_unit = "mm"\n[interfaces.tip]\ncoupling = "rbe3"\nmaster = [1100, 50, 25]\n')
    a = reduce_json(ffr_bin, mm, "--config", cfg, "-n", "6")
    b = reduce_json(ffr_bin, m, "--interface", "tip=rbe3@1.1,0.05,0.025", "-n", "6")
    np.testing.assert_allclose(freqs(a), freqs(b), rtol=1e-9)
    np.testing.assert_allclose(a["interfaces"][0]["master_mesh"], [1.1, 0.05, 0.025], rtol=1e-12)


def test_table_output(ffr_bin, beam):
    text = ffr.run(ffr_bin, "reduce", beam, "-q", "--interface", "fixed=rbe2", "--interface", "tip=rbe3",
                   "--reference", "clamped:fixed", "--method", "guyan").stdout
    assert "clamped at 'fixed'" in text and "guyan" in text
    rows = [line.split() for line in text.splitlines() if line.strip() and line.split()[0].isdigit()]
    assert len(rows) == 6 and all(r[2] == "elastic" for r in rows)
    assert any(line.split()[:3] == ["tip", "rbe3", "57"] or line.split()[:2] == ["tip", "rbe3"] for line in text.splitlines())


def _fails(proc):
    assert proc.returncode != 0
    assert "panicked" not in proc.stderr and "RUST_BACKTRACE" not in proc.stderr, proc.stderr
    return proc.stderr


def test_errors_name_the_key_and_the_valid_choices(ffr_bin, beam, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('[interfaces.tipp]\ncoupling = "rbe2"\n')
    err = _fails(ffr.run(ffr_bin, "reduce", beam, "--config", bad, check=False))
    assert "interfaces.tipp" in err and "surface groups: fixed, tip" in err and "point groups: corner" in err
    bad.write_text('[reduction]\nmethod = "modal"\nmodez = 4\n')
    err = _fails(ffr.run(ffr_bin, "reduce", beam, "--config", bad, check=False))
    assert "bad.toml:3:1" in err and "reduction.modez" in err and "`modes`" in err
    err = _fails(ffr.run(ffr_bin, "reduce", beam, "--reference", "clamped:fixed", check=False))
    assert "'fixed' is not an interface" in err
    err = _fails(ffr.run(ffr_bin, "reduce", beam, "--interface", "tip=rbe9", check=False))
    assert "rbe2 or rbe3" in err
    err = _fails(ffr.run(ffr_bin, "reduce", beam, "--method", "craig-bampton", check=False))
    assert "needs at least one interface" in err
    bad.write_text('[material.steel]\nE = 1e9\n')
    err = _fails(ffr.run(ffr_bin, "reduce", beam, "--config", bad, check=False))
    assert "volume groups: beam" in err


@pytest.fixture(scope="module")
def groups_beam(meshes):
    """A coarse 1 × 0.1 × 0.05 beam (tet10, h = 0.05) with groups for bad
    input: faces 'fixed', 'tip'; the straight edge 'edge' (y = z = 0);
    points 'corner' and 'corner2' (both the vertex (0, 0, 0)) and 'far'
    (1, 0, 0)."""
    path = meshes / "reduce_groups_beam.msh"
    with meshgen.session("reduce_groups_beam"):
        occ = gmsh.model.occ
        vol = occ.addBox(0, 0, 0, 1.0, 0.1, 0.05)
        occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.05)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.05)
        eps = 1e-6

        def at(dim, lo, hi):
            return [t for _, t in gmsh.model.getEntitiesInBoundingBox(*lo, *hi, dim=dim)]

        def point(x, y, z):
            return at(0, (x - eps, y - eps, z - eps), (x + eps, y + eps, z + eps))

        for dim, tags, name in [(3, [vol], "beam"), (2, meshgen._surfaces_at(0, 0.0, eps), "fixed"),
                                (2, meshgen._surfaces_at(0, 1.0, eps), "tip"),
                                (1, at(1, (-eps, -eps, -eps), (1 + eps, eps, eps)), "edge"),
                                (0, point(0, 0, 0), "corner"), (0, point(0, 0, 0), "corner2"),
                                (0, point(1, 0, 0), "far")]:
            gmsh.model.setPhysicalName(dim, gmsh.model.addPhysicalGroup(dim, tags), name)
        return meshgen._finish(path, "tet10")


CLAMPED_TWO = ('[interfaces.fixed]\ncoupling = "rbe2"\n[interfaces.tip]\ncoupling = "rbe2"\n'
               '[reference]\ncondition = "clamped"\ninterface = "fixed"\n')

# (configuration file, expected fragments after "FILE: "); every message names
# the file, the key and what is expected instead.
BAD_CONFIGS = {
    "unknown group": ('[interfaces.tipp]\ncoupling = "rbe3"\n',
                      ["`interfaces.tipp`", "no surface, curve or point group 'tipp'",
                       "surface groups: fixed, tip", "curve groups: edge", "point groups: corner, corner2, far"]),
    "unknown material group": ('[material.steel]\nE = 1e9\n', ["`material.steel`", "volume groups: beam"]),
    "too few nodes": ('[interfaces.corner]\ncoupling = "rbe3"\n',
                      ["`interfaces.corner`", "has 1 node(s)", "at least 3 nodes that are not collinear"]),
    "collinear rbe3": ('[interfaces.edge]\ncoupling = "rbe3"\n',
                       ["`interfaces.edge`", "nodes are collinear", "use a surface group"]),
    "collinear rbe2": ('[interfaces.edge]\ncoupling = "rbe2"\n', ["`interfaces.edge`", "nodes are collinear"]),
    "clamped on no interface": ('[interfaces.fixed]\ncoupling = "rbe2"\n[reference]\ncondition = "clamped"\n'
                                'interface = "tip"\n',
                                ["`reference.interface`", "'tip' is not an interface", "configured interfaces: fixed"]),
    "clamped without interface": ('[reference]\ncondition = "clamped"\n',
                                  ["`reference.interface`", "needs the interface to clamp"]),
    "three-point coincident A B": ('[interfaces.fixed]\ncoupling = "rbe3"\n[reference]\ncondition = "three-point"\n'
                                   'points = ["corner", "corner2", "far"]\n',
                                   ["`reference.points`", "'corner' and B 'corner2' coincide", "distinct"]),
    "three-point coincident A C": ('[interfaces.fixed]\ncoupling = "rbe3"\n[reference]\ncondition = "three-point"\n'
                                   'points = ["corner", "far", "corner2"]\n',
                                   ["`reference.points`", "A 'corner' and C 'corner2' coincide", "distinct"]),
    "three-point unknown point": ('[interfaces.fixed]\ncoupling = "rbe3"\n[reference]\ncondition = "three-point"\n'
                                  'points = ["fixed", "far", "nowhere"]\n',
                                  ["`reference.points`", "'nowhere'", "point groups: corner, corner2, far"]),
    "modal fmax below the first": ('[reduction]\nfmax = 1.0\n',
                                   ["`reduction.fmax`", "no elastic mode below fmax = 1 Hz", "the lowest is",
                                    "raise fmax"]),
    "craig-bampton fmax below the first": (CLAMPED_TWO + '[reduction]\nmethod = "craig-bampton"\nfmax = 1.0\n',
                                           ["`reduction.fmax`", "no fixed-interface normal mode below fmax = 1 Hz",
                                            "the lowest is"]),
    "modal modes = 0": ('[reduction]\nmodes = 0\n', ["`reduction`", "needs at least one mode (modes = 0)"]),
    "guyan with modes": (CLAMPED_TWO + '[reduction]\nmethod = "guyan"\nmodes = 4\n',
                         ["`reduction`", "guyan has no normal modes"]),
    "negative fmax": ('[reduction]\nfmax = -5.0\n', ["`reduction`", "fmax must be a positive frequency"]),
}


@pytest.mark.parametrize("case", sorted(BAD_CONFIGS))
def test_bad_configuration_names_the_file_key_and_expectation(case, ffr_bin, groups_beam, tmp_path):
    text, fragments = BAD_CONFIGS[case]
    cfg = tmp_path / "part.toml"
    cfg.write_text(text)
    err = _fails(ffr.run(ffr_bin, "reduce", groups_beam, "--config", cfg, check=False))
    assert err.startswith(f"error: {cfg}: "), err
    assert err.count("\n") == 1, err  # one line, no backtrace
    for f in fragments:
        assert f in err, f"{f!r} not in {err!r}"


def test_bad_command_line_values_say_command_line(ffr_bin, groups_beam, tmp_path):
    # The same checks for values given by flags; a file beside the mesh
    # that is fine on its own.
    mesh = tmp_path / "part.msh"
    shutil.copy(groups_beam, mesh)
    (tmp_path / "ffr.toml").write_text('[reduction]\nmodes = 4\n')
    for opts, fragments in [
        (["--interface", "edge=rbe3"], ["command line: `interfaces.edge`", "collinear"]),
        (["--interface", "nope=rbe2"], ["command line: `interfaces.nope`", "surface groups: fixed, tip"]),
        (["--fmax", "2"], ["command line: `reduction.fmax`", "below fmax = 2 Hz"]),
        (["-n", "0"], ["command line: `reduction`", "modes = 0"]),
        (["--interface", "fixed=rbe3", "--reference", "three-point:corner,corner2,far"],
         ["command line: `reference.points`", "coincide"]),
    ]:
        err = _fails(ffr.run(ffr_bin, "reduce", mesh, *opts, check=False))
        for f in fragments:
            assert f in err, f"{opts}: {f!r} not in {err!r}"
    # and the file's own keys still name the file
    (tmp_path / "ffr.toml").write_text('[interfaces.corner]\ncoupling = "rbe2"\n')
    err = _fails(ffr.run(ffr_bin, "reduce", mesh, "-n", "3", check=False))
    assert f"{tmp_path / 'ffr.toml'}: `interfaces.corner`" in err, err

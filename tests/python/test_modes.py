"""`ffr-reduce modes` (issue 3): eigenfrequencies, clamped and free-free.

References:

* scikit-fem on the same mesh and element (reference.py), solved with
  scipy's ARPACK in shift-invert mode (``eigsh``, tol 1e-12; σ = 0 clamped,
  slightly negative free-free): same discretisation, so the elastic
  frequencies must agree to 1e-8 relative; rigid-body modes must have the
  same count and |λ| ≤ 1e-6 λ₁ (f ≤ 1e-3 f₁);
* the Timoshenko cantilever (Cowper's κ = 10(1+ν)/(12+11ν) for the square
  section) and Euler–Bernoulli βL = 1.875104, 4.694091, for convergence;
* the cubic symmetry of a structured cube: degenerate clusters (multiplicity
  1, 2, 3) as eigsh finds them.

Also: residuals ≤ 1e-8, the Sturm check, -n, --fmax, JSON vs table, the
12 rigid modes (and the warning) of two disconnected bodies, and clean
errors. Meshes stay ≤ ~11k DOF so that the whole file runs in well under
90 s on 2 cores.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import eigen_reference as er
import ffr
import meshgen
import reference

STEEL = ffr.STEEL
REL = 1e-8        # elastic frequencies against eigsh on skfem's matrices
RESIDUAL = 1e-8   # reported residuals
RIGID = 1e-6      # |λ_rigid| ≤ RIGID · λ₁
N = 10            # modes (elastic ones of a free body) in the comparisons
EXTRA = 8         # reference eigenvalues beyond the requested ones (for --fmax)

# kind: (mesh kwargs of meshgen.beam, skfem intorder: exact on these meshes, as in test_skfem_matrices)
KINDS = {
    "tet4": (dict(size=0.025), 2),
    "tet10": (dict(size=0.04), 4),
    "hex8": (dict(divisions=(20, 4, 2)), 3),
    "hex20": (dict(divisions=(10, 2, 2)), 5),
}
CONDITIONS = ("clamped", "free")

PANIC = re.compile(r"panicked at|stack backtrace|RUST_BACKTRACE|thread '.*' panicked", re.I)


def _freqs(modes, kind=None):
    return np.array([m["frequency_hz"] for m in modes if kind is None or m["kind"] == kind])


def _eigs(modes, kind=None):
    return np.array([m["eigenvalue"] for m in modes if kind is None or m["kind"] == kind])


def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))


def _cond_opts(condition):
    return ["--clamp", "fixed"] if condition == "clamped" else []


# --- fixtures -------------------------------------------------------------

@pytest.fixture(scope="module", params=sorted(KINDS))
def beam(request, meshes, ffr_bin):
    """A beam mesh, our node order, skfem's K and M and the clamped node tags."""
    kind = request.param
    kw, intorder = KINDS[kind]
    path = meshgen.beam(meshes / f"modes_{kind}.msh", kind, **kw)
    ex = ffr.assemble(ffr_bin, path, meshes / f"modes_{kind}_out")
    ref = reference.matrices(path, ex.tags, STEEL["E"], STEEL["nu"], STEEL["rho"], intorder=intorder)
    fixed = meshgen.group_nodes(path, "fixed")
    return dict(kind=kind, path=path, tags=ex.tags, K=ref.K, M=ref.M, fixed=fixed)


@pytest.fixture(scope="module")
def reference_cache():
    return {}


def _reference(beam, condition, cache):
    """eigsh's lowest N + EXTRA (+ 6 rigid) eigenvalues: (rigid, elastic)."""
    key = (beam["kind"], condition)
    if key not in cache:
        if condition == "clamped":
            dofs = er.free_dofs(beam["tags"], beam["fixed"])
            lam = er.lowest(beam["K"], beam["M"], N + EXTRA, sigma=0.0, dofs=dofs)
            cache[key] = (lam[:0], lam)
        else:
            sigma = er.free_sigma(beam["K"], beam["M"])
            lam = er.lowest(beam["K"], beam["M"], 6 + N + EXTRA, sigma=sigma)
            cache[key] = er.split_rigid(lam, 6)
    return cache[key]


@pytest.fixture(params=CONDITIONS)
def solved(request, beam, ffr_bin, reference_cache):
    condition = request.param
    got = er.run_modes(ffr_bin, beam["path"], "-n", N, *_cond_opts(condition))
    rigid, elastic = _reference(beam, condition, reference_cache)
    return dict(beam, condition=condition, got=got, ref_rigid=rigid, ref_elastic=elastic)


# --- against scikit-fem + eigsh -------------------------------------------

def test_frequencies_match_skfem(solved):
    """Issue 3: frequencies equal scikit-fem's (eigsh) to 1e-8, clamped and free-free."""
    s = solved
    name = f"{s['kind']} {s['condition']}"
    modes = s["got"]["modes"]
    f = _freqs(modes, "elastic")
    f_ref = er.hz(s["ref_elastic"][:N])
    assert len(f) == N, f"{name}: {len(f)} elastic modes, wanted {N}"
    err = _rel(f, f_ref)
    assert err.max() <= REL, (f"{name}: frequencies differ from scikit-fem/eigsh by up to {err.max():.2e}\n"
                              f"ours {f}\nref  {f_ref}")
    # the eigenvalues and frequencies of the JSON agree with each other
    lam = _eigs(modes, "elastic")
    np.testing.assert_allclose(np.sqrt(lam) / (2 * math.pi), f, rtol=1e-14)


def test_rigid_modes(solved):
    """Free-free: 6 rigid modes, first, |λ| tiny; clamped: none. The
    reference's rigid modes are counted the same way."""
    s = solved
    got = s["got"]
    modes = got["modes"]
    kinds = [m["kind"] for m in modes]
    lam1 = s["ref_elastic"][0]
    if s["condition"] == "clamped":
        assert got["rigid_modes"] == 0 and "rigid" not in kinds
        return
    # reference: exactly 6 eigenvalues of |λ| ≤ RIGID λ₁
    ref_all = np.concatenate([s["ref_rigid"], s["ref_elastic"]])
    assert np.count_nonzero(np.abs(ref_all) <= RIGID * lam1) == 6
    assert got["rigid_modes"] == 6, f"{s['kind']}: {got['rigid_modes']} rigid modes"
    assert kinds == ["rigid"] * 6 + ["elastic"] * N, f"{s['kind']}: rigid modes not listed first: {kinds}"
    lam_r = _eigs(modes, "rigid")
    assert np.abs(lam_r).max() <= RIGID * lam1, f"{s['kind']}: rigid eigenvalues {lam_r} (λ₁ = {lam1:.4e})"
    assert all(m["frequency_hz"] == 0.0 for m in modes if m["kind"] == "rigid")
    assert got["parts"] == 1 and got["warnings"] == [], got["warnings"]


def test_residuals_and_sturm(solved):
    s = solved
    got = s["got"]
    name = f"{s['kind']} {s['condition']}"
    res = np.array([m["residual"] for m in got["modes"]])
    assert res.max() <= RESIDUAL, f"{name}: residuals up to {res.max():.2e}: {res}"
    st = got["sturm"]
    assert st is not None, f"{name}: no Sturm check reported"
    assert st["passed"] and st["negatives"] == st["expected"], f"{name}: Sturm check {st}"
    lam = _eigs(got["modes"])
    assert st["shift"] > lam.max(), f"{name}: Sturm shift {st['shift']} not above λ_max {lam.max()}"
    # σ' lies below the next reference eigenvalue, so it counts exactly the returned modes
    nxt = s["ref_elastic"][N]
    if st["shift"] < nxt:
        assert st["expected"] == len(lam), f"{name}: Sturm expected {st['expected']}, returned {len(lam)}"


def test_header_fields(solved):
    s = solved
    got = s["got"]
    n = 3 * len(s["tags"])
    assert got["dofs"] == n
    if s["condition"] == "clamped":
        assert got["clamped_groups"] == ["fixed"]
        assert got["clamped_dofs"] == 3 * len(s["fixed"])
    else:
        assert got["clamped_groups"] == [] and got["clamped_dofs"] == 0
    assert got["file"].endswith(s["path"].name)
    assert [m["mode"] for m in got["modes"]] == list(range(1, len(got["modes"]) + 1))
    assert set(got["timings"]) >= {"read", "assemble", "eigen", "eigen_phases"}


@pytest.mark.parametrize("condition", CONDITIONS)
def test_fmax_returns_exactly_the_modes_below(condition, beam, ffr_bin, reference_cache):
    """--fmax alone: every mode below the cutoff, no more (cutoff in the gap
    between reference modes 5 and 6, and one below the first mode)."""
    rigid, elastic = _reference(beam, condition, reference_cache)
    f_ref = er.hz(elastic)
    nrig = len(rigid)
    for below in (5, 0):
        fmax = math.sqrt(f_ref[below - 1] * f_ref[below]) if below else 0.5 * f_ref[0]
        got = er.run_modes(ffr_bin, beam["path"], "--fmax", repr(float(fmax)), *_cond_opts(condition))
        name = f"{beam['kind']} {condition} --fmax {fmax:.6g}"
        f = _freqs(got["modes"], "elastic")
        assert len(f) == below, f"{name}: {len(f)} elastic modes, {below} below the cutoff: {f}"
        assert got["rigid_modes"] == nrig, f"{name}: {got['rigid_modes']} rigid modes"
        if below:
            err = _rel(f, f_ref[:below])
            assert err.max() <= REL, f"{name}: ours {f}, ref {f_ref[:below]}"
            assert f.max() <= fmax
        st = got["sturm"]
        assert st is None or st["passed"], f"{name}: Sturm check {st}"
    # with -n as an upper bound
    fmax = math.sqrt(f_ref[4] * f_ref[5])
    got = er.run_modes(ffr_bin, beam["path"], "--fmax", repr(float(fmax)), "-n", 3, *_cond_opts(condition))
    f = _freqs(got["modes"], "elastic")
    assert len(f) == 3 and _rel(f, f_ref[:3]).max() <= REL, f"--fmax {fmax} -n 3 gave {f}"


@pytest.mark.parametrize("condition", CONDITIONS)
@pytest.mark.parametrize("count", [1, 7, None])
def test_count_is_respected(count, condition, ffr_bin, meshes):
    """-n N gives N modes (elastic ones for a free body, rigid ones listed in
    addition); no -n gives 20."""
    path = meshgen.beam(meshes / "modes_count_hex8.msh", "hex8", divisions=(12, 3, 2))
    opts = ([] if count is None else ["-n", count]) + _cond_opts(condition)
    got = er.run_modes(ffr_bin, path, *opts)
    want = 20 if count is None else count
    kinds = [m["kind"] for m in got["modes"]]
    rig = 6 if condition == "free" else 0
    assert kinds == ["rigid"] * rig + ["elastic"] * want, f"-n {count} {condition}: {kinds}"


@pytest.mark.parametrize("condition", CONDITIONS)
def test_json_and_table_agree(condition, ffr_bin, meshes):
    path = meshgen.beam(meshes / "modes_table_hex20.msh", "hex20", divisions=(8, 2, 2))
    opts = ["-n", 8, *_cond_opts(condition)]
    js = er.run_modes(ffr_bin, path, *opts)
    proc = ffr.run(ffr_bin, "modes", path, *opts)
    tab = er.parse_table(proc.stdout)
    assert len(tab["modes"]) == len(js["modes"]), f"table:\n{proc.stdout}"
    for t, j in zip(tab["modes"], js["modes"]):
        assert t["mode"] == j["mode"] and t["kind"] == j["kind"], (t, j)
        if j["kind"] == "rigid":
            assert t["frequency_hz"] == 0.0
        else:  # 9 significant digits in the table
            assert t["frequency_hz"] == pytest.approx(j["frequency_hz"], rel=1e-8), (t, j)
        assert t["residual"] == pytest.approx(j["residual"], rel=1e-2, abs=1e-300), (t, j)
    st, sj = tab["sturm"], js["sturm"]
    assert st is not None, f"no Sturm line in the table:\n{proc.stdout}"
    assert (st["negatives"], st["expected"], st["passed"]) == (sj["negatives"], sj["expected"], sj["passed"])
    assert st["shift_hz"] == pytest.approx(er.hz(sj["shift"]), rel=1e-5)
    if condition == "clamped":
        assert "clamped (fixed)" in proc.stdout
    else:
        assert "free-free" in proc.stdout
    # The count's own time is reported, and is zero without a count.
    assert js["timings"]["eigen_phases"]["sturm_count"] > 0.0
    # --no-sturm: the same modes, no check
    js2 = er.run_modes(ffr_bin, path, *opts, "--no-sturm")
    assert js2["sturm"] is None
    assert js2["timings"]["eigen_phases"]["sturm_count"] == 0.0
    np.testing.assert_allclose(_eigs(js2["modes"]), _eigs(js["modes"]), rtol=1e-10)


# --- analytic: cantilever ---------------------------------------------------

CANTILEVER = (1.0, 0.05, 0.05)
REFINEMENTS = [(10, 1, 1), (20, 2, 2), (40, 4, 4)]   # 384, 1863, 10995 DOF


def test_cantilever_converges_to_timoshenko(ffr_bin, meshes):
    """Slender square beam (L/h = 20), hex20, clamped at x = 0: the first two
    bending pairs (y and z, equal by symmetry) decrease monotonically under
    nested refinement, approach Timoshenko and end within 0.5 % of it
    (the 3D solid remains ~0.25 % stiffer than the beam theory)."""
    L, b, h = CANTILEVER
    E, nu, rho = STEEL["E"], STEEL["nu"], STEEL["rho"]
    timo = er.timoshenko_cantilever(L, b, h, E, nu, rho, er.square_shear_coefficient(nu), 2)
    eb = er.euler_bernoulli_cantilever(L, b, h, E, rho, 2)
    assert np.all(timo < eb)
    errs, freqs = [], []
    for div in REFINEMENTS:
        path = meshgen.beam(meshes / f"cantilever_{div[0]}.msh", "hex20", dims=CANTILEVER, divisions=div)
        got = er.run_modes(ffr_bin, path, "--clamp", "fixed", "-n", 4)
        f = _freqs(got["modes"])
        assert len(f) == 4
        # two bending pairs: y and z bending coincide on a square section
        assert _rel(f[0], f[1]) <= 1e-6 and _rel(f[2], f[3]) <= 1e-6, f"{div}: not pairs: {f}"
        pair = f[[0, 2]]
        freqs.append(pair)
        errs.append(_rel(pair, timo))
    freqs, errs = np.array(freqs), np.array(errs)
    table = "\n".join(f"  {d}: f = {fr}, error vs Timoshenko {e}, vs Euler-Bernoulli {_rel(fr, eb)}"
                      for d, fr, e in zip(REFINEMENTS, freqs, errs))
    msg = f"Timoshenko {timo}, Euler-Bernoulli {eb}\n{table}"
    assert np.all(np.diff(freqs, axis=0) < 0), f"not monotone under refinement\n{msg}"
    assert np.all(np.diff(errs, axis=0) < 0), f"error does not decrease\n{msg}"
    assert errs[-1].max() <= 5e-3, f"finest mesh more than 0.5 % from Timoshenko\n{msg}"
    # Euler-Bernoulli neglects shear and rotary inertia: close for the first
    # pair, ~1 % high for the second at L/h = 20
    assert _rel(freqs[-1], eb)[0] <= 5e-3 and _rel(freqs[-1], eb)[1] <= 2e-2, msg


# --- symmetry: a free cube --------------------------------------------------

def test_cube_multiplicities(ffr_bin, meshes):
    """Free-free hex20 cube 4×4×4: cubic symmetry gives clusters of 1, 2 and
    3 equal eigenvalues. Ours must have eigsh's clusters (equal to 1e-6)."""
    path = meshgen.block(meshes / "cube_hex20.msh", "hex20", dims=(1.0, 1.0, 1.0), divisions=(4, 4, 4))
    ex = ffr.assemble(ffr_bin, path, meshes / "cube_hex20_out")
    ref = reference.matrices(path, ex.tags, STEEL["E"], STEEL["nu"], STEEL["rho"], intorder=5)
    lam = er.lowest(ref.K, ref.M, 6 + 40, sigma=er.free_sigma(ref.K, ref.M))
    elastic = lam[6:]
    cl = er.clusters(elastic, 1e-6)[:-1]  # the last one may be cut by k
    # the complete clusters covering at least 20 modes
    sizes, total = [], 0
    for c in cl:
        sizes.append(len(c))
        total += len(c)
        if total >= 20:
            break
    assert total >= 20 and {1, 2, 3} <= set(sizes), f"reference clusters {sizes}"
    got = er.run_modes(ffr_bin, path, "-n", total)
    assert got["rigid_modes"] == 6
    ours = _eigs(got["modes"], "elastic")
    assert len(ours) == total
    ours_sizes = [len(c) for c in er.clusters(ours, 1e-6)]
    assert ours_sizes == sizes, (f"cluster multiplicities differ\nours {ours_sizes}\nref  {sizes}\n"
                                 f"ours {er.hz(ours)}\nref  {er.hz(elastic[:total])}")
    err = _rel(er.hz(ours), er.hz(elastic[:total]))
    assert err.max() <= REL, f"cube frequencies differ by {err.max():.2e}"
    res = np.array([m["residual"] for m in got["modes"]])
    assert res.max() <= RESIDUAL and got["sturm"]["passed"]


# --- two bodies -------------------------------------------------------------

def test_two_disconnected_bodies(ffr_bin, meshes):
    """Two boxes in one mesh: 12 rigid modes, reported with a warning, and
    the elastic modes of both bodies (eigsh on skfem's matrices)."""
    path = er.two_boxes(meshes / "two_boxes.msh", "tet4", size=0.04)
    ex = ffr.assemble(ffr_bin, path, meshes / "two_boxes_out")
    ref = reference.matrices(path, ex.tags, STEEL["E"], STEEL["nu"], STEEL["rho"], intorder=2)
    lam = er.lowest(ref.K, ref.M, 12 + N + 2, sigma=er.free_sigma(ref.K, ref.M))
    assert np.count_nonzero(np.abs(lam) <= RIGID * lam[12]) == 12
    got = er.run_modes(ffr_bin, path, "-n", N)
    assert got["parts"] == 2, got["parts"]
    assert got["rigid_modes"] == 12, f"{got['rigid_modes']} rigid modes"
    kinds = [m["kind"] for m in got["modes"]]
    assert kinds == ["rigid"] * 12 + ["elastic"] * N, kinds
    assert np.abs(_eigs(got["modes"], "rigid")).max() <= RIGID * lam[12]
    assert len(got["warnings"]) == 1, got["warnings"]
    w = got["warnings"][0]
    assert "12" in w and "2" in w and "disconnected" in w, w
    err = _rel(_freqs(got["modes"], "elastic"), er.hz(lam[12:12 + N]))
    assert err.max() <= REL, f"two bodies: elastic frequencies differ by {err.max():.2e}"
    assert got["sturm"]["passed"]
    # the table run prints the warning on stderr; -q silences it
    proc = ffr.run(ffr_bin, "modes", path, "-n", 2)
    assert "warning:" in proc.stderr and "disconnected" in proc.stderr, proc.stderr
    assert "warning" not in ffr.run(ffr_bin, "modes", path, "-n", 2, "-q").stderr


# --- errors -----------------------------------------------------------------

def _clean_failure(proc, what):
    assert proc.returncode not in (0, 101), f"{what}: exit code {proc.returncode}\n{proc.stdout}\n{proc.stderr}"
    assert not PANIC.search(proc.stderr), f"{what}: panic output:\n{proc.stderr}"
    assert proc.stderr.strip(), f"{what}: no message on stderr"


@pytest.mark.parametrize("clamps", [["nosuch"], ["fixed", "nosuch"]])
def test_unknown_clamp_group_lists_valid_names(clamps, ffr_bin, meshes):
    path = meshgen.beam(meshes / "modes_err.msh", "tet4", size=0.05)
    args = [a for c in clamps for a in ("--clamp", c)]
    for extra in ([], ["--json"]):
        proc = ffr.run(ffr_bin, "modes", path, *args, *extra, check=False)
        _clean_failure(proc, f"--clamp {clamps}")
        assert "nosuch" in proc.stderr, proc.stderr
        for name in ("beam", "fixed", "tip"):
            assert name in proc.stderr, f"valid group {name!r} not listed:\n{proc.stderr}"
        assert proc.stdout == "", f"output on stdout despite the error:\n{proc.stdout}"


@pytest.mark.parametrize("opts", [
    ["-n", "0"],
    ["--fmax", "-5"],
    ["--fmax", "0"],
    ["--fmax", "nan"],
    ["-n", "100000"],              # more modes than DOFs
    ["--clamp", "beam"],           # every node fixed: nothing left to solve
    ["--clamp", "fixed", "-n", "100000"],
])
def test_bad_requests_fail_cleanly(opts, ffr_bin, meshes):
    path = meshgen.beam(meshes / "modes_err.msh", "tet4", size=0.05)
    _clean_failure(ffr.run(ffr_bin, "modes", path, *opts, check=False), " ".join(opts))

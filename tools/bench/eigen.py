#!/usr/bin/env python3
"""Eigen-solver benchmark (issue 3): ffr-reduce against scipy/ARPACK and CalculiX.

Problem: the clamped tet10 beam 1 x 0.1 x 0.05 m, mesh size 0.01 (about
41k nodes, 122k DOF; tools/bench/make_bench_mesh.py), group 'fixed' (x = 0)
clamped, the 20 lowest modes, steel.

    tools/.venv/bin/python tools/bench/eigen.py [--size H] [--modes 20] [--big]
                                                [--no-scipy] [--no-ccx]

Methods, all on the same mesh:

1. ours: `ffr-reduce modes MESH --clamp fixed -n 20 --json -v`: wall time
   and peak RSS of the whole command (os.wait4), and its phases (read,
   assemble, eigen = symbolic + factor + solves + orthogonalisation +
   Rayleigh-Ritz + Sturm). The ratio eigen / factor says how many of our
   numeric LLT factorisations the whole solve costs; the issue's unit is
   faer's own supernodal LLT of the same K (AMD ordering, numeric phase,
   best of 2), timed by `examples/eigen_bench.rs --reference-only` in the
   same script.
2. scipy: K, M from `ffr-reduce assemble --export-mtx` (so both solve
   exactly the same matrices), clamped by deleting the DOFs of the 'fixed'
   nodes (nodes.txt + the gmsh group), then eigsh in shift-invert mode
   (sigma = 0, ARPACK, tol --eigsh-tol) with a CHOLMOD supernodal Cholesky
   (scikit-sparse) of K: symbolic analysis, numeric factorisation and ARPACK
   timed separately. Runs in a child process so that its peak RSS is its own
   and so that CHOLMOD can be pointed at OpenBLAS (LD_LIBRARY_PATH):
   Debian's libopenblas0-pthread, apt-get installed when missing and running
   as root (--reference-blas puts Debian's reference BLAS,
   /usr/lib/x86_64-linux-gnu/blas, first instead, even where the
   alternatives point libblas.so.3 at OpenBLAS). With the reference BLAS the
   supernodal kernels are several times slower, which the output says.
   The child runs with OPENBLAS_NUM_THREADS=1 (scipy's bundled OpenBLAS,
   ARPACK's small dense work) and gives CHOLMOD's OpenBLAS all cores for the
   factorisation only: two multithreaded OpenBLAS pools spinning against
   each other made ARPACK ~10x slower on 2 cores.
   scikit-sparse is installed into the running venv on demand (Debian
   bookworm's SuiteSparse 5.12 needs scikit-sparse < 0.5; the build needs
   libsuitesparse-dev, apt-get installed when missing and running as root).
   Without scikit-sparse: eigsh + SuperLU (splu), labelled as such.
3. CalculiX: `ccx` *FREQUENCY on the same mesh (C3D10, tests/python/
   calculix.py writes the input), end to end (reading the input, assembly,
   SPOOLES factorisation, ARPACK), all cores.

Frequencies: ours must match eigsh to 1e-6 relative (identical matrices);
CalculiX's C3D10 uses a 4-point rule for the mass matrix, so differences of
~1e-4 are expected and only printed.

--repeat N: best of N runs for ours and scipy (the machine may be shared).
--pairs N: N alternating pairs of our whole command (best of 2 runs by the
eigen phase) and faer's reference factorisation (best of its 2), in ABBA
order (ours first in odd pairs, the reference first in even ones), then each
pair's ratio eigen / faer, the median and range of the ratios, and how many
whole commands took at most 6 s. On a shared machine both sides of a pair
see about the same load; best-of-N figures taken minutes apart do not.
--size H: another mesh size; --big: the ~1M-DOF variant (size 0.005): ours
only (time and peak memory).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import median

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(ROOT / "tests" / "python"))

from make_bench_mesh import bench_mesh, cache_dir  # noqa: E402

E, NU, RHO = 210e9, 0.3, 7850.0
OPENBLAS_DIRS = ["/usr/lib/x86_64-linux-gnu/openblas-pthread", "/usr/lib/x86_64-linux-gnu/openblas-openmp",
                 "/usr/lib/x86_64-linux-gnu/openblas-serial"]


# --- running and measuring a child ------------------------------------------

def paired_runs(mesh: Path, modes: int, pairs: int) -> None:
    """Alternating pairs (ABBA) of our whole command (best of 2) and faer's reference LLT (best of 2);
    prints the pairs and the median and range of eigen / faer and of the whole command's time."""
    def run_ours():
        # Best of 2 by the eigen phase, as the reference is the best of its 2 factorisations.
        o = ours(mesh, modes, repeat=2)
        st = o["json"].get("sturm")
        return dict(wall=o["wall"], eigen=o["json"]["timings"]["eigen"], rss=o["rss"],
                    sturm=bool(st and st["passed"]))

    def spread(xs):
        """Median and range, formatted."""
        xs = sorted(xs)
        return f"{median(xs):.2f}", f"{xs[0]:.2f}-{xs[-1]:.2f}"

    rows = []
    for i in range(pairs):
        if i % 2 == 0:
            o, f = run_ours(), faer_reference(mesh)
        else:
            f, o = faer_reference(mesh), run_ours()
        if f is None:
            print("  (no faer reference: --pairs needs examples/eigen_bench)")
            return
        rows.append((o, f))
        print(f"  pair {i + 1}: ours whole {o['wall']:.2f} s, eigen {o['eigen']:.2f} s "
              f"(Sturm {'passed' if o['sturm'] else 'FAILED'}); faer LLT {f:.2f} s; "
              f"eigen / faer {o['eigen'] / f:.2f}; load {load_average()}", flush=True)
    n = len(rows)
    ratios = [o["eigen"] / f for o, f in rows]
    walls = [o["wall"] for o, _ in rows]
    (rm, rr), (em, er), (wm, wr), (fm, fr) = (
        spread(ratios), spread(o["eigen"] for o, _ in rows), spread(walls), spread(f for _, f in rows))
    print(f"pairs: {n}; eigen / faer median {rm} (range {rr}; {sum(r <= 2.0 for r in ratios)} of {n} at most 2, "
          f"the target)")
    print(f"  ours: eigen phase median {em} s ({er}); whole command median {wm} s ({wr}; "
          f"{sum(w <= 6.0 for w in walls)} of {n} at most 6 s, the target); "
          f"peak RSS {max(o['rss'] for o, _ in rows):,.0f} MiB")
    print(f"  faer's numeric LLT (AMD, best of 2 per run): median {fm} s ({fr})")


def faer_reference(mesh: Path):
    """faer's own numeric supernodal LLT of the clamped K (AMD), best of 2, from examples/eigen_bench."""
    exe = ROOT / "target" / "release" / "examples" / "eigen_bench"
    if not exe.exists():
        print("  (examples/eigen_bench not built: no faer reference factorisation)")
        return None
    out = subprocess.run([str(exe), str(mesh), "--clamp", "--reference-only"], capture_output=True,
                         text=True, check=True).stdout
    for line in out.splitlines():
        if line.startswith("reference LL"):
            return float(line.split("numeric")[1].split()[0])
    return None


def run_measured(cmd, *, env=None, cwd=None):
    """Run cmd with os.wait4 (per-child rusage); returns (wall s, peak RSS MiB, stdout text, stderr text)."""
    with tempfile.TemporaryFile("w+") as fo, tempfile.TemporaryFile("w+") as fe:
        t0 = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=fo, stderr=fe, env=env, cwd=cwd, text=True)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        p.returncode = os.waitstatus_to_exitcode(status)
        fo.seek(0)
        fe.seek(0)
        out, err = fo.read(), fe.read()
    if p.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} exited {p.returncode}\n{out[-3000:]}\n{err[-3000:]}")
    return wall, ru.ru_maxrss / 1024.0, out, err


def binary() -> str:
    return os.environ.get("FFR_REDUCE_BIN", str(ROOT / "target" / "release" / "ffr-reduce"))


def load_average() -> str:
    a = os.getloadavg()
    return f"{a[0]:.2f} {a[1]:.2f} {a[2]:.2f} (1/5/15 min) on {os.cpu_count()} CPUs"


# --- 1. ours ----------------------------------------------------------------

def ours(mesh: Path, modes: int, repeat: int = 1, extra=()):
    """Best (by eigen phase) of `repeat` runs; peak RSS is the largest seen."""
    cmd = [binary(), "modes", str(mesh), "--clamp", "fixed", "-n", str(modes), "--json", "-v", "-q", *extra]
    best, rss_max = None, 0.0
    for _ in range(repeat):
        wall, rss, out, _ = run_measured(cmd)
        j = json.loads(out)
        rss_max = max(rss_max, rss)
        if best is None or j["timings"]["eigen"] < best["json"]["timings"]["eigen"]:
            best = dict(wall=wall, json=j)
    return dict(best, rss=rss_max, cmd=" ".join(cmd))


# --- 2. scipy eigsh ---------------------------------------------------------

def apt_install(package: str, purpose: str) -> bool:
    """apt-get install a Debian package (root only), for `purpose`."""
    if os.geteuid() != 0 or not shutil.which("apt-get"):
        print(f"  ({purpose} needs {package}: apt-get install -y {package})")
        return False
    print(f"  installing {package} (apt-get) for {purpose} ...", flush=True)
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    cmd = ["apt-get", "install", "-y", "-q", "--no-install-recommends", package]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        subprocess.run(["apt-get", "update", "-q"], env=env, capture_output=True)
        r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        print(f"  apt-get install {package} failed:\n{r.stderr[-1500:]}")
        return False
    return True


def ensure_sksparse() -> bool:
    """Import scikit-sparse, installing it (and libsuitesparse-dev) when missing."""
    try:
        import sksparse.cholmod  # noqa: F401
        return True
    except ImportError:
        pass
    if not Path("/usr/include/suitesparse/cholmod.h").exists():
        if not apt_install("libsuitesparse-dev", "scikit-sparse"):
            return False
    # SuiteSparse 7 API for scikit-sparse 0.5; Debian bookworm ships 5.x
    spec = "scikit-sparse"
    try:
        hdr = Path("/usr/include/suitesparse/SuiteSparse_config.h").read_text()
        major = int(next(l.split()[-1] for l in hdr.splitlines() if l.startswith("#define SUITESPARSE_MAIN_VERSION")))
        if major < 7:
            spec = "scikit-sparse<0.5"
    except Exception:
        pass
    print(f"  pip install '{spec}' into {sys.prefix} ...", flush=True)
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--disable-pip-version-check", spec],
                       capture_output=True, text=True)
    if r.returncode != 0:
        print(f"  pip install {spec} failed:\n{r.stdout[-800:]}{r.stderr[-1500:]}")
        return False
    try:
        import sksparse.cholmod  # noqa: F401
        return True
    except ImportError as e:
        print(f"  scikit-sparse does not import after installing: {e}")
        return False


def export_matrices(mesh: Path, outdir: Path) -> float:
    t0 = time.perf_counter()
    subprocess.run([binary(), "assemble", str(mesh), "--export-mtx", str(outdir), "-q"], check=True)
    return time.perf_counter() - t0


def set_blas_threads(n: int) -> bool:
    """Threads of the system OpenBLAS that CHOLMOD calls (not scipy's own).

    The child runs with OPENBLAS_NUM_THREADS=1, so scipy's bundled OpenBLAS
    (ARPACK's small BLAS-2 work) stays sequential: two multithreaded OpenBLAS
    pools spinning against each other made ARPACK ~10x slower on 2 cores.
    CHOLMOD's supernodal factorisation gets all cores through this call."""
    import ctypes
    for line in Path("/proc/self/maps").read_text().splitlines():
        lib = line.split()[-1]
        if "libopenblas" in lib and "scipy_openblas" not in lib:
            ctypes.CDLL(lib).openblas_set_num_threads(int(n))
            return True
    return False


def scipy_worker(args) -> None:
    """Child process: read K, M, clamp, factor, eigsh; print one JSON line."""
    import numpy as np
    import scipy.io
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    import meshgen

    t0 = time.perf_counter()
    K = sp.csc_matrix(scipy.io.mmread(str(args.mtx / "K.mtx")))
    M = sp.csc_matrix(scipy.io.mmread(str(args.mtx / "M.mtx")))
    tags = np.loadtxt(args.mtx / "nodes.txt", dtype=np.int64, ndmin=1)
    fixed = meshgen.group_nodes(args.mesh, "fixed")
    nodes = np.array([i for i, t in enumerate(tags) if int(t) not in fixed], dtype=np.int64)
    dofs = np.sort(np.concatenate([3 * nodes + c for c in range(3)]))
    K = K[dofs][:, dofs].tocsc()
    M = M[dofs][:, dofs].tocsc()
    t_read = time.perf_counter() - t0
    res = dict(dofs=int(K.shape[0]), read=t_read)

    if args.solver == "cholmod":
        from sksparse.cholmod import analyze
        # all cores for the factorisation (like ours); see set_blas_threads
        res["factor_threads"] = os.cpu_count() if set_blas_threads(os.cpu_count()) else "?"
        t = time.perf_counter()
        f = analyze(K, mode="supernodal")
        res["symbolic"] = time.perf_counter() - t
        t = time.perf_counter()
        f.cholesky_inplace(K)
        res["factor"] = time.perf_counter() - t
        set_blas_threads(1)
        L = f.L()
        res["factor_nnz"] = int(L.nnz)
        res["ordering"] = "CHOLMOD default (AMD / METIS, best of)"
        solve = f  # f(b) solves K x = b (with the fill-reducing permutation)
        del L
    else:
        t = time.perf_counter()
        lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A")
        res["symbolic"] = 0.0
        res["factor"] = time.perf_counter() - t  # SuperLU: symbolic + numeric together
        res["factor_nnz"] = int(lu.L.nnz + lu.U.nnz)
        res["ordering"] = "SuperLU MMD_AT_PLUS_A"
        solve = lu.solve

    calls = [0]

    def apply(b):
        calls[0] += 1
        return solve(b)

    op = spla.LinearOperator(K.shape, matvec=apply, dtype=float)
    v0 = np.random.default_rng(1).standard_normal(K.shape[0])
    t = time.perf_counter()
    lam = spla.eigsh(K, k=args.modes, M=M, sigma=0.0, which="LM", OPinv=op, tol=args.eigsh_tol,
                     v0=v0, return_eigenvectors=False)
    res["arpack"] = time.perf_counter() - t
    res["eigenvalues"] = sorted(float(x) for x in lam)
    res["solves"] = calls[0]
    # BLAS actually loaded (CHOLMOD's supernodal kernels)
    maps = Path("/proc/self/maps").read_text().splitlines()
    res["blas"] = sorted({l.split()[-1] for l in maps
                          if ("libblas" in l or "openblas" in l.lower()) and "scipy_openblas" not in l})
    print(json.dumps(res))


REFERENCE_BLAS_DIR = "/usr/lib/x86_64-linux-gnu/blas"


def openblas_dir(install: bool = False):
    """Debian's OpenBLAS for CHOLMOD, installed (libopenblas0-pthread) when
    missing and `install`: the reference BLAS would make CHOLMOD several
    times slower, a weaker reference than a user would have."""
    def installed():
        return next((d for d in OPENBLAS_DIRS if Path(d, "libblas.so.3").exists()), None)

    found = installed()
    if found is None and install and apt_install("libopenblas0-pthread", "CHOLMOD's BLAS"):
        found = installed()
    return found


def scipy_eigsh(mesh: Path, mtx: Path, modes: int, tol: float, repeat: int = 1, reference_blas: bool = False):
    solver = "cholmod" if ensure_sksparse() else "splu"
    env = dict(os.environ)
    # The BLAS directory put first on CHOLMOD's search path: Debian's
    # reference BLAS with --reference-blas (also when the alternatives point
    # libblas.so.3 at OpenBLAS), else OpenBLAS.
    ob = None
    if solver == "cholmod" and reference_blas:
        ob = REFERENCE_BLAS_DIR if Path(REFERENCE_BLAS_DIR, "libblas.so.3").exists() else None
    elif solver == "cholmod":
        ob = openblas_dir(install=True)
    if ob:
        env["LD_LIBRARY_PATH"] = ob + (":" + env["LD_LIBRARY_PATH"] if env.get("LD_LIBRARY_PATH") else "")
    env["OPENBLAS_NUM_THREADS"] = "1"  # raised for CHOLMOD's factorisation only (set_blas_threads)
    cmd = [sys.executable, __file__, "--scipy-worker", "--mesh", str(mesh), "--mtx", str(mtx),
           "--modes", str(modes), "--eigsh-tol", repr(tol), "--solver", solver]
    best = None
    for _ in range(repeat):
        wall, rss, out, _ = run_measured(cmd, env=env)
        res = json.loads(out.strip().splitlines()[-1])
        res.update(wall=wall, rss=rss, solver=solver)
        total = res["symbolic"] + res["factor"] + res["arpack"]
        if best is None or total < best["symbolic"] + best["factor"] + best["arpack"]:
            best = res
    return best


# --- 3. CalculiX --------------------------------------------------------------

def calculix_run(mesh: Path, modes: int, workdir: Path):
    import calculix
    import meshgen
    if not calculix.available():
        return None
    coords, elements = meshgen.read_msh(mesh)
    fixed = meshgen.group_nodes(mesh, "fixed")
    calculix.write_inp(workdir / "job.inp", coords, elements, fixed, E, NU, RHO, modes)
    n = str(os.cpu_count())
    env = dict(os.environ, OMP_NUM_THREADS=n, CCX_NPROC_EQUATION_SOLVER=n, CCX_NPROC_STIFFNESS=n)
    wall, rss, out, _ = run_measured(["ccx", "-i", "job"], env=env, cwd=workdir)
    lam = calculix.parse_eigenvalues((workdir / "job.dat").read_text())
    return dict(wall=wall, rss=rss, eigenvalues=[float(x) for x in lam], threads=n)


# --- report -------------------------------------------------------------------

def hz(lam):
    return [math.sqrt(max(l, 0.0)) / (2 * math.pi) for l in lam]


def ensure_mesh(size: float, cache: Path | None) -> Path:
    """The benchmark mesh, regenerated if a cached copy lacks the 'fixed' group."""
    mesh = bench_mesh(cache or cache_dir(), size=size)
    info = json.loads(subprocess.run([binary(), "info", str(mesh), "--json"], capture_output=True,
                                     text=True, check=True).stdout)
    names = {g["name"] for g in info.get("groups", info.get("physical_groups", []))}
    if "fixed" not in names:
        print(f"  cached {mesh.name} has no 'fixed' group ({sorted(names)}): regenerating")
        mesh = bench_mesh(cache or cache_dir(), size=size, force=True)
    return mesh


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=float, default=0.01, help="gmsh mesh size [m] (default 0.01)")
    ap.add_argument("--big", action="store_true", help="the ~1M-DOF variant (size 0.005): ours only")
    ap.add_argument("--modes", type=int, default=20, help="number of modes (default 20)")
    ap.add_argument("--eigsh-tol", type=float, default=1e-10, help="ARPACK tol (default 1e-10)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs of ours and of scipy, best taken (default 1; CalculiX runs once)")
    ap.add_argument("--pairs", type=int, default=0,
                    help="alternating pairs of our whole command and faer's reference factorisation, "
                         "with the median of the ratios (default 0: none)")
    ap.add_argument("--no-scipy", action="store_true", help="skip scipy eigsh")
    ap.add_argument("--no-ccx", action="store_true", help="skip CalculiX")
    ap.add_argument("--no-build", action="store_true", help="do not run cargo build --release first")
    ap.add_argument("--reference-blas", action="store_true",
                    help="run CHOLMOD on Debian's reference BLAS (/usr/lib/x86_64-linux-gnu/blas), "
                         "the configuration of the issue's reference figures")
    ap.add_argument("--cache", type=Path, default=None, help="mesh cache directory (default: target/bench-meshes)")
    # internal: the scipy child process
    ap.add_argument("--scipy-worker", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--mesh", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--mtx", type=Path, help=argparse.SUPPRESS)
    ap.add_argument("--solver", default="cholmod", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.scipy_worker:
        return scipy_worker(args)
    if args.big:
        args.size, args.no_scipy, args.no_ccx = 0.005, True, True

    if not args.no_build:
        subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
        subprocess.run(["cargo", "build", "--release", "-q", "--examples"], cwd=ROOT, check=True)
    print(f"load average before: {load_average()}; binary {binary()}")
    t = time.perf_counter()
    mesh = ensure_mesh(args.size, args.cache)
    print(f"mesh: {mesh} ({time.perf_counter() - t:.1f} s to get)")

    if args.pairs > 0 and not args.big:
        print(f"alternating pairs, ours and faer's reference ({args.pairs}):", flush=True)
        paired_runs(mesh, args.modes, args.pairs)

    o = ours(mesh, args.modes, args.repeat)
    j = o["json"]
    tm, ph = j["timings"], j["timings"]["eigen_phases"]
    print(f"mesh: {j['dofs']} DOF, {j['clamped_dofs']} clamped -> {j['dofs'] - j['clamped_dofs']} free; "
          f"{args.modes} modes; load now {load_average()}")
    lam_o = [m["eigenvalue"] for m in j["modes"]]
    res_max = max(m["residual"] for m in j["modes"])
    st = j.get("sturm")
    print(f"ours: {len(lam_o)} modes, f = {hz(lam_o)[0]:.6g} .. {hz(lam_o)[-1]:.6g} Hz, max residual {res_max:.1e}, "
          f"Sturm {'passed' if st and st['passed'] else st}; shift {j['shift']:.3e}; "
          f"{ph.get('block_solves', '?')} block solves ({ph.get('rhs_solved', '?')} columns), "
          f"{ph.get('cycles', '?')} cycle(s)")

    rows = []  # (method, seconds, reference key for the ratio)
    rows.append(("ours: ffr-reduce modes, whole command (wall)", o["wall"], "wall"))
    rows.append(("ours:   read + assemble", tm["read"] + tm["assemble"], "eigen"))
    rows.append(("ours:   eigen phase", tm["eigen"], "eigen"))
    labels = {"factor": "factor (LLT, numeric)", "sturm": "sturm (after the iteration)"}
    for k in ("symbolic", "factor", "solve", "orthogonalisation", "rayleigh_ritz", "sturm"):
        rows.append((f"ours:     {labels.get(k, k)}", ph[k], "eigen"))
    if "sturm_count" in ph:
        # Beside the iteration the count shares the cores with it: its own
        # wall time is mostly hidden in the phases above.
        rows.append(("ours:     sturm count, its own wall time (beside the iteration)",
                     ph["sturm_count"], "eigen"))
    # A second run without the Sturm check (not for --big: too long).
    o_ns = o if args.big else ours(mesh, args.modes, args.repeat, extra=("--no-sturm",))
    tm_ns, ph_ns = o_ns["json"]["timings"], o_ns["json"]["timings"]["eigen_phases"]
    if not args.big:
        rows.append(("ours:   eigen phase, run with --no-sturm", tm_ns["eigen"], "eigen"))
        rows.append(("ours:     its factor (LLT, numeric)", ph_ns["factor"], "eigen"))
    mem = [("ours", o["rss"])]
    faer_ref = None if args.big else faer_reference(mesh)
    if faer_ref is not None:
        rows.append(("faer's own supernodal LLT of K (AMD), numeric: the issue's unit", faer_ref, "eigen"))

    sc = cc = None
    if not args.no_scipy:
        print("scipy: exporting K, M ...", flush=True)
        with tempfile.TemporaryDirectory(prefix="ffr-bench-") as d:
            t_exp = export_matrices(mesh, Path(d))
            print(f"  assemble --export-mtx {t_exp:.1f} s; reading + eigsh in a child process ...", flush=True)
            sc = scipy_eigsh(mesh, Path(d), args.modes, args.eigsh_tol, args.repeat, args.reference_blas)
        lab = "CHOLMOD" if sc["solver"] == "cholmod" else "SuperLU (FALLBACK: no scikit-sparse)"
        rows.append((f"scipy eigsh + {lab}: symbolic", sc["symbolic"], "eigen"))
        rows.append((f"scipy eigsh + {lab}: numeric factor ({sc.get('factor_threads', 1)} threads)",
                     sc["factor"], "eigen"))
        rows.append((f"scipy eigsh + {lab}: ARPACK (tol {args.eigsh_tol:g}, {sc['solves']} solves)",
                     sc["arpack"], "eigen"))
        rows.append((f"scipy eigsh + {lab}: factor + ARPACK", sc["symbolic"] + sc["factor"] + sc["arpack"], "eigen"))
        mem.append((f"scipy child (incl. mmread of K, M: {sc['read']:.1f} s)", sc["rss"]))
    if not args.no_ccx:
        print("CalculiX: writing the input and running ccx ...", flush=True)
        with tempfile.TemporaryDirectory(prefix="ffr-bench-ccx-") as d:
            cc = calculix_run(mesh, args.modes, Path(d))
        if cc is None:
            print("  ccx not installed (apt-get install calculix-ccx): skipped")
        else:
            rows.append((f"CalculiX ccx C3D10 *FREQUENCY, end to end ({cc['threads']} threads)", cc["wall"], "wall"))
            mem.append(("CalculiX ccx", cc["rss"]))

    ref = {"wall": o["wall"], "eigen": tm["eigen"]}
    print()
    print(f"{'method':<66} {'time [s]':>9} {'ratio':>8}")
    for name, t, key in rows:
        print(f"{name:<66} {t:>9.3f} {t / ref[key]:>7.2f}x")
    print("  ratio: to our whole command for end-to-end rows, to our eigen phase otherwise")
    print(f"ours: eigen / factor = {tm['eigen'] / ph['factor']:.2f} numeric factorisations' worth "
          f"(factor {ph['factor']:.3f} s; includes any reshift); without the Sturm check "
          f"{tm_ns['eigen'] / ph_ns['factor']:.2f}")
    if faer_ref is not None:
        print(f"ours: eigen / faer's numeric LLT (AMD) = {tm['eigen'] / faer_ref:.2f} (target 2); "
              f"our numeric factorisation / faer's = {ph['factor'] / faer_ref:.2f}")
    if sc:
        ref_sc = sc["symbolic"] + sc["factor"] + sc["arpack"]
        print(f"ours / (CHOLMOD + ARPACK): eigen phase {tm['eigen'] / ref_sc:.2f}, "
              f"without the Sturm check {tm_ns['eigen'] / ref_sc:.2f}")
    if sc:
        print(f"numeric factorisation: ours {ph['factor']:.3f} s vs {sc['solver']} {sc['factor']:.3f} s "
              f"(ratio {sc['factor'] / ph['factor']:.2f}); factor nnz {sc['factor_nnz']:,} ({sc['ordering']}); "
              f"BLAS seen by CHOLMOD: {', '.join(sc['blas']) or '?'}")
        if sc["solver"] == "cholmod" and not any("openblas" in b for b in sc["blas"]):
            print("  NOTE: CHOLMOD ran on the reference BLAS (no libopenblas0-pthread): its supernodal "
                  "factorisation is slower than it would be with an optimised BLAS")
    print("peak memory (max RSS): " + "; ".join(f"{n} {m:,.0f} MiB" for n, m in mem))

    print()
    f_o = hz(lam_o)
    if sc:
        lam_s = sc["eigenvalues"]
        if sc["dofs"] != j["dofs"] - j["clamped_dofs"]:
            print(f"!! scipy problem has {sc['dofs']} DOF, ours {j['dofs'] - j['clamped_dofs']}")
        err = max(abs(a - b) / b for a, b in zip(f_o, hz(lam_s)))
        print(f"frequencies ours vs eigsh: max relative difference {err:.2e} "
              f"({'OK' if err <= 1e-6 and len(lam_s) == len(lam_o) else 'MISMATCH'} at 1e-6)")
    if cc:
        f_c = hz(cc["eigenvalues"])
        d = [(a - b) / b for a, b in zip(f_o, f_c)]
        print(f"frequencies ours vs CalculiX (C3D10 reduced-integration mass): max |rel| {max(map(abs, d)):.2e}")
    print(f"{'mode':>4} {'ours [Hz]':>14} " + (f"{'eigsh [Hz]':>14} " if sc else "") + (f"{'ccx [Hz]':>14} {'(ccx-ours)/ours':>16}" if cc else ""))
    for i, f in enumerate(f_o):
        line = f"{i + 1:>4} {f:>14.8f} "
        if sc and i < len(sc["eigenvalues"]):
            line += f"{hz(sc['eigenvalues'])[i]:>14.8f} "
        if cc and i < len(cc["eigenvalues"]):
            fc = hz(cc["eigenvalues"])[i]
            line += f"{fc:>14.6f} {(fc - f) / f:>16.2e}"
        print(line)
    print(f"load average after: {load_average()}")


if __name__ == "__main__":
    main()

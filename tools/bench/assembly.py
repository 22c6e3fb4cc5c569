#!/usr/bin/env python3
"""Assembly benchmark: ffr-reduce against scikit-fem on the same tet10 mesh, same run.

Problem (issue 2): the beam 1 x 0.1 x 0.05 m meshed with tet10, size 0.01
(about 25k elements, 122k DOF). Prints our best-of-N assembly time of K and M
(elements per second), scikit-fem's time for K and M on the same mesh, and the
ratio. Run with the test venv: tools/.venv/bin/python tools/bench/assembly.py
"""
import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from make_bench_mesh import bench_mesh, cache_dir  # noqa: E402


def ours(binary: str, mesh: Path, repeat: int):
    best = None
    for _ in range(repeat):
        r = subprocess.run([binary, "assemble", str(mesh)], capture_output=True, text=True, check=True)
        m = re.search(r"(\d+) nodes, (\d+) elements, (\d+) DOF; read ([\d.]+) s, assembled K and M in ([\d.]+) s", r.stderr)
        if not m:
            sys.exit(f"unexpected output: {r.stderr}")
        t = float(m.group(5))
        best = t if best is None else min(best, t)
        info = dict(nodes=int(m.group(1)), elements=int(m.group(2)), dofs=int(m.group(3)), read=float(m.group(4)))
    return best, info


def skfem_time(mesh: Path):
    import meshio
    import numpy as np
    import skfem
    from skfem.models.elasticity import lame_parameters, linear_elasticity
    from skfem.helpers import dot

    m = meshio.read(mesh)
    tets = m.cells_dict["tetra10"][:, :4]
    used = np.unique(tets)
    remap = np.full(m.points.shape[0], -1)
    remap[used] = np.arange(used.size)
    sk = skfem.MeshTet(m.points[used].T, remap[tets].T)
    t0 = time.perf_counter()
    basis = skfem.Basis(sk, skfem.ElementVector(skfem.ElementTetP2()))

    @skfem.BilinearForm
    def mass(u, v, w):
        return 7850.0 * dot(u, v)

    K = linear_elasticity(*lame_parameters(210e9, 0.3)).assemble(basis)
    M = mass.assemble(basis)
    return time.perf_counter() - t0, K.shape[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", type=float, default=0.01, help="gmsh mesh size [m] (default 0.01)")
    ap.add_argument("--repeat", type=int, default=5, help="runs of ours, best taken (default 5)")
    ap.add_argument("--no-skfem", action="store_true", help="skip the scikit-fem reference")
    ap.add_argument("--cache", type=Path, default=None, help="mesh cache directory (default: target/bench-meshes)")
    args = ap.parse_args()
    binary = os.environ.get("FFR_REDUCE_BIN", str(ROOT / "target" / "release" / "ffr-reduce"))
    subprocess.run(["cargo", "build", "--release", "-q"], cwd=ROOT, check=True)
    mesh = bench_mesh(args.cache or cache_dir(), size=args.size)
    t, info = ours(binary, mesh, args.repeat)
    print(f"mesh: {mesh.name}: {info['nodes']} nodes, {info['elements']} tet10, {info['dofs']} DOF")
    print(f"ffr-reduce: K and M in {t:.3f} s (best of {args.repeat}), {info['elements'] / t:,.0f} elements/s; mesh read {info['read']:.3f} s")
    if not args.no_skfem:
        ts, ndof = skfem_time(mesh)
        assert ndof == info["dofs"], (ndof, info["dofs"])
        print(f"scikit-fem: K and M in {ts:.3f} s, {info['elements'] / ts:,.0f} elements/s")
        print(f"speed-up vs scikit-fem (same run): {ts / t:.1f}x")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Reduction benchmark (issue 4): Craig-Bampton with two 6-DOF interfaces and
20 normal modes on the ≈ 122k-DOF tet10 beam, against the plain 20-mode eigen
solve of the eigen issue, measured in the same process.

    tools/.venv/bin/python tools/bench/reduce.py [--modes 20] [--repeat 2]
        [--size 0.01] [--coupling rbe2|rbe3] [--sturm-check true|false] [--check 1.5]

Builds `cargo run --release --example reduce_bench` (examples/reduce_bench.rs)
and runs it on the benchmark mesh (tools/bench/make_bench_mesh.py, cached):
interfaces `fixed` (x = 0) and `tip` (x = 1) of the beam, reference free
(12 boundary DOFs), orthonormalised, the fixed-interface solve without the
Sturm check unless `--sturm-check true` (the reduction's default for
Craig-Bampton); the plain solve is eigen::solve(K, M) with count = 20 and
default options (Sturm check on). Each is run `--repeat` times,
alternating; the best times and their ratio are printed. With `--check R`
the exit status is 1 when the ratio exceeds R.
"""
import argparse
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from make_bench_mesh import bench_mesh  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--size", type=float, default=0.01, help="mesh size in m (default 0.01: 122k DOF)")
    ap.add_argument("--coupling", choices=("rbe2", "rbe3"), default="rbe2")
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--sturm-check", choices=("true", "false"), default=None,
                    help="Sturm check of the fixed-interface solve (default: the reduction's, off)")
    ap.add_argument("--check", type=float, default=None, help="fail when the ratio exceeds this")
    a = ap.parse_args()
    mesh = bench_mesh(size=a.size)
    subprocess.run(["cargo", "build", "--release", "--example", "reduce_bench"], cwd=ROOT, check=True)
    cmd = [str(ROOT / "target" / "release" / "examples" / "reduce_bench"), str(mesh), "--modes", str(a.modes),
           "--repeat", str(a.repeat), "--coupling", a.coupling]
    if a.threads:
        cmd += ["--threads", str(a.threads)]
    if a.sturm_check:
        cmd += ["--sturm-check", a.sturm_check]
    out = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(out.stdout)
    sys.stderr.write(out.stderr)
    if out.returncode != 0:
        return out.returncode
    m = re.search(r"ratio ([\d.]+)", out.stdout)
    if not m:
        print("no ratio in the output", file=sys.stderr)
        return 2
    ratio = float(m.group(1))
    if a.check is not None and ratio > a.check:
        print(f"FAIL: ratio {ratio:.3f} > {a.check}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

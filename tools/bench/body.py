#!/usr/bin/env python3
"""Whole-command benchmark (issue 5): `ffr-reduce MESH` (read → assemble →
reduce → invariants → write) on the ≈ 122k-DOF tet10 beam with 20 elastic
modes, against `ffr-reduce modes MESH -n 20` (read → assemble → the same
free-free eigen solve with its Sturm check) run alternately in this script.

    tools/.venv/bin/python tools/bench/body.py [--modes 20] [--repeat 2] [--size 0.01]
        [--store-full-modes] [--check 1.5]

The mesh comes from tools/bench/make_bench_mesh.py (cached in
target/bench-meshes). Both commands run with their default options, no
configuration file (free body, mean axes, steel); FFR_REDUCE_BIN names the
binary (default target/release/ffr-reduce, built if absent). Prints, per
run, the wall time of each process, the main command's phase times (from its
--json) and the modes command's; then the best wall times and their ratio
(main / modes). The issue's targets are absolute (whole command ≤ 8 s,
invariants ≤ 0.5 s on its machine class); the ratio is the figure to compare
across machines. With --check R the exit status is 1 when the ratio exceeds R.
`Body::load` and the invariants alone: examples/body_bench.rs.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from make_bench_mesh import bench_mesh  # noqa: E402


def binary() -> Path:
    env = os.environ.get("FFR_REDUCE_BIN")
    if env:
        return Path(env)
    exe = ROOT / "target" / "release" / "ffr-reduce"
    if not exe.is_file():
        subprocess.run(["cargo", "build", "--release", "--bin", "ffr-reduce"], cwd=ROOT, check=True)
    return exe


def timed(cmd):
    t = time.perf_counter()
    out = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    wall = time.perf_counter() - t
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"failed: {' '.join(map(str, cmd))}")
    return wall, json.loads(out.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--size", type=float, default=0.01, help="mesh size in m (default 0.01: 122k DOF)")
    ap.add_argument("--store-full-modes", action="store_true")
    ap.add_argument("--check", type=float, default=None, help="fail when the ratio exceeds this")
    a = ap.parse_args()
    mesh = bench_mesh(size=a.size)
    exe = binary()
    work = ROOT / "target" / "bench-body"
    work.mkdir(parents=True, exist_ok=True)
    body = work / f"beam_h{a.size:g}_{a.modes}.ffrb"
    main_cmd = [exe, mesh, "--no-config", "-n", a.modes, "-o", body, "--json", "-q"]
    if a.store_full_modes:
        main_cmd.append("--store-full-modes")
    modes_cmd = [exe, "modes", mesh, "-n", a.modes, "--json", "-q"]
    best_main, best_modes, best_inv = float("inf"), float("inf"), float("inf")
    for r in range(a.repeat):
        w_modes, j_modes = timed(modes_cmd)
        w_main, j_main = timed(main_cmd)
        best_main, best_modes = min(best_main, w_main), min(best_modes, w_modes)
        best_inv = min(best_inv, next(t["seconds"] for t in j_main["timings"] if t["stage"] == "invariants"))
        if r == 0:
            print(f"mesh {mesh.name}: {j_modes['dofs']} DOF, {a.modes} modes; body {body.name} "
                  f"{body.stat().st_size / 1e3:.1f} kB")
        phases = ", ".join(f"{t['stage']} {t['seconds']:.3f}" for t in j_main["timings"])
        ref = ", ".join(f"{k} {v:.3f}" for k, v in j_modes["timings"].items() if isinstance(v, float))
        print(f"run {r + 1}: ffr-reduce MESH {w_main:6.2f} s wall ({phases} s)")
        print(f"       ffr-reduce modes {w_modes:6.2f} s wall ({ref} s)")
    print(f"best: ffr-reduce MESH {best_main:.2f} s (target 8 s), ffr-reduce modes {best_modes:.2f} s, "
          f"ratio {best_main / best_modes:.3f}; invariants {best_inv * 1e3:.0f} ms (target 500 ms)")
    if a.check is not None and best_main / best_modes > a.check:
        print(f"FAIL: ratio {best_main / best_modes:.3f} > {a.check}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

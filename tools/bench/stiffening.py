#!/usr/bin/env python3
"""Geometric-stiffening benchmark (issue 24): the reduction of the benchmark
beam with and without the stiffening stage, in alternating pairs.

    tools/.venv/bin/python tools/bench/stiffening.py [--pairs 3] [--modes 20]
        [--reference free|clamped] [--size 0.01] [--check 1.3]

Runs the main command `ffr-reduce MESH` (target/release, built first) on the
≈ 122k-DOF tet10 beam (tools/bench/make_bench_mesh.py, cached) with
Craig-Bampton, 20 normal modes and the two RBE2 interfaces `fixed` (x = 0)
and `tip` (x = 1): 12 + 2·6 = 24 load cases. Reference free (inertia relief)
unless `--reference clamped` (clamped at `fixed`). Each pair runs with and
without `--no-stiffening`, the order alternating from pair to pair. Printed:
per run the reduction time (the stages of `reduce::run`: constraints to
stiffening, from the command's JSON timings) and the whole command's time;
the ratio of the best reduction times and of the best totals; and the body
file sizes with and without. With `--check R` the exit status is 1 when the
reduction-time ratio exceeds R.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from make_bench_mesh import bench_mesh  # noqa: E402

OUTSIDE_REDUCTION = {"read", "assemble", "invariants", "write"}


def config_text(reference: str, modes: int) -> str:
    ref = 'condition = "free"' if reference == "free" else 'condition = "clamped"\ninterface = "fixed"'
    return f"""[interfaces.fixed]
coupling = "rbe2"
[interfaces.tip]
coupling = "rbe2"
[reference]
{ref}
[reduction]
method = "craig-bampton"
modes = {modes}
"""


def run(binary: Path, mesh: Path, cfg: Path, out: Path, stiffening: bool) -> dict:
    cmd = [str(binary), str(mesh), "--config", str(cfg), "-o", str(out), "--json", "-q"]
    if not stiffening:
        cmd.append("--no-stiffening")
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.stderr.write(p.stderr)
        raise SystemExit(p.returncode)
    j = json.loads(p.stdout)
    stages = {t["stage"]: t["seconds"] for t in j["timings"]}
    reduction = sum(v for k, v in stages.items() if k not in OUTSIDE_REDUCTION)
    return {"reduction": reduction, "total": j["total_seconds"], "stages": stages,
            "size": out.stat().st_size}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--reference", choices=("free", "clamped"), default="free")
    ap.add_argument("--size", type=float, default=0.01, help="mesh size in m (default 0.01: 122k DOF)")
    ap.add_argument("--check", type=float, default=None, help="fail when the reduction-time ratio exceeds this")
    a = ap.parse_args()
    mesh = bench_mesh(size=a.size)
    subprocess.run(["cargo", "build", "--release", "--bin", "ffr-reduce"], cwd=ROOT, check=True)
    binary = ROOT / "target" / "release" / "ffr-reduce"
    best = {True: None, False: None}
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "bench.toml"
        cfg.write_text(config_text(a.reference, a.modes))
        for pair in range(a.pairs):
            order = (True, False) if pair % 2 == 0 else (False, True)
            for on in order:
                r = run(binary, mesh, cfg, Path(tmp) / f"body_{int(on)}.ffrb", on)
                label = "with   " if on else "without"
                extra = f", stiffening stage {r['stages'].get('stiffening', 0.0):.2f} s" if on else ""
                extra += ", stages " + ", ".join(f"{k} {v:.2f}" for k, v in r["stages"].items())
                print(f"pair {pair + 1} {label}: reduction {r['reduction']:.2f} s, total {r['total']:.2f} s{extra}")
                b = best[on]
                if b is None or r["reduction"] < b["reduction"]:
                    best[on] = {**r, "total": min(r["total"], b["total"]) if b else r["total"]}
                elif r["total"] < b["total"]:
                    b["total"] = r["total"]
    w, wo = best[True], best[False]
    ratio = w["reduction"] / wo["reduction"]
    print(f"best reduction: with {w['reduction']:.2f} s, without {wo['reduction']:.2f} s, ratio {ratio:.3f}")
    print(f"best total:     with {w['total']:.2f} s, without {wo['total']:.2f} s, ratio {w['total'] / wo['total']:.3f}")
    print(f"body file size: with {w['size']} bytes, without {wo['size']} bytes, "
          f"difference {w['size'] - wo['size']} bytes ({w['size'] / wo['size']:.3f}x)")
    print(f"threads {os.cpu_count()}, reference {a.reference}, {a.modes} normal modes, 24 load cases")
    if a.check is not None and ratio > a.check:
        print(f"FAIL: ratio {ratio:.3f} > {a.check}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())

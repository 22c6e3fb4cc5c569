#!/usr/bin/env python3
"""Fill-reducing ordering benchmark: AMD against nested dissection (or the
automatic choice) in the eigen phase, alternating in the same run.

    tools/.venv/bin/python tools/bench/ordering.py MESH[:clamp] ... [--repeat 2]
        [--modes 20] [--second auto|nd]

Runs `eigen_bench MESH --ordering amd` and `--ordering SECOND` alternately
`--repeat` times per mesh (`MESH:clamp` adds `--clamp`), and prints per
ordering the best symbolic time, faer's supernodal nnz(L), the best time of
the first numeric factorisation, the best eigen phase (symbolic, factor,
Lanczos and Sturm) and the ratio SECOND / AMD. The load average is printed
before and after: figures are comparable only within one run.
"""
import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def run(binary, mesh, clamp, ordering, modes):
    cmd = [binary, mesh, "--modes", str(modes), "--ordering", ordering]
    if clamp:
        cmd.append("--clamp")
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    sym = re.search(r"Analysed \{ dofs: (\d+), factor_nnz: (\d+), seconds: ([\d.e-]+)", out)
    fac = re.search(r"Factorised \{[^}]*seconds: ([\d.e-]+)", out)
    tot = re.search(r"ours: total ([\d.]+) s", out)
    used = re.search(r"ordering (\w+),", out)
    sturm = re.search(r"Sturm: .*→ (\w+)", out)
    if not (sym and fac and tot and used):
        sys.exit(f"unexpected output of {' '.join(cmd)}:\n{out}")
    return {
        "dofs": int(sym.group(1)), "nnz": int(sym.group(2)), "symbolic": float(sym.group(3)),
        "factor": float(fac.group(1)), "total": float(tot.group(1)), "used": used.group(1),
        "sturm": sturm.group(1) if sturm else "-",
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="+")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--modes", type=int, default=20)
    ap.add_argument("--second", default="auto", choices=["auto", "nd"])
    a = ap.parse_args()
    binary = str(ROOT / "target/release/examples/eigen_bench")
    if not os.path.exists(binary):
        subprocess.run(["cargo", "build", "--release", "--example", "eigen_bench"], cwd=ROOT, check=True)
    print("load before:", os.getloadavg())
    print(f"{'mesh':40} {'ordering':>18} {'DOF':>7} {'nnz(L)':>10} {'symbolic':>8} {'factor':>7} {'eigen':>7} sturm")
    for spec in a.meshes:
        mesh, _, flag = spec.partition(":")
        clamp = flag == "clamp"
        best = {}
        for _ in range(a.repeat):
            for o in ("amd", a.second):
                r = run(binary, mesh, clamp, o, a.modes)
                b = best.setdefault(o, r)
                for key in ("symbolic", "factor", "total"):
                    b[key] = min(b[key], r[key])
        name = Path(mesh).name + (" (clamped)" if clamp else "")
        for o in ("amd", a.second):
            r = best[o]
            print(f"{name:40} {o + '→' + r['used']:>18} {r['dofs']:7} {r['nnz']:10} {r['symbolic']:8.3f} "
                  f"{r['factor']:7.3f} {r['total']:7.3f} {r['sturm']}")
        x, y = best["amd"], best[a.second]
        print(f"{'':40} {'ratio':>18} {'':7} {y['nnz'] / x['nnz']:10.3f} {y['symbolic'] / x['symbolic']:8.2f} "
              f"{y['factor'] / x['factor']:7.3f} {y['total'] / x['total']:7.3f}")
    print("load after:", os.getloadavg())


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The benchmark mesh: the 1 × 0.1 × 0.05 m beam, tet10, mesh size 0.01
(about 41k nodes, 122k DOF). Written to a cache directory, not committed.

    tools/.venv/bin/python tools/bench/make_bench_mesh.py [--cache DIR] [--size H] [--force]

Prints the path of the mesh. The default cache directory is
$FFR_REDUCE_CACHE, else target/bench-meshes (the one tools/bench/assembly.py
uses; ignored by git). An existing file is reused unless --force is given.
"""

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "python"))

import meshgen  # noqa: E402


def cache_dir() -> Path:
    if os.environ.get("FFR_REDUCE_CACHE"):
        return Path(os.environ["FFR_REDUCE_CACHE"])
    return ROOT / "target" / "bench-meshes"


def bench_mesh(cache: Path | None = None, size: float = 0.01, force: bool = False) -> Path:
    """Path of the benchmark mesh, generated on first use."""
    path = (cache or cache_dir()) / f"beam_tet10_h{size:g}.msh"
    if force or not path.is_file():
        tmp = path.with_name(path.stem + ".partial.msh")
        meshgen.beam(tmp, "tet10", size=size, binary=True)
        tmp.replace(path)
    return path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cache", type=Path, default=None, help="cache directory")
    ap.add_argument("--size", type=float, default=0.01, help="mesh size in m (default 0.01)")
    ap.add_argument("--force", action="store_true", help="regenerate even if cached")
    a = ap.parse_args()
    print(bench_mesh(a.cache, a.size, a.force))
    return 0


if __name__ == "__main__":
    sys.exit(main())

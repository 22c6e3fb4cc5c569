#!/usr/bin/env python3
"""The Kane–Ryan–Banerjee spin-up (tests/python/test_stiffening_spinup.py)
run and plotted into a PNG: the in-plane tip deflection of the 10 m beam
with geometric stiffening (Ω_s = 6 and 10 rad/s) and without (Ω_s = 10),
and the beam-theory reference of each.

    tools/.venv/bin/python tools/plot_spinup.py -o spinup.png [--work DIR] [--clip 1.5]

Uses target/release/ffr-reduce and ffr-sim (FFR_REDUCE_BIN / FFR_SIM_BIN
override them), the mesh, body and scenarios of the test (written to
--work, default a temporary directory, with the CSV of each run). Panel 1
shows every history clipped to ±clip metres (the unstiffened one leaves
it); panel 2 the unstiffened run on its own scale (log10 |δ|, from 1e-4 m). Plotting is
tools/plot_sim.py's (pure numpy, no plotting library).
"""

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))
sys.path.insert(0, str(ROOT / "tools"))

import ffr  # noqa: E402
import meshgen  # noqa: E402
import plot_sim  # noqa: E402
import test_stiffening_spinup as krb  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-o", "--output", default="spinup.png")
    ap.add_argument("--work", default=None, help="directory for the mesh, body, scenarios and CSVs")
    ap.add_argument("--clip", type=float, default=1.5, help="|δ| range of panel 1 [m]")
    ap.add_argument("--end", type=float, default=20.0, help="end time of the stiffened runs [s]")
    a = ap.parse_args(argv)
    work = Path(a.work or tempfile.mkdtemp(prefix="spinup-"))
    work.mkdir(parents=True, exist_ok=True)
    sim_bin = Path(os.environ.get("FFR_SIM_BIN", ffr.REPO / "target" / "release" / "ffr-sim"))
    mesh = meshgen.block(work / "krb_beam.msh", "hex20", dims=(krb.L, krb.B, krb.H),
                         origin=(0, -krb.B / 2, -krb.H / 2), divisions=krb.DIVISIONS, groups=("beam", "hub", "tip"))
    body = krb.reduce(mesh, work / "krb_beam.ffrb")
    runs = [("stiff_6", 6.0, True, a.end), ("stiff_10", 10.0, True, a.end), ("unstiffened_10", 10.0, False, 8.0)]
    t = np.arange(round(a.end / krb.INTERVAL) + 1) * krb.INTERVAL
    cols = {"t": t}
    for name, omega_s, stiff, end in runs:
        d = work / name
        d.mkdir(exist_ok=True)
        tt, delta, _ = krb.simulate(sim_bin, body, d, omega_s, stiff, end)
        ref = krb._reference(tt, omega_s, stiff)
        print(f"{name}: max |δ| {np.abs(delta).max():.4g} m (reference {np.abs(ref).max():.4g} m), CSV {d / 'spinup.csv'}")
        for label, v in ((name, delta), (name + "_ref", ref)):
            full = np.full(len(t), np.nan)
            full[: len(v)] = v
            cols[label] = full
    clipped = {k: np.where(np.abs(v) <= a.clip, v, np.nan) for k, v in cols.items() if k != "t"}
    header = ["t"] + [f"{k} [m]" for k in clipped] + ["log10 abs unstiffened_10 [m]"]
    data = np.column_stack([t] + list(clipped.values()) + [np.log10(np.maximum(np.abs(cols["unstiffened_10"]), 1e-4))])
    panels = [[h for h in header[1:-1]], [header[-1]]]
    plot_sim.plot(header, data, panels, "t", a.output,
                  "Kane-Ryan-Banerjee spin-up: in-plane tip deflection, with and without stiffening",
                  width=1200, panel_height=360)
    print(f"wrote {a.output}")


if __name__ == "__main__":
    main()

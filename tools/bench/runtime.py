#!/usr/bin/env python3
"""Runtime benchmark (issue 6): a 20-mode flexible body on a revolute joint
under gravity, 10^5 generalised-alpha steps, in ffr-reduce's runtime and in
Exudyn (ObjectFFRFreducedOrder) with the same modes, mass and stiffness
matrices, step and rho_inf; prints both times and their ratio.

    tools/.venv/bin/python tools/bench/runtime.py [--steps 100000] [--step 1e-4] [--rho 0.8] [--no-exudyn]
    tools/.venv/bin/python tools/bench/runtime.py --stiffening [--pairs 5] [--steps 20000]

With --stiffening: the cost of geometric stiffening per step, the same
pendulum with and without it (the body file's stiffening tensors, or
synthetic ones for every load case when the file has none; see
examples/runtime_bench.rs), in alternating pairs; prints the CPU-time ratio
of each pair and their median (target <= 1.2), and the Newton iterations per
step and factorisations of both.

The body: meshes/beam_tet10.msh (steel beam 1 m x 0.1 m x 0.05 m, 3900
nodes, tet10) clamped at its "fixed" face, 20 elastic modes, no damping
(tools/bench/runtime_body.toml), hinged at the clamp about the global y axis,
released horizontally. Our side: `cargo run --release --example
runtime_bench BODY.ffrb fixed STEPS STEP RHO` (integration only; the body
file from `ffr-reduce MESH --config tools/bench/runtime_body.toml`). Exudyn
side: the full M and K of the same mesh (`ffr-reduce assemble --export-mtx`)
and the body file's full mode shapes (safetensors `modes/full`), so both codes
integrate the same reduced model; Exudyn is installed into tools/.venv on
demand (`pip install exudyn`). FFR_REDUCE_BIN names an ffr-reduce binary
to use instead of building one. Times are wall clock and process CPU time,
one thread each (Exudyn is single-threaded for this model; our runtime is
sequential).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MESH = os.path.join(ROOT, "meshes", "beam_tet10.msh")
CONFIG = os.path.join(ROOT, "tools", "bench", "runtime_body.toml")
WORK = os.path.join(ROOT, "target", "bench-runtime")


def run(cmd, **kw):
    print("+", " ".join(cmd), file=sys.stderr)
    return subprocess.run(cmd, check=True, cwd=ROOT, **kw)


def ffr_reduce_bin():
    return os.environ.get("FFR_REDUCE_BIN") or os.path.join(ROOT, "target", "release", "ffr-reduce")


def build_body():
    """Body file of the benchmark, via the main command `ffr-reduce MESH`."""
    os.makedirs(WORK, exist_ok=True)
    body = os.path.join(WORK, "beam20.ffrb")
    cmd = ["cargo", "build", "--release", "--quiet", "--example", "runtime_bench"]
    run(cmd if os.environ.get("FFR_REDUCE_BIN") else cmd + ["--bin", "ffr-reduce"])
    if not os.path.exists(body) or os.path.getmtime(body) < max(os.path.getmtime(CONFIG), os.path.getmtime(MESH)):
        run([ffr_reduce_bin(), MESH, "--config", CONFIG, "-o", body, "-q"], stdout=subprocess.DEVNULL)
    return body


def ours(body, steps, h, rho, stiffening="off", case="pendulum"):
    out = run([os.path.join(ROOT, "target", "release", "examples", "runtime_bench"), body, "fixed", str(steps), str(h), str(rho), stiffening, case], capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def stiffening_ratio(body, pairs, steps, h, rho):
    """Per-step cost with / without stiffening, alternating pairs."""
    ratios, runs = [], {"off": [], "on": []}
    for _ in range(pairs):
        for mode in ("off", "on"):
            runs[mode].append(ours(body, steps, h, rho, mode))
        off, on = runs["off"][-1], runs["on"][-1]
        # CPU time has 10 ms ticks: use it when long enough, else wall time.
        key = "cpu_seconds" if off["cpu_seconds"] and off["cpu_seconds"] >= 0.5 else "seconds"
        ratios.append(on[key] / off[key])
        print(f"pair {len(ratios)}: off {off[key]:.3f} s, on {on[key]:.3f} s ({key}): ratio {ratios[-1]:.3f}")
    med = sorted(ratios)[len(ratios) // 2]
    for mode in ("off", "on"):
        r = runs[mode][-1]
        print(f"stiffening {mode}: {r['stiffening_cases']} load cases, {r['newton_iterations'] / steps:.3f} Newton iterations/step, "
              f"{r['factorisations']} factorisations, {min(x['us_per_step'] for x in runs[mode]):.2f} us/step (best wall)")
    ok = med <= 1.2
    print(f"median ratio with / without stiffening: {med:.3f} (target <= 1.2: {'met' if ok else 'NOT met'})")
    return 0 if ok else 1


def load_body_arrays(body):
    from safetensors.numpy import load_file

    t = load_file(body)
    modes = t["modes/full"]  # (n, 3, m)
    n, _, m = modes.shape
    return {
        "phi": modes.reshape(3 * n, m),
        "tags": t["modes/node_tags"].astype(np.int64),
        "positions": t["modes/positions"],
        "k_ff": t["invariants/K_ff"],
        "m_ff": t["invariants/m_ff"],
        "mass": float(t["invariants/mass"]),
    }


def exudyn_model(body, steps, h, rho):
    try:
        import exudyn  # noqa: F401
    except ImportError:
        run([sys.executable, "-m", "pip", "install", "--quiet", "exudyn"])
    import exudyn as exu
    import exudyn.itemInterface as eii
    import scipy.io
    import scipy.sparse
    from exudyn.FEM import FEMinterface, ObjectFFRFreducedOrderInterface

    mtx = os.path.join(WORK, "mtx")
    if not os.path.exists(os.path.join(mtx, "M.mtx")):
        exe = os.environ.get("FFR_REDUCE_BIN") or os.path.join(ROOT, "target", "release", "ffr-reduce")
        run([exe, "assemble", MESH, "--export-mtx", mtx, "-q"])
    b = load_body_arrays(body)
    tags = np.loadtxt(os.path.join(mtx, "nodes.txt"), dtype=np.int64)
    if not np.array_equal(tags, b["tags"]):
        raise SystemExit("node order of the assembly export and the body file differ")
    M = scipy.sparse.csr_matrix(scipy.io.mmread(os.path.join(mtx, "M.mtx")))
    K = scipy.sparse.csr_matrix(scipy.io.mmread(os.path.join(mtx, "K.mtx")))
    phi = np.ascontiguousarray(b["phi"])
    # Same reduced model: Φᵀ M Φ = m_ff and Φᵀ K Φ = K_ff of the body file.
    dm = np.abs(phi.T @ (M @ phi) - b["m_ff"]).max() / np.abs(b["m_ff"]).max()
    dk = np.abs(phi.T @ (K @ phi) - b["k_ff"]).max() / np.abs(b["k_ff"]).max()

    fem = FEMinterface()
    fem.nodes = {"Position": np.ascontiguousarray(b["positions"], dtype=float)}
    fem.massMatrix = M
    fem.stiffnessMatrix = K
    fem.modeBasis = {"matrix": phi, "type": "NormalModes"}
    fem.eigenValues = np.diag(b["k_ff"]) / np.diag(b["m_ff"])
    t_setup = time.perf_counter()
    cms = ObjectFFRFreducedOrderInterface(fem)
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    cms.AddObjectFFRFreducedOrder(mbs, positionRef=[0, 0, 0], initialVelocity=[0, 0, 0], initialAngularVelocity=[0, 0, 0], gravity=[0, 0, -9.81], color=[0.1, 0.9, 0.1, 1.0])
    ground = mbs.AddObject(eii.ObjectGround(referencePosition=[0, 0, 0]))
    m_ground = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[0, 0, 0]))
    # The clamped face moves with the body frame (its modes vanish there):
    # hinge the frame node, rotation about y free.
    m_frame = mbs.AddMarker(eii.MarkerNodeRigid(nodeNumber=cms.nRigidBody))
    mbs.AddObject(eii.GenericJoint(markerNumbers=[m_ground, m_frame], constrainedAxes=[1, 1, 1, 1, 0, 1], visualization=eii.VGenericJoint(show=False)))
    mbs.Assemble()
    t_setup = time.perf_counter() - t_setup

    s = exu.SimulationSettings()
    s.timeIntegration.numberOfSteps = steps
    s.timeIntegration.endTime = steps * h
    s.timeIntegration.generalizedAlpha.spectralRadius = rho
    s.timeIntegration.generalizedAlpha.useIndex2Constraints = False
    s.timeIntegration.generalizedAlpha.useNewmark = False
    s.timeIntegration.generalizedAlpha.computeInitialAccelerations = True
    s.timeIntegration.newton.relativeTolerance = 1e-8
    s.timeIntegration.verboseMode = 0
    s.displayStatistics = False
    s.displayComputationTime = False
    s.solutionSettings.writeSolutionToFile = False
    s.solutionSettings.sensorsWritePeriod = 1e9
    s.linearSolverType = exu.LinearSolverType.EXUdense
    c0, w0 = time.process_time(), time.perf_counter()
    exu.SolveDynamic(mbs, s)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    A = np.array(mbs.GetNodeOutput(cms.nRigidBody, exu.OutputVariableType.RotationMatrix)).reshape(3, 3)
    qf = mbs.GetNodeOutput(cms.nGenericODE2, exu.OutputVariableType.Coordinates)
    angle = math.atan2(-A[2, 0], A[0, 0])  # rotation about y
    return {"seconds": wall, "cpu_seconds": cpu, "setup_seconds": t_setup, "final_angle": angle, "final_q2": float(qf[1]), "check_m_ff": dm, "check_k_ff": dk, "version": exu.GetVersionString()}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--step", type=float, default=1e-4)
    ap.add_argument("--rho", type=float, default=0.8)
    ap.add_argument("--no-exudyn", action="store_true")
    ap.add_argument("--stiffening", action="store_true", help="cost of geometric stiffening per step (alternating pairs)")
    ap.add_argument("--pairs", type=int, default=5)
    a = ap.parse_args()
    body = build_body()
    if a.stiffening:
        return stiffening_ratio(body, a.pairs, a.steps, a.step, a.rho)
    r = ours(body, a.steps, a.step, a.rho)
    print(f"ffr-reduce runtime: {r['modes']} modes, {a.steps} steps of {a.step} s, rho_inf {a.rho}: {r['seconds']:.3f} s wall, {r['cpu_seconds']} s CPU "
          f"({r['us_per_step']:.1f} us/step, {r['newton_iterations'] / a.steps:.2f} Newton iterations/step, {r['factorisations']} factorisations); "
          f"final hinge angle {r['final_angle']:.6f} rad")
    ok = r["cpu_seconds"] is None or r["cpu_seconds"] <= 2.0
    print(f"target <= 2 s on one core: {'met' if ok else 'NOT met'} (CPU time; wall time depends on the machine load)")
    if a.no_exudyn:
        return 0 if ok else 1
    e = exudyn_model(body, a.steps, a.step, a.rho)
    print(f"Exudyn {e['version']}: {e['seconds']:.3f} s wall, {e['cpu_seconds']:.3f} s CPU (setup {e['setup_seconds']:.2f} s, not timed); "
          f"final hinge angle {e['final_angle']:.6f} rad; reduced matrices agree with the body file to {max(e['check_m_ff'], e['check_k_ff']):.1e}")
    ratio_cpu = e["cpu_seconds"] / r["cpu_seconds"] if r["cpu_seconds"] else float("nan")
    print(f"ratio Exudyn / ffr-reduce: {e['seconds'] / r['seconds']:.2f} (wall), {ratio_cpu:.2f} (CPU); "
          f"final angles differ by {abs(e['final_angle'] - r['final_angle']):.2e} rad")
    print(json.dumps({"ours": r, "exudyn": e}))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

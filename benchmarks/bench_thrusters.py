"""Thrusters benchmark: allocation vs Basilisk thrForceMapping, exact radius, design search.

Run: .venv/bin/python benchmarks/bench_thrusters.py [--quick]

1. Torque-only allocation on the classic 12-thruster pure-couple layout (the case Basilisk's
   thrForceMapping is built for: it maps torque only and assumes pure couples), side by side in this
   process: time per call, torque error, net force, total thrust.
2. Exact command-ball radii (numba facet kernel) vs an independent numpy/SVD implementation.
3. Design search from unseeded random starts, N = 9 (and 10, 12 without --quick), against the
   issue's targets (worst single-failure radius 0.109 / 0.292 / 0.900) and the "feasible 9-thruster
   layout from an unseeded start within 2 minutes" requirement.
Writes results/bench/thrusters.json (and the designed layouts next to it).

Targets (exit 1 when one is missed; exit 2 when Basilisk cannot be imported): each design's
worst single-failure radius above the issue's target and a first feasible layout within 120 s;
exact radii equal to the numpy/SVD reference to 1e-9; both allocators meet the commanded torque
to 1e-9 N m.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from _common import Targets, machine_load, require_anchor
from ejecta.core.thrusters import subsets
from ejecta.thrusters import (
    check,
    command_ball_radii,
    design_layout,
    load_default_layout,
    make_allocator,
    pure_couple_12,
)

OUT = Path("results/bench")
TARGETS = {9: 0.109, 10: 0.292, 12: 0.900}


def _basilisk_mapper(layout):
    """Basilisk thrForceMapping (RCS mode, 3 control axes) wired to Python messages."""
    from Basilisk.architecture import messaging
    from Basilisk.fswAlgorithms import thrForceMapping
    from Basilisk.utilities import SimulationBaseClass, fswSetupThrusters, macros

    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("p")
    proc.addTask(sim.CreateNewTask("t", macros.sec2nano(0.1)))
    mod = thrForceMapping.thrForceMapping()
    mod.ModelTag = "thrForceMapping"
    sim.AddModelToTask("t", mod)
    mod.thrForceSign = +1
    mod.controlAxes_B = [1, 0, 0, 0, 1, 0, 0, 0, 1]
    # Its default epsilon (5e-4) is a threshold on det(D D^T) [m^6]: for a 0.1 m bus that is
    # ~6e-5, so the default silently returns zero thrust. Use a tiny threshold instead.
    mod.epsilon = 1e-12
    mod.use2ndLoop = False
    vc = messaging.VehicleConfigMsgPayload()
    vc.CoM_B = [0.0, 0.0, 0.0]
    vc_msg = messaging.VehicleConfigMsg().write(vc)
    fswSetupThrusters.clearSetup()
    for p, d, f in zip(layout.positions, layout.directions, layout.max_thrust, strict=True):
        fswSetupThrusters.create(p.tolist(), d.tolist(), float(f))
    thr_msg = fswSetupThrusters.writeConfigMessage()
    tq = messaging.CmdTorqueBodyMsgPayload()
    tq_msg = messaging.CmdTorqueBodyMsg().write(tq)
    mod.cmdTorqueInMsg.subscribeTo(tq_msg)
    mod.thrConfigInMsg.subscribeTo(thr_msg)
    mod.vehConfigInMsg.subscribeTo(vc_msg)
    sim.InitializeSimulation()
    state = {"k": 0, "keep": (vc_msg, thr_msg)}

    def call(torque):
        tq.torqueRequestBody = list(map(float, torque))
        tq_msg.write(tq)
        state["k"] += 1
        sim.ConfigureStopTime(macros.sec2nano(0.1 * state["k"]))
        sim.ExecuteSimulation()
        return np.array(mod.thrForceCmdOutMsg.read().thrForce)[: layout.n]

    return call


def bench_allocation(n_calls: int) -> dict:
    lay = pure_couple_12(0.1, 1.0)
    T = lay.wrench_matrix()
    rng = np.random.default_rng(0)
    torques = rng.normal(size=(n_calls, 3)) * 0.02  # inside the 0.2 N m per-axis authority
    rows = {}
    bsk = _basilisk_mapper(lay)
    bsk(torques[0])
    t0 = time.perf_counter()
    f_b = np.array([bsk(t) for t in torques])
    dt_b = (time.perf_counter() - t0) / n_calls
    w = f_b @ T.T
    rows["basilisk_thrForceMapping"] = {
        "s_per_call": dt_b,
        "torque_err_max_n_m": float(np.max(np.abs(w[:, 3:] - torques))),
        "net_force_max_n": float(np.max(np.abs(w[:, :3]))),
        "mean_total_thrust_n": float(f_b.sum(axis=1).mean()),
        "max_thrust_over_limit": float(np.max(f_b) - 1.0),
    }
    for name in ("pinv_null", "lp"):
        alloc = make_allocator(name, lay)
        cmds = np.hstack([np.zeros((n_calls, 3)), torques])
        alloc.allocate(cmds[0])
        t0 = time.perf_counter()
        res = [alloc.allocate(c) for c in cmds]
        dt = (time.perf_counter() - t0) / n_calls
        f = np.array([r.thrust for r in res])
        w = f @ T.T
        rows[name] = {
            "s_per_call": dt,
            "torque_err_max_n_m": float(np.max(np.abs(w[:, 3:] - torques))),
            "net_force_max_n": float(np.max(np.abs(w[:, :3]))),
            "mean_total_thrust_n": float(f.sum(axis=1).mean()),
            "max_thrust_over_limit": float(np.max(f) - 1.0),
        }
    return rows


def _numpy_radius(A):
    best = np.inf
    fails = np.full(A.shape[1], np.inf)
    for s in subsets(A.shape[1], 5):
        u, sv, _ = np.linalg.svd(A[:, s], full_matrices=True)
        if sv[-1] < 1e-10 * sv[0]:
            continue
        p = u[:, -1] @ A
        p[s] = 0.0
        hp, hm = np.maximum(p, 0).sum(), np.maximum(-p, 0).sum()
        best = min(best, hp, hm)
        mask = np.ones(A.shape[1], bool)
        mask[s] = False
        rj = np.minimum(hp - np.maximum(p, 0), hm - np.maximum(-p, 0))
        fails[mask] = np.minimum(fails[mask], rj[mask])
    return best, fails


def bench_radius(reps: int) -> dict:
    A = load_default_layout().normalized_columns()
    A12 = pure_couple_12().normalized_columns()
    command_ball_radii(A)
    out = {}
    for label, M in (("n9", A), ("n12", A12)):
        t0 = time.perf_counter()
        for _ in range(reps):
            r, f = command_ball_radii(M)
        dt_ours = (time.perf_counter() - t0) / reps
        t0 = time.perf_counter()
        for _ in range(max(1, reps // 20)):
            r_ref, f_ref = _numpy_radius(M)
        dt_ref = (time.perf_counter() - t0) / max(1, reps // 20)
        out[label] = {
            "ours_s": dt_ours,
            "numpy_svd_s": dt_ref,
            "speedup": dt_ref / dt_ours,
            "radius_abs_diff": abs(r - r_ref),
            "failure_radii_abs_diff": float(np.max(np.abs(f - f_ref))),
        }
    return out


def bench_design(ns: list[int], time_s: float, seed: int) -> dict:
    OUT.mkdir(parents=True, exist_ok=True)
    out = {}
    for n in ns:
        res = design_layout(n, seed, restarts=20, candidates=2, slp_iter=600, time_s=time_s)
        rep = check(res.layout, lp_details=False)
        path = res.layout.to_json(OUT / f"thrusters_design_n{n}_seed{seed}.json", res.metrics())
        out[str(n)] = {
            "worst_failure_radius": rep["worst_failure_radius"],
            "nominal_radius": rep["nominal_radius"],
            "fault_tolerant": rep["fault_tolerant"],
            "target": TARGETS.get(n),
            "ratio_to_target": rep["worst_failure_radius"] / TARGETS[n] if n in TARGETS else None,
            "first_feasible_s": res.first_feasible_s,
            "elapsed_s": res.elapsed_s,
            "evals": res.n_evals,
            "layout": str(path),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short run (N = 9 only, 40 s search)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    quick = args.quick
    require_anchor("Basilisk.fswAlgorithms.thrForceMapping", "bsk")
    result = {"quick": quick, "load_before": machine_load("before")}
    result["allocation"] = alloc = bench_allocation(200 if quick else 1000)
    print("== torque-only allocation, pure-couple 12 (per call) ==")
    for name, row in alloc.items():
        print(
            f"  {name:26s} "
            + ", ".join(
                f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()
            )
        )
    b = alloc.get("basilisk_thrForceMapping", {})
    if "s_per_call" in b:
        for name in ("pinv_null", "lp"):
            ratio = b["s_per_call"] / alloc[name]["s_per_call"]
            print(f"  speed ratio basilisk/{name}: {ratio:.2f}  (>1: ours faster)")
    result["radius"] = rad = bench_radius(50 if quick else 400)
    print("== exact command-ball radii (nominal + every failure) ==")
    for label, row in rad.items():
        print(
            f"  {label}: ours {row['ours_s'] * 1e3:.3f} ms, "
            f"numpy-SVD {row['numpy_svd_s'] * 1e3:.2f} ms, speedup {row['speedup']:.1f}x, "
            f"|dr| {row['radius_abs_diff']:.1e}"
        )
    ns = [9] if quick else [9, 10, 12]
    result["design"] = des = bench_design(ns, 40.0 if quick else 120.0, args.seed)
    print("== design search from unseeded starts ==")
    for n, row in des.items():
        print(
            f"  N={n}: worst-failure radius {row['worst_failure_radius']:.4f} (target "
            f"{row['target']}, ratio {row['ratio_to_target']:.2f}), first feasible at "
            f"{row['first_feasible_s']} s, total {row['elapsed_s']:.0f} s"
        )
    result["load_after"] = machine_load("after")
    tg = Targets("bench_thrusters", quick=quick)
    for n, row in des.items():
        r_wf = row["worst_failure_radius"]
        tg.check(f"design N={n}: worst-failure radius", r_wf, ">", row["target"])
        ff = row["first_feasible_s"]
        if ff is None:
            tg.fail(f"design N={n}: first feasible layout", "no feasible layout found")
        else:
            tg.check(f"design N={n}: first feasible layout", ff, "<=", 120.0, "s")
    for label, row in rad.items():
        tg.check(f"radius {label}: |ours - numpy/SVD|", row["radius_abs_diff"], "<=", 1e-9)
        tg.check(f"failure radii {label}: max |ours - numpy/SVD|", row["failure_radii_abs_diff"],
                 "<=", 1e-9)  # fmt: skip
    for name in ("pinv_null", "lp"):
        tg.check(f"allocation {name}: max torque error", alloc[name]["torque_err_max_n_m"], "<=",
                 1e-9, "N m")  # fmt: skip
    tg.report()
    result["targets"] = tg.as_dict()
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "thrusters.json").write_text(json.dumps(result, indent=2))
    print(f"wrote {OUT / 'thrusters.json'}")
    raise SystemExit(tg.exit_code())


if __name__ == "__main__":
    main()

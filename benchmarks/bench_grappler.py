"""Grappler speed: simulated seconds per wall second, ours beside bare MuJoCo (issue 14).

Side by side in one process, on the design the mission sends for the issue's check rock
(1.2 cm at 3 mm offset spinning 3.5 rad/s: family member ``s``, timestep from the geometry):

* ours - one full ``run_capture`` (controller at 250 Hz over the physics substeps, logging,
  contact forces, cage test), simulated s / wall s;
* ours, controller phases only - the capture state machine stepped from deployment to the end
  of the hold phase (no cage test);
* anchor - bare ``mujoco.mj_step`` on the same compiled scene at the same timestep, the drives
  locked, timed now on this machine.

Prints the ratios and exits non-zero when ours is below the target of
:data:`TARGET_SIM_S_PER_WALL_S` simulated s per wall s (issue 14). Optional sweep throughput
(serial vs 2 dask workers) with ``--sweep``.

Usage: ``.venv/bin/python benchmarks/bench_grappler.py [--quick] [--sweep]``; writes
``results/bench/grappler.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import mujoco

from ejecta.grappler import CaptureController, State, build_model, initial_data, scenario_with
from ejecta.grappler.capture import run_capture

TARGET_SIM_S_PER_WALL_S = 40.0
CHECK = {"rock_size": 0.012, "offset": 0.003, "spin": 3.5, "rel_speed": 0.005, "seed": 0}


def bare_stepping(sc, seconds: float) -> float:
    gm = build_model(sc)
    d = initial_data(gm)
    d.eq_active[gm.drive_lock.ravel()] = 1
    n = int(seconds / gm.model.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(gm.model, d, n)
    return seconds / (time.perf_counter() - t0)


def controller_only(sc) -> tuple[float, float]:
    gm = build_model(sc)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    t0 = time.perf_counter()
    while ctl.state not in (State.CHECK, State.FAILED) and d.time < 10.0:
        ctl.step()
    wall = time.perf_counter() - t0
    return d.time / wall, d.time


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sweep", action="store_true", help="also time a small dask sweep")
    ap.add_argument("--rock-size", type=float, default=CHECK["rock_size"], help="[m]")
    args = ap.parse_args()
    case = {**CHECK, "rock_size": args.rock_size}
    sc = scenario_with(design="auto", **case)
    repeats = 1 if args.quick else 3
    out: dict[str, object] = {"case": case, "timestep_s": None}
    full = [run_capture(sc) for _ in range(repeats)]
    rt_full = max(r["realtime_factor"] for r in full)
    rt_ctl = max(controller_only(sc)[0] for _ in range(repeats))
    bare = max(bare_stepping(sc, 2.0 if args.quick else 5.0) for _ in range(repeats))
    out.update(
        timestep_s=full[0]["timestep_s"],
        design=full[0]["design"],
        captured=[r["captured"] for r in full],
        ours_full_sim_s_per_wall_s=rt_full,
        ours_controller_sim_s_per_wall_s=rt_ctl,
        bare_mj_step_sim_s_per_wall_s=bare,
        target=TARGET_SIM_S_PER_WALL_S,
    )
    print(
        f"design {full[0]['design']}, timestep {full[0]['timestep_s'] * 1e3:.3f} ms, "
        f"controller 250 Hz (best of {repeats}; machine shared)"
    )
    print(f"{'':34s} {'sim s/wall s':>12s} {'vs bare':>8s}")
    print(f"ours: full capture + cage test    {rt_full:12.1f} {rt_full / bare:8.3f}")
    print(f"ours: controller phases           {rt_ctl:12.1f} {rt_ctl / bare:8.3f}")
    print(f"anchor: bare mj_step, same model  {bare:12.1f} {1.0:8.3f}")
    if args.sweep:
        from ejecta.grappler.envelope import family_cases, run_cases, run_family_case

        grid = {
            "diameter_m": (0.012,),
            "offset_m": (0.0, 0.004),
            "rel_speed_m_s": (0.005,),
            "spin_rad_s": (1.0,),
            "misalign_deg": (0.0,),
        }
        cases = family_cases(grid, rocks=2)
        t0 = time.perf_counter()
        a = run_cases(run_family_case, cases, workers=1)
        t1 = time.perf_counter()
        b = run_cases(run_family_case, cases, workers=2)
        t2 = time.perf_counter()
        same = [r["captured"] for r in a] == [r["captured"] for r in b]
        out["sweep"] = {"cases": len(cases), "serial_s": t1 - t0, "dask2_s": t2 - t1, "same": same}
        print(
            f"sweep of {len(cases)}: serial {t1 - t0:.1f} s, 2 dask workers {t2 - t1:.1f} s, "
            f"identical: {same}"
        )
    path = Path("results/bench/grappler.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2, default=float))
    print(f"wrote {path}")
    if rt_full < TARGET_SIM_S_PER_WALL_S:
        print(f"TARGET MISSED: {rt_full:.1f} < {TARGET_SIM_S_PER_WALL_S} sim s per wall s")
        return 1
    print("target met")
    return 0


if __name__ == "__main__":
    sys.exit(main())

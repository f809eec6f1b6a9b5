"""Grappler speed: simulated seconds per wall second for one capture, sweep throughput on dask.

Side by side in one process:

* ours - ``run_capture`` (MuJoCo + controller + logging + cage test), default design;
* anchor A - bare ``mujoco.mj_step`` on the same compiled scene with the arms locked (the floor
  our Python controller adds to), timed on the same machine now;
* anchor B - the figure quoted for a quick 3 x 6 model in REFERENCES.md section 7 (~10x real
  time; not re-runnable here, quoted only).

Sweep throughput: the same small envelope run serially and on 2 dask workers.

Usage: ``.venv/bin/python benchmarks/bench_grappler.py [--quick]``; writes
``results/bench/grappler.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import mujoco

from ejecta.grappler import build_model, initial_data, run_capture, scenario_with
from ejecta.grappler.config import EnvelopeConfig
from ejecta.grappler.envelope import sweep

QUOTED_REALTIME = 10.0  # REFERENCES.md section 7: quick 3x6 MuJoCo 4.0 model


def bare_stepping(seconds: float) -> float:
    sc = scenario_with(spin=1.0)
    gm = build_model(sc)
    d = initial_data(gm)
    n = int(seconds / gm.model.opt.timestep)
    t0 = time.perf_counter()
    mujoco.mj_step(gm.model, d, n)
    return seconds / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    out: dict[str, object] = {}

    rows = []
    for strat in ("ripple", "naive"):
        r = run_capture(offset=0.005, spin=1.0, strategy=strat)
        rows.append((strat, r))
        out[f"capture_{strat}"] = {
            k: r[k] for k in ("captured", "sim_time_s", "wall_time_s", "realtime_factor", "n_arms")
        }
    bare = bare_stepping(5.0 if args.quick else 20.0)
    out["bare_mujoco_realtime"] = bare
    print("single capture, default design (machine contended):")
    print(f"{'':24s} {'sim s/wall s':>12s} {'vs bare mujoco':>15s} {'vs quoted 10x':>14s}")
    for strat, r in rows:
        rt = r["realtime_factor"]
        print(
            f"ours ({strat:7s})          {rt:12.1f} {rt / bare:15.3f} {rt / QUOTED_REALTIME:14.2f}"
        )
    print(f"anchor: bare mj_step     {bare:12.1f} {1.0:15.3f} {bare / QUOTED_REALTIME:14.2f}")

    cfg = EnvelopeConfig(
        offsets=[0.0, 0.02] if args.quick else [0.0, 0.01, 0.02, 0.03],
        spins=[1.0, 4.0],
        strategies=["ripple"],
    )
    n = len(cfg.offsets) * len(cfg.spins)
    t0 = time.perf_counter()
    serial = sweep(cfg, seed=0, workers=1)
    t_serial = time.perf_counter() - t0
    t0 = time.perf_counter()
    par = sweep(cfg, seed=0, workers=2)
    t_par = time.perf_counter() - t0
    same = bool((serial["captured"].to_numpy() == par["captured"].to_numpy()).all())
    out["sweep"] = {
        "cases": n,
        "serial_s": t_serial,
        "dask2_s": t_par,
        "captures_per_min_serial": 60 * n / t_serial,
        "captures_per_min_dask2": 60 * n / t_par,
        "speedup": t_serial / t_par,
        "same_results": same,
    }
    print(
        f"sweep of {n} captures: serial {t_serial:.1f} s ({60 * n / t_serial:.1f}/min), "
        f"2 dask workers {t_par:.1f} s ({60 * n / t_par:.1f}/min), ratio {t_serial / t_par:.2f}, "
        f"identical results: {same}"
    )
    path = Path("results/bench/grappler.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2, default=float))
    print(f"wrote {path}")


if __name__ == "__main__":
    main()

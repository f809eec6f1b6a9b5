"""Terminal-approach benchmark: ms per simulated terminal run (target <= 30 ms).

Run: .venv/bin/python benchmarks/bench_terminal.py [--quick] [--runs N]

1. ``ejecta.mission.terminal.simulate_terminal`` on the seeded demo case of
   :mod:`ejecta.mission.terminal_scenario` (200 m, 0.15 m/s closing, Bennu point mass), default
   :class:`~ejecta.mission.terminal.TerminalConfig` (LP allocator, 2 s / 10 s control periods):
   median and 90th percentile wall time per run, control periods per run, calls of the caller's
   ``accel_fn`` and ``target_true_fn`` per run, and the contact statistics of the same runs.
2. The same with ``differential_gravity = "field"`` (the callable sampled every 30 s).
3. ``simulate_docking`` on the demo docking case.
4. Anchor, side by side in this process: the thrusters room's closed-loop 6-DOF PWM simulation
   ``ejecta.thrusters.simulate`` (default SimulationConfig, LP allocator, 900 periods of 0.1 s);
   both are compared per control period and the ratio printed.

Times are CPU seconds of this process (``time.process_time``: the per-core cost that sets the
campaign's attempts per second per core, robust on a shared machine) and wall seconds. Exit
status 1 when the median CPU time of a terminal run exceeds 30 ms. Writes
results/bench/terminal.json.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from ejecta.mission.terminal import TerminalConfig, simulate_docking, simulate_terminal
from ejecta.mission.terminal_scenario import demo_case, demo_docking_case
from ejecta.thrusters import load_default_layout, simulate
from ejecta.thrusters.config import SimulationConfig

OUT = Path("results/bench")
TARGET_MS = 30.0


class _Counted:
    """Wrap a callable and count its calls."""

    def __init__(self, fn):
        self.fn = fn
        self.calls = 0

    def __call__(self, *args):
        self.calls += 1
        return self.fn(*args)


def _terminal_runs(n: int, cfg: TerminalConfig, docking: bool = False) -> dict:
    times, cpus, steps, acc_calls, tgt_calls, res = [], [], [], [], [], []
    for seed in range(n):
        case = demo_docking_case(seed) if docking else demo_case(seed)
        case["accel_fn"] = _Counted(case["accel_fn"])
        case["target_true_fn"] = _Counted(case["target_true_fn"])
        fn = simulate_docking if docking else simulate_terminal
        t, c = time.perf_counter(), time.process_time()
        r = fn(**case, cfg=cfg, rng=np.random.default_rng(seed))
        times.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
        steps.append(r.n_steps)
        acc_calls.append(case["accel_fn"].calls)
        tgt_calls.append(case["target_true_fn"].calls)
        res.append(r)
    ok = [r for r in res if r.reached]

    def stat(vals: list[float]) -> dict:
        a = np.asarray(vals, dtype=float)
        return {"mean": float(a.mean()), "p95": float(np.percentile(a, 95))} if a.size else {}

    t_ms = 1e3 * np.asarray(times)
    c_ms = 1e3 * np.asarray(cpus)
    return {
        "cpu_ms_median": float(np.median(c_ms)),
        "cpu_ms_p90": float(np.percentile(c_ms, 90)),
        "runs": n,
        "reached": len(ok),
        "reasons": sorted({r.reason for r in res if r.reason}),
        "ms_median": float(np.median(t_ms)),
        "ms_p90": float(np.percentile(t_ms, 90)),
        "us_per_period": float(1e3 * np.sum(c_ms) / max(1, np.sum(steps))),
        "periods_per_run": float(np.mean(steps)),
        "accel_fn_calls_per_run": float(np.mean(acc_calls)),
        "target_fn_calls_per_run": float(np.mean(tgt_calls)),
        "offset_mm": stat([1e3 * r.contact_offset_m for r in ok]),
        "closing_mm_s": stat([1e3 * r.closing_speed_m_s for r in ok]),
        "align_deg": stat([r.align_err_deg for r in ok]),
        "dv_m_s": stat([r.dv_m_s for r in ok]),
        "propellant_g": stat([1e3 * r.propellant_kg for r in ok]),
        "duration_s": stat([r.duration_s for r in ok]),
    }


def _anchor(repeats: int) -> dict:
    layout = load_default_layout()
    cfg = SimulationConfig()
    simulate(layout, cfg, "lp")  # compile / warm
    best = np.inf
    for _ in range(repeats):
        t = time.process_time()
        simulate(layout, cfg, "lp")
        best = min(best, time.process_time() - t)
    periods = int(round(cfg.duration_s / cfg.control_period_s))
    return {"ms_per_run": 1e3 * best, "periods": periods, "us_per_period": 1e6 * best / periods}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="10 runs per case")
    ap.add_argument("--runs", type=int, default=50)
    args = ap.parse_args()
    n = 10 if args.quick else args.runs
    # warm the numba kernels (compile / load from the cache) outside the timings
    simulate_terminal(**demo_case(99), cfg=TerminalConfig(), rng=np.random.default_rng(0))
    out = {
        "terminal": _terminal_runs(n, TerminalConfig()),
        "terminal_field": _terminal_runs(
            max(5, n // 5), TerminalConfig(differential_gravity="field")
        ),
        "docking": _terminal_runs(max(5, n // 5), TerminalConfig(), docking=True),
        "anchor_thrusters_simulate": _anchor(3),
    }
    term = out["terminal"]
    ratio = term["us_per_period"] / out["anchor_thrusters_simulate"]["us_per_period"]
    out["ratio_us_per_period_vs_anchor"] = ratio
    out["target_ms"] = TARGET_MS
    out["met"] = term["cpu_ms_median"] <= TARGET_MS
    for key in ("terminal", "terminal_field", "docking"):
        r = out[key]
        print(
            f"{key:15s} CPU {r['cpu_ms_median']:5.1f} ms/run median ({r['cpu_ms_p90']:.1f} p90), "
            f"wall {r['ms_median']:5.1f} ms, "
            f"{r['periods_per_run']:.0f} periods, {r['us_per_period']:.1f} us/period, "
            f"accel_fn {r['accel_fn_calls_per_run']:.0f} / target_fn "
            f"{r['target_fn_calls_per_run']:.0f} calls per run, reached {r['reached']}/{r['runs']}"
        )
    print(
        f"contact (terminal, {term['reached']} runs): offset {term['offset_mm']['mean']:.2f} mm "
        f"(p95 {term['offset_mm']['p95']:.2f}), closing {term['closing_mm_s']['mean']:.2f} mm/s "
        f"(p95 {term['closing_mm_s']['p95']:.2f}), "
        f"misalignment {term['align_deg']['mean']:.2f} deg "
        f"(p95 {term['align_deg']['p95']:.2f}), propellant {term['propellant_g']['mean']:.2f} g"
    )
    a = out["anchor_thrusters_simulate"]
    print(
        f"anchor ejecta.thrusters.simulate: {a['ms_per_run']:.1f} ms CPU for "
        f"{a['periods']} periods "
        f"= {a['us_per_period']:.1f} us/period; terminal / anchor per period = {ratio:.3f}"
    )
    print(
        f"target <= {TARGET_MS:.0f} ms CPU per terminal run (one core): "
        f"{'met' if out['met'] else 'MISSED'} ({term['cpu_ms_median']:.1f} ms; wall "
        f"{term['ms_median']:.1f} ms on this machine now, {os.getloadavg()[0]:.1f} load average)"
    )
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "terminal.json").write_text(json.dumps(out, indent=2))
    return 0 if out["met"] else 1


if __name__ == "__main__":
    sys.exit(main())

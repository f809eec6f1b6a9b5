"""Accuracy check of the ``literature`` preset against Chesley et al. 2020 (not a timing).

Runs the preset (its default physics and observation model) for ``--days`` days on several
seeds and compares the *tracked* (observed) sample with the published statistics of the 313
fitted trajectories: 65 % suborbital, 20 % more than one orbit, 15 % escape, ~6 h median
lifetime, median diameter 0.74 cm (doi 10.1029/2019JE006363). For each number it prints ours
(mean and range over the seeds), Chesley's, and the difference in units of the sampling error
of a 313-particle sample (binomial for the fractions; bootstrap of 313 of our tracked
particles for the median lifetime).

Run: ``.venv/bin/python benchmarks/check_literature_preset.py [--days 180] [--seeds 1 2 3 4]``
(~35 s per seed on 2 cores); writes results/bench/literature_preset.json.

Targets (exit 1 when one is missed): the figures this toolkit states for the preset (presets.py,
CHANGELOG: 180 days, seeds 1-4, tracked 66.7 / 18.4 / 14.9 %, median lifetime 6.0 h pooled)
reproduced to +-1 point and +-0.3 h by the default run; and every fraction within 2 sigma of
Chesley's (313-particle sampling error).
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from _common import Targets, machine_load
from ejecta.environment import run_population
from ejecta.environment.analysis import summary

REPO = Path(__file__).resolve().parents[1]
CHESLEY = {"reimpact": 0.65, "orbit": 0.20, "escape": 0.15}
CHESLEY_N = 313
CHESLEY_MEDIAN_H = 6.0
CHESLEY_MEDIAN_D_CM = 0.74
#: This toolkit's stated figures for the default run (180 days, seeds 1-4; presets.py).
STATED = {"reimpact": 0.667, "orbit": 0.184, "escape": 0.149}
STATED_MEDIAN_H = 6.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=float, default=180.0)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    args = ap.parse_args()
    load_before = machine_load("before")
    rows, lifetimes = [], []
    t0 = time.perf_counter()
    for seed in args.seeds:
        table = run_population("literature", args.days, seed)
        s = summary(table)
        rows.append(s)
        seen = table["observed"].to_numpy(bool)
        lifetimes.append(table["flight_time_s"].to_numpy(float)[seen] / 3600.0)
        split = " / ".join(
            f"{100 * s[f'observed_fraction_{o}']:.1f}" for o in ("reimpact", "orbit", "escape")
        )
        print(
            f"seed {seed}: {s['n']} launched, {s['observed_n']} tracked: {split} %, median "
            f"{s['observed_median_lifetime_h']:.2f} h",
            flush=True,
        )
    pooled = np.concatenate(lifetimes)
    rng = np.random.default_rng(0)
    boot = [np.median(rng.choice(pooled, CHESLEY_N)) for _ in range(2000)]
    sd_median = float(np.std(boot))
    report: dict = {"days": args.days, "seeds": args.seeds, "elapsed_s": time.perf_counter() - t0}
    print(f"\n{'quantity':28s} {'ours (range)':>24s} {'Chesley':>9s} {'(ours-C)/sigma':>15s}")
    for o, ref in CHESLEY.items():
        v = np.array([r[f"observed_fraction_{o}"] for r in rows])
        sigma = math.sqrt(ref * (1 - ref) / CHESLEY_N)
        z = (v.mean() - ref) / sigma
        rng_txt = f"{100 * v.mean():.1f} ({100 * v.min():.1f}-{100 * v.max():.1f}) %"
        print(f"{'fraction ' + o:28s} {rng_txt:>24s} {100 * ref:8.0f}% {z:15.2f}")
        report[f"fraction_{o}"] = {"ours": v.tolist(), "chesley": ref, "z": z}
    med = np.array([r["observed_median_lifetime_h"] for r in rows])
    z = (float(np.median(pooled)) - CHESLEY_MEDIAN_H) / sd_median
    txt = f"{np.median(pooled):.2f} ({med.min():.2f}-{med.max():.2f}) h"
    print(f"{'median lifetime':28s} {txt:>24s} {CHESLEY_MEDIAN_H:8.1f}h {z:15.2f}")
    report["median_lifetime_h"] = {
        "ours_pooled": float(np.median(pooled)),
        "per_seed": med.tolist(),
        "sd_313": sd_median,
        "z": z,
    }
    dcm = np.array([r["observed_median_diameter_cm"] for r in rows])
    txt = f"{dcm.mean():.2f} ({dcm.min():.2f}-{dcm.max():.2f}) cm"
    print(f"{'median diameter':28s} {txt:>24s} {CHESLEY_MEDIAN_D_CM:7.2f}cm")
    report["median_diameter_cm"] = {"ours": dcm.tolist(), "chesley": CHESLEY_MEDIAN_D_CM}
    longest = np.array([r["observed_max_lifetime_d"] for r in rows])
    older = [float(np.mean(x > 6 * 24.0)) for x in lifetimes]
    print(
        f"{'tracked living > 6 days':28s} {100 * min(older):.1f}-{100 * max(older):.1f} % "
        f"(Chesley's longest: 6 days; ours {longest.max():.1f} d, the propagation horizon)"
    )
    report["fraction_older_than_6_days"] = older
    default_run = args.days == 180.0 and sorted(args.seeds) == [1, 2, 3, 4]
    tg = Targets("check_literature_preset")
    for o in CHESLEY:
        v = float(np.mean(report[f"fraction_{o}"]["ours"]))
        z = abs(report[f"fraction_{o}"]["z"])
        tg.check(f"tracked fraction {o}: |ours - Chesley| / sigma_313", z, "<=", 2.0)
        if default_run:
            tg.check(f"tracked fraction {o}: |ours - stated {100 * STATED[o]:.1f} %|",
                     100 * abs(v - STATED[o]), "<=", 1.0, "points")  # fmt: skip
    if default_run:
        tg.check("median lifetime pooled: |ours - stated 6.0 h|",
                 abs(float(np.median(pooled)) - STATED_MEDIAN_H), "<=", 0.3, "h")  # fmt: skip
    report["load_before"], report["load_after"] = load_before, machine_load("after")
    tg.report()
    report["targets"] = tg.as_dict()
    out = REPO / "results" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    (out / "literature_preset.json").write_text(json.dumps(report, indent=2))
    print("-> results/bench/literature_preset.json")
    raise SystemExit(tg.exit_code())


if __name__ == "__main__":
    main()

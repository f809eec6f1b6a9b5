"""Environment benchmark: a 45-day ``paper`` population on the v20 Bennu shape, with spin.

Ours: ``ejecta.environment.run_population`` (numba DOP853, the "fast" field with its grid down to
the surface, ``DynamicsConfig.fast_exact_below_m = 0``; impact on the exact 12,288-facet
polyhedron; observation included; all particles), target < 60 s on 2 cores.
Anchor: scipy ``solve_ivp(method="DOP853")`` with the exact polyhedron gravity
(``body.gravity_model("polyhedron").acceleration``) and a surface-crossing event, on a random
subsample of the same particles. scipy on the exact 12,288-facet field needs minutes for one
multi-day orbiter, so the ratio is taken on the subsample with both sides capped at the same
``--ref-hours`` horizon (ours: ``propagate_launches`` on the same rows), and the population
total of the anchor is *extrapolated* as ratio x our full time (stated in the output). The
subsample's outcomes at that horizon are compared between both sides (an accuracy check of the
fast path against the exact field).

Targets (exit 1 when one is missed): ours < 60 s for the 45-day population on 2 cores (a
``--days D`` run is held to the same rate, 60 s x D / 45; ``--quick`` runs 5 days); every
subsample particle has the same outcome on both sides. The v20 shape is required (exit 2 when it
is missing; ``--shape default`` runs the built-in shape on request).

Run: ``.venv/bin/python benchmarks/bench_environment.py [--quick] [--shape PATH|default]``;
writes results/bench/environment.json.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from _common import Targets, machine_load
from ejecta.config import apply_overrides

REPO = Path(__file__).resolve().parents[1]
V20 = (
    Path(os.environ.get("EJECTA_SHARED_DATA", REPO.parent / "shared" / "data" / "bennu"))
    / "g_12580mm_spc_obj_0000n00000_v020_noComments.obj"
)


def scipy_reference(body, row, t_max, rtol):
    """One particle with scipy DOP853 + exact polyhedron; returns (outcome, flight, seconds)."""
    from scipy.integrate import solve_ivp

    g = body.gravity_model("polyhedron")
    w = body.spin_rate
    r_esc = 10.0 * body.shape.max_radius
    t0 = float(row["launch_time_s"])
    y0 = np.array([row[f"r0_N_{a}"] for a in "xyz"] + [row[f"v0_N_{a}"] for a in "xyz"] + [0.0])

    def c_nb(t):
        th = w * t
        c, s = math.cos(th), math.sin(th)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def rhs(t, y):
        C = c_nb(t)
        a = C @ g.acceleration((C.T @ y[:3])[None])[0]
        h = np.linalg.norm(np.cross(y[:3], y[3:6])) / (y[:3] @ y[:3])
        return np.concatenate([y[3:6], a, [h]])

    def surface(t, y):
        r_B = c_nb(t).T @ y[:3]
        lat, lon = body.lat_lon(r_B[None])
        p, _, _ = body.surface_point(lat, lon)
        return float(np.linalg.norm(r_B) - np.linalg.norm(p[0]))

    def escape(t, y):
        e = 0.5 * y[3:6] @ y[3:6] - body.mu / np.linalg.norm(y[:3])
        return float(np.linalg.norm(y[:3]) - r_esc) if e > 0 else -1.0

    surface.terminal, surface.direction = True, -1
    escape.terminal, escape.direction = True, 1
    rv, vs = body.shape.max_radius, math.sqrt(body.mu / body.shape.max_radius)
    atol = rtol * np.array([rv] * 3 + [vs] * 3 + [1.0])
    tic = time.perf_counter()
    sol = solve_ivp(
        rhs, (t0, t0 + t_max), y0, method="DOP853", rtol=rtol, atol=atol, events=(surface, escape)
    )
    el = time.perf_counter() - tic
    revs = sol.y[6, -1] / (2 * math.pi)
    if revs > 1:
        out = "orbit"
    elif sol.t_events[0].size:
        out = "reimpact"
    elif sol.t_events[1].size:
        out = "escape"
    else:
        out = "orbit"
    return out, sol.t[-1] - t0, el


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="5 days, 3 reference particles, 3 h")
    ap.add_argument("--shape", default=str(V20))
    ap.add_argument("--days", type=float, default=None)
    ap.add_argument("--ref", type=int, default=None, help="reference subsample size")
    ap.add_argument(
        "--ref-hours", type=float, default=None, help="horizon of the ratio runs (6; quick 3)"
    )
    args = ap.parse_args()
    warnings.simplefilter("ignore")
    import numba

    from ejecta.body import Body
    from ejecta.environment import (
        DynamicsConfig,
        ObservationConfig,
        SunConfig,
        propagate_launches,
        run_population,
    )

    days = args.days or (5.0 if args.quick else 45.0)
    n_ref = args.ref or (3 if args.quick else 12)
    if args.ref_hours is None:
        args.ref_hours = 3.0 if args.quick else 6.0
    shape = Path(args.shape)
    if args.shape == "default":
        body = Body.default("bennu")
    elif shape.is_file():
        body = Body.from_obj(shape, units="km")
    else:
        print(
            f"shape not found at {shape} (set EJECTA_SHARED_DATA or --shape); pass"
            " --shape default to run on the built-in body",
            file=sys.stderr,
        )
        raise SystemExit(2)
    load_before = machine_load("before")
    t_max = 7 * 86400.0
    dyn = DynamicsConfig(gravity="fast", t_max_s=t_max, rtol=1e-9)
    numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS))
    # warm-up: field build (cached on disk) and kernel compilation, outside the timing
    tic = time.perf_counter()
    run_population(
        "paper", 0.2, 99, body=body, dynamics=dyn, observation=ObservationConfig(enabled=False)
    )
    warm = time.perf_counter() - tic
    tic = time.perf_counter()
    table = run_population("paper", days, 1, body=body, dynamics=dyn, chunk_size=256)
    ours = time.perf_counter() - tic
    n = len(table)

    rng = np.random.default_rng(0)
    rows = np.sort(rng.choice(n, size=min(n_ref, n), replace=False))
    h_ref = args.ref_hours * 3600.0
    sub = table.iloc[rows]
    dyn_ref = apply_overrides(dyn, {"t_max_s": h_ref})
    propagate_launches(sub.iloc[:1], body, dyn_ref, SunConfig(), None)  # warm
    tic = time.perf_counter()
    mine = propagate_launches(sub, body, dyn_ref, SunConfig(), None)
    ours_sub = time.perf_counter() - tic
    ref_t, agree, details = [], 0, []
    for k, i in enumerate(rows):
        row = table.iloc[int(i)]
        out, flight, el = scipy_reference(body, row, h_ref, 1e-9)
        ref_t.append(el)
        agree += out == mine["outcome"].iloc[k]
        details.append(
            {
                "row": int(i),
                "ours": mine["outcome"].iloc[k],
                "scipy": out,
                "flight_ours_h": mine["flight_time_s"].iloc[k] / 3600,
                "flight_scipy_h": flight / 3600,
                "scipy_s": el,
            }
        )
    ratio = float(np.sum(ref_t)) / ours_sub
    res = {
        "case": f"{days:g}-day paper population on {body!r}, spin, t_max 7 d, rtol 1e-9",
        "particles": n,
        "ours_s": ours,
        "ours_warmup_s": warm,
        "numba_threads": numba.get_num_threads(),
        "anchor": "scipy solve_ivp DOP853 + exact polyhedron (same rtol)",
        "ratio_subsample": int(len(rows)),
        "ratio_horizon_h": args.ref_hours,
        "ours_subsample_s": ours_sub,
        "anchor_subsample_s": float(np.sum(ref_t)),
        "ratio": ratio,
        "anchor_extrapolated_population_s": ratio * ours,
        "outcome_agreement": f"{agree}/{len(rows)}",
        "flight_time_max_rel_diff": float(
            max(
                abs(d["flight_ours_h"] - d["flight_scipy_h"]) / max(d["flight_scipy_h"], 1e-9)
                for d in details
            )
        ),
        "outcome_fractions": table["outcome"].value_counts(normalize=True).to_dict(),
        "observed_per_day": float(table["observed"].sum() / days),
        "details": details,
    }
    per = float(np.mean(ref_t))
    ref_total = ratio * ours
    print(f"{'case':>22}: {res['case']}")
    print(
        f"{'ours':>22}: {ours:8.2f} s for {n} particles ({numba.get_num_threads()} threads; "
        f"warm-up {warm:.1f} s)"
    )
    print(
        f"{'subsample':>22}: {len(rows)} particles, {args.ref_hours:g} h horizon: ours "
        f"{ours_sub:.3f} s, scipy DOP853 + exact polyhedron {np.sum(ref_t):.1f} s "
        f"({per:.2f} s/particle)"
    )
    print(
        f"{'ratio':>22}: {res['ratio']:8.1f} x   (anchor population extrapolated: "
        f"{ref_total:.0f} s; target: ours < 60 s)"
    )
    print(f"{'outcome agreement':>22}: {res['outcome_agreement']}")
    res["load_before"], res["load_after"] = load_before, machine_load("after")
    tg = Targets("bench_environment", quick=args.quick)
    target_s = 60.0 * days / 45.0
    res["target_s"] = target_s
    tg.check(f"ours: {days:g}-day population, wall", ours, "<", target_s, "s")
    tg.check("subsample outcomes agreeing with scipy (fraction)", agree / len(rows), ">=", 1.0)
    tg.report()
    res["targets"] = tg.as_dict()
    out = REPO / "results" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    (out / "environment.json").write_text(json.dumps(res, indent=2, default=str))
    raise SystemExit(tg.exit_code())


if __name__ == "__main__":
    main()

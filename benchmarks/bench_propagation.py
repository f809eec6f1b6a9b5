"""Batch propagation benchmark: ejecta's numba DOP853 vs scipy.integrate.solve_ivp(DOP853).

Same field, same particles, same tolerances, side by side in one process. Particles: launched
from the default Bennu (synthetic top shape) at uniform random surface points, 5-30 cm/s relative
to the rotating surface, within 30 deg of the local normal, plus the surface rotation velocity.
Ours: ``propagate_batch`` with impact/escape events (2 threads, and 1 thread). SciPy integrates
the same equations from t0 to *our* event time for each particle, with no event functions (so it
does strictly less work), with two ways of getting gravity:

A. the issue's anchor: the gravity model's Python API (``ejecta.dynamics.eom``, which calls
   ``model.acceleration`` once per right-hand side), on a subset because it is slow;
B. a stronger anchor: the model's numba kernel called directly from the Python right-hand side.

Agreement: final positions of the two, and for impacts how far SciPy's position at our impact
time is from the surface. Writes results/bench/propagation.json.

Targets (issue 20; exit 1 when one is missed, exit 2 when heyoka cannot be imported):
``propagate_batch`` on 2 threads >= 20x faster than A and >= 5x faster than B, at the same
tolerance; SciPy's position at our impact times within 5 mm of the surface (the same impacts,
to half the diameter of the smallest 1 cm particle; measured 1.9 mm in a quick run).

    .venv/bin/python benchmarks/bench_propagation.py [--quick] [--n 200] [--gravity fast]
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numba
import numpy as np
from scipy.integrate import solve_ivp

from _common import Targets, machine_load, require_anchor
from ejecta.body import Body
from ejecta.core import surface as S
from ejecta.dynamics import Outcome, eom, propagate_batch, surface_grid


def launches(body, n, seed=20190106):
    rng = np.random.default_rng(seed)
    lat = np.degrees(np.arcsin(rng.uniform(-1.0, 1.0, n)))
    lon = rng.uniform(-180.0, 180.0, n)
    r, _facet, nrm = body.surface_point(lat, lon)
    tang = np.cross(nrm, rng.normal(size=(n, 3)))
    tang /= np.linalg.norm(tang, axis=1)[:, None]
    tilt = np.radians(rng.uniform(0.0, 30.0, n))
    d = np.cos(tilt)[:, None] * nrm + np.sin(tilt)[:, None] * tang
    speed = rng.uniform(0.05, 0.30, n)
    r0 = r + 1e-3 * nrm  # 1 mm above the facet: a launch, not a rounding error
    v0 = speed[:, None] * d + np.cross([0.0, 0.0, body.spin_rate], r0)
    return r0, v0


def run_ours(body, r0, v0, t_max, gravity, rtol, threads, repeats):
    best = np.inf
    res = None
    for _ in range(repeats):
        t = time.perf_counter()
        res = propagate_batch(body, r0, v0, t_max, gravity=gravity, rtol=rtol, threads=threads)
        best = min(best, time.perf_counter() - t)
    return res, best


def scipy_run(f, r0, v0, t_end, rtol, atol):
    t = time.perf_counter()
    end = np.empty((r0.shape[0], 3))
    nfev = 0
    for i in range(r0.shape[0]):
        y0 = np.concatenate([r0[i], v0[i]])
        sol = solve_ivp(f, (0.0, t_end[i]), y0, method="DOP853", rtol=rtol, atol=atol)
        end[i] = sol.y[:3, -1]
        nfev += sol.nfev
    return end, time.perf_counter() - t, nfev


def surface_gap(body, p_b):
    """Signed radial distance [m] of a body-fixed point from the surface (+ above)."""
    sg = surface_grid(body.shape)
    _f, rho = S.radial_surface(*p_b, sg[0], sg[1], sg[2], sg[3], sg[4], sg[5])
    return float(np.linalg.norm(p_b) - rho)


def heyoka_section(body, r0, v0, t_max, rtol, repeats):
    """C: point-mass field (expressible in heyoka): ejecta vs SciPy (kernel) vs heyoka Taylor."""
    hy = require_anchor("heyoka", "heyoka")
    n = r0.shape[0]
    model = body.gravity_model("point_mass")
    res, t_ours = run_ours(body, r0, v0, t_max, model, rtol, 1, repeats)
    mu = float(body.mu)
    x, y, z, vx, vy, vz = hy.make_vars("x", "y", "z", "vx", "vy", "vz")
    k = -mu * (x**2 + y**2 + z**2) ** -1.5
    t = time.perf_counter()
    ta = hy.taylor_adaptive(
        [(x, vx), (y, vy), (z, vz), (vx, k * x), (vy, k * y), (vz, k * z)], [0.0] * 6, tol=rtol
    )
    t_build = time.perf_counter() - t
    end_hy = np.empty((n, 3))
    t = time.perf_counter()
    for i in range(n):
        ta.time = 0.0
        ta.state[:] = np.concatenate([r0[i], v0[i]])
        ta.propagate_until(float(res.t_end[i]))
        end_hy[i] = ta.state[:3]
    t_hy = time.perf_counter() - t

    def f(t_, s):
        d2 = s[0] ** 2 + s[1] ** 2 + s[2] ** 2
        kk = -mu / (d2 * np.sqrt(d2))
        return np.array([s[3], s[4], s[5], kk * s[0], kk * s[1], kk * s[2]])

    end_sp, t_sp, _ = scipy_run(f, r0, v0, res.t_end, rtol, np.asarray(res.info["atol"]))
    print(f"C) {n} particles, point-mass field (heyoka build {t_build:.2f} s, not counted)")
    for label, tt in (
        ("  scipy solve_ivp DOP853 (numpy rhs)", t_sp),
        ("  heyoka taylor_adaptive (no events)", t_hy),
        ("  ejecta propagate_batch, 1 thread (events)", t_ours),
    ):
        print(f"{label:44s}{tt:10.3f}{1e3 * tt / n:19.3f}{t_sp / tt:9.1f}")
    d_hy = np.linalg.norm(end_hy - res.r_end_N, axis=1)
    d_sp = np.linalg.norm(end_sp - res.r_end_N, axis=1)
    print(
        f"  final positions vs ejecta: heyoka max {d_hy.max():.2e} m, scipy max {d_sp.max():.2e} m"
    )
    return {
        "n": n,
        "scipy_s": t_sp,
        "heyoka_s": t_hy,
        "ejecta_1thread_s": t_ours,
        "ratio_ejecta": t_sp / t_ours,
        "ratio_heyoka": t_sp / t_hy,
        "heyoka_diff_max_m": float(d_hy.max()),
        "scipy_diff_max_m": float(d_sp.max()),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="40 particles, one repeat")
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--gravity", default="fast")
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--t-max", type=float, default=2 * 86400.0)
    ap.add_argument("--n-model-api", type=int, default=20, help="particles for anchor A")
    ap.add_argument(
        "--exact-below",
        type=float,
        default=None,
        help="fast model option: exact polyhedron this close to the surface [m] (0: grid only)",
    )
    ap.add_argument("--out", default="results/bench/propagation.json")
    args = ap.parse_args()
    n = 40 if args.quick else args.n
    repeats = 1 if args.quick else 3
    require_anchor("heyoka", "heyoka")
    load_before = machine_load("before")

    body = Body.default("bennu")
    opts = {} if args.exact_below is None else {"exact_below": args.exact_below}
    model = body.gravity_model(args.gravity, **opts)
    r0, v0 = launches(body, n)
    # warm-up: JIT / cache load and the fast model's precomputation
    propagate_batch(body, r0[:2], v0[:2], 10.0, gravity=model, rtol=args.rtol)

    res2, t2 = run_ours(body, r0, v0, args.t_max, model, args.rtol, None, repeats)
    res1, t1 = run_ours(body, r0, v0, args.t_max, model, args.rtol, 1, repeats)
    assert np.array_equal(res1.t_end, res2.t_end), "thread count changed the results"
    atol = np.asarray(res2.info["atol"])

    # Anchor A (the issue's): SciPy with the gravity model's Python API, on a subset (slow).
    m = min(n, 8 if args.quick else args.n_model_api)
    f_api = eom(body, model, frame="inertial", spin_accel=body.spin_accel)
    end_api, t_api, _ = scipy_run(f_api, r0[:m], v0[:m], res2.t_end[:m], args.rtol, atol)
    _, t_sub2 = run_ours(body, r0[:m], v0[:m], args.t_max, model, args.rtol, None, repeats)
    _, t_sub1 = run_ours(body, r0[:m], v0[:m], args.t_max, model, args.rtol, 1, repeats)

    # Anchor B (stronger): SciPy calling the same numba kernel directly, no input checks.
    kern, data, w = model.kernel, model.kernel_data, body.spin_rate

    def f_kernel(t, y):
        th = w * t
        c, s = np.cos(th), np.sin(th)
        rb = np.array([c * y[0] + s * y[1], -s * y[0] + c * y[1], y[2]])
        ab = np.empty(3)
        kern(rb, data, ab)
        return np.array([y[3], y[4], y[5], c * ab[0] - s * ab[1], s * ab[0] + c * ab[1], ab[2]])

    if body.spin_accel != 0.0:
        raise SystemExit("anchor B assumes uniform spin")
    end_sp, t_sp, nfev = scipy_run(f_kernel, r0, v0, res2.t_end, args.rtol, atol)

    dr = np.linalg.norm(end_sp - res2.r_end_N, axis=1)
    dr_api = np.linalg.norm(end_api - res2.r_end_N[:m], axis=1)
    hit = res2.outcome == Outcome.IMPACT
    th = body.spin_rate * res2.t_end[hit]
    c, s = np.cos(th), np.sin(th)
    e = end_sp[hit]
    e_b = np.stack([c * e[:, 0] + s * e[:, 1], -s * e[:, 0] + c * e[:, 1], e[:, 2]], axis=1)
    gap = np.array([surface_gap(body, p) for p in e_b])

    counts = {o.name: int(np.sum(res2.outcome == o)) for o in Outcome}
    multi = int(np.sum((res2.outcome == Outcome.TIMEOUT) & (res2.revolutions > 1.0)))
    nt = numba.get_num_threads()
    print(
        f"particles {n}, gravity {args.gravity!r} {opts}, rtol {args.rtol:g}, "
        f"t_max {args.t_max:g} s"
    )
    print(f"outcomes {counts}; timeouts with > 1 revolution: {multi}")
    print(f"{'':44s}{'time [s]':>10s}{'per particle [ms]':>19s}{'ratio':>9s}")

    def row(label, tt, k, ref):
        print(f"{label:44s}{tt:10.3f}{1e3 * tt / k:19.3f}{ref / tt:9.1f}")

    print(f"A) {m} particles, SciPy with the model's Python API")
    row("  scipy solve_ivp DOP853 + model.acceleration", t_api, m, t_api)
    row("  ejecta propagate_batch, 1 thread", t_sub1, m, t_api)
    row(f"  ejecta propagate_batch, {nt} threads", t_sub2, m, t_api)
    print(f"B) {n} particles, SciPy calling the numba kernel directly")
    row("  scipy solve_ivp DOP853 + kernel", t_sp, n, t_sp)
    row("  ejecta propagate_batch, 1 thread", t1, n, t_sp)
    row(f"  ejecta propagate_batch, {nt} threads", t2, n, t_sp)
    print(f"steps: ejecta {int(res2.n_steps.sum())}; scipy rhs evaluations {nfev}")
    print(
        f"final positions, ejecta vs scipy: median {np.median(dr):.2e} m, max {dr.max():.2e} m "
        f"(model API: max {dr_api.max():.2e} m)"
    )
    print(
        f"scipy's position at our impact times: |radial gap to the surface| median "
        f"{np.median(np.abs(gap)):.2e} m, max {np.max(np.abs(gap)):.2e} m "
        f"over {int(hit.sum())} impacts"
    )
    out = {
        "benchmark": "propagation",
        "machine": platform.platform(),
        "n_particles": n,
        "gravity": args.gravity,
        "gravity_options": opts,
        "rtol": args.rtol,
        "t_max_s": args.t_max,
        "outcomes": counts,
        "threads": nt,
        "anchor_model_api": {
            "n": m,
            "scipy_s": t_api,
            "ejecta_1thread_s": t_sub1,
            "ejecta_threads_s": t_sub2,
            "ratio_1thread": t_api / t_sub1,
            "ratio_threads": t_api / t_sub2,
        },
        "anchor_kernel": {
            "n": n,
            "scipy_s": t_sp,
            "ejecta_1thread_s": t1,
            "ejecta_threads_s": t2,
            "ratio_1thread": t_sp / t1,
            "ratio_threads": t_sp / t2,
        },
        "final_position_diff_median_m": float(np.median(dr)),
        "final_position_diff_max_m": float(dr.max()),
        "impact_gap_median_m": float(np.median(np.abs(gap))) if gap.size else None,
    }
    out["point_mass_heyoka"] = heyoka_section(body, r0, v0, args.t_max, args.rtol, repeats)
    out["load_before"], out["load_after"] = load_before, machine_load("after")
    tg = Targets("bench_propagation", quick=args.quick)
    tg.check(f"A: scipy + model API / ours ({nt} threads)", t_api / t_sub2, ">=", 20.0, "x")
    tg.check(f"B: scipy + kernel / ours ({nt} threads)", t_sp / t2, ">=", 5.0, "x")
    if gap.size:
        tg.check("scipy at our impact times: max |gap to surface|", np.max(np.abs(gap)), "<=",
                 5e-3, "m")  # fmt: skip
    tg.report()
    out["targets"] = tg.as_dict()
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"wrote {path}")
    raise SystemExit(tg.exit_code())


if __name__ == "__main__":
    main()

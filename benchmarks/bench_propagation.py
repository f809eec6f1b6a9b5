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

C. heyoka (issue 20 item 5): what a navigation filter's prediction or a guidance coast does, a
   point-mass and a degree-8 spherical-harmonics field (rotating with the body) without surface
   events: near-circular orbits of 0.8-2 km for 6 h, heyoka's Taylor integrator
   (``taylor_adaptive``, one thread, full mode, same tolerance) against ``propagate_batch``
   (one thread, ``surface=False``), per particle, interleaved repeats, with each one's max
   final-position error against a heyoka tol-1e-15 reference. The verdict line says which is
   faster and by how much. heyoka's tolerance is a local Taylor-series error bound, not DOP853's
   rtol: compare the errors printed beside the times.

Targets (issue 20; exit 1 when one is missed, exit 2 when heyoka cannot be imported):
``propagate_batch`` on 2 threads >= 20x faster than A and >= 5x faster than B, at the same
tolerance; identical impact facets; and at our impact times, our position within max(5 mm,
2 x SciPy's own error) of a reference integration at rtol / 1000 (SciPy, same kernel). The
former fixed limit (SciPy's position within 5 mm of the surface at our impact times) was our
own and not physical: both are DOP853 at rtol 1e-10, whose global error grows with the flight,
so the limit is now scaled by SciPy's own error on the same particle. Measured (issue 20, 200
particles): median errors alike (ours 1.9e-5 m, SciPy 1.5e-5 m), but on the worst particle (a
44 h flight, 164 of our steps) ours is 3.1 cm from the reference and SciPy 6.6 mm: our step
control is looser than SciPy's at the same rtol on long flights (fewer steps), a real gap, not
chaos alone. The gap to the surface is still printed.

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

#: The reference for the impact check integrates at rtol / REF_TIGHTEN (and atol likewise).
REF_TIGHTEN = 1e3
#: Our impact point may be this far from the reference, or ERR_FACTOR x SciPy's own distance
#: from it at the benchmark tolerance, whichever is larger (half the smallest 1 cm particle).
IMPACT_FLOOR_M = 5e-3
ERR_FACTOR = 2.0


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


def surface_gap(body, p_b, with_facet=False):
    """Signed radial distance [m] of a body-fixed point from the surface (+ above), and with
    ``with_facet`` the facet under it (the radial ray's, as the impact events use)."""
    sg = surface_grid(body.shape)
    f, rho = S.radial_surface(*p_b, sg[0], sg[1], sg[2], sg[3], sg[4], sg[5])
    gap = float(np.linalg.norm(p_b) - rho)
    return (gap, int(f)) if with_facet else gap


def sh_accel(x, y, z, mu, rref, cc, ss, nmax, sqrt):
    """Exterior spherical-harmonic acceleration (M&G 2000 eqs. 3.29-3.33, unnormalised C, S) of
    body-fixed (x, y, z), written once for floats and for heyoka expressions (``sqrt``)."""
    r2 = x * x + y * y + z * z
    inv_r2 = 1.0 / r2
    rho = rref * rref * inv_r2
    x0 = x * rref * inv_r2
    y0 = y * rref * inv_r2
    z0 = z * rref * inv_r2
    top = nmax + 1
    v = [[None] * (top + 1) for _ in range(top + 1)]
    w = [[None] * (top + 1) for _ in range(top + 1)]
    v[0][0] = rref / sqrt(r2)
    w[0][0] = 0.0
    for m in range(top + 1):
        if m > 0:
            v[m][m] = (2 * m - 1) * (x0 * v[m - 1][m - 1] - y0 * w[m - 1][m - 1])
            w[m][m] = (2 * m - 1) * (x0 * w[m - 1][m - 1] + y0 * v[m - 1][m - 1])
        if m + 1 <= top:
            v[m + 1][m] = (2 * m + 1) * z0 * v[m][m]
            w[m + 1][m] = (2 * m + 1) * z0 * w[m][m]
        for n in range(m + 2, top + 1):
            c1 = (2 * n - 1) / (n - m)
            c2 = (n + m - 1) / (n - m)
            v[n][m] = c1 * z0 * v[n - 1][m] - c2 * rho * v[n - 2][m]
            w[n][m] = c1 * z0 * w[n - 1][m] - c2 * rho * w[n - 2][m]
    ax, ay, az = 0.0, 0.0, 0.0
    for n in range(nmax + 1):
        for m in range(n + 1):
            c, s = float(cc[n, m]), float(ss[n, m])
            if c == 0.0 and s == 0.0:
                continue
            if m == 0:
                ax = ax - c * v[n + 1][1]
                ay = ay - c * w[n + 1][1]
            else:
                fac = (n - m + 2) * (n - m + 1)
                ax = ax + 0.5 * (
                    (-c * v[n + 1][m + 1] - s * w[n + 1][m + 1])
                    + fac * (c * v[n + 1][m - 1] + s * w[n + 1][m - 1])
                )
                ay = ay + 0.5 * (
                    (-c * w[n + 1][m + 1] + s * v[n + 1][m + 1])
                    + fac * (-c * w[n + 1][m - 1] + s * v[n + 1][m - 1])
                )
            az = az + (n - m + 1) * (-c * v[n + 1][m] - s * w[n + 1][m])
    k = mu / (rref * rref)
    return k * ax, k * ay, k * az


def coast_states(body, n, seed=20):
    """Navigation-style coasts: near-circular orbits of radius 0.8-2 km, random planes."""
    rng = np.random.default_rng(seed)
    rad = rng.uniform(800.0, 2000.0, n)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    t = np.cross(u, rng.normal(size=(n, 3)))
    t /= np.linalg.norm(t, axis=1)[:, None]
    r0 = u * rad[:, None]
    v0 = t * (np.sqrt(body.mu / rad) * rng.uniform(0.95, 1.05, n))[:, None]
    return r0, v0


def heyoka_section(body, rtol, quick, compact_sh=False):
    """C: point-mass and spherical-harmonics coasts (no surface events): ejecta vs heyoka."""
    hy = require_anchor("heyoka", "heyoka")
    n = 16 if quick else 64
    t_end = 6 * 3600.0
    repeats = 3 if quick else 5
    r0, v0 = coast_states(body, n)
    w = float(body.spin_rate)
    fields = {
        "point_mass": (body.gravity_model("point_mass"), None),
        "harmonics_8": (body.gravity_model("harmonics", degree=8), 8),
    }
    out = {}
    print(f"C) {n} orbit coasts (0.8-2 km, {t_end / 3600:g} h), no surface events, tol {rtol:g}")
    print(f"{'':44s}{'time [s]':>10s}{'per particle [ms]':>19s}{'max err [m]':>13s}")
    for name, (model, deg) in fields.items():
        x, y, z, vx, vy, vz = hy.make_vars("x", "y", "z", "vx", "vy", "vz")
        if deg is None:
            k = -float(body.mu) * (x * x + y * y + z * z) ** -1.5
            acc = (k * x, k * y, k * z)
        else:
            th = w * hy.time
            c, s = hy.cos(th), hy.sin(th)
            xb, yb = c * x + s * y, -s * x + c * y
            args = (float(model.mu), float(model.r_ref), model.C, model.S, deg)
            abx, aby, abz = sh_accel(xb, yb, z, *args, hy.sqrt)
            acc = (c * abx - s * aby, s * abx + c * aby, abz)
            # The expression against the model's own kernel at one body-fixed point.
            p = np.array([900.0, -400.0, 300.0])
            a_ref = model.acceleration(p[None])[0]
            a_py = np.array(sh_accel(*p, *args, np.sqrt))
            assert np.allclose(a_py, a_ref, rtol=1e-12, atol=0), (a_py, a_ref)
        sys_ = [(x, vx), (y, vy), (z, vz), (vx, acc[0]), (vy, acc[1]), (vz, acc[2])]
        # Full (non-compact) mode, heyoka's fastest, for the timed integrator; the tol-1e-15
        # reference of the harmonic field is built in compact mode, whose LLVM compile takes
        # seconds instead of minutes at that order (heyoka docs, "compact mode").
        compact = deg is not None and compact_sh
        t = time.perf_counter()
        ta = hy.taylor_adaptive(sys_, [0.0] * 6, tol=rtol, compact_mode=compact)
        t_build = time.perf_counter() - t
        ta_ref = hy.taylor_adaptive(sys_, [0.0] * 6, tol=1e-15, compact_mode=deg is not None)

        def run_hy(tay, _n=n):
            end = np.empty((_n, 3))
            for i in range(_n):
                tay.time = 0.0
                tay.state[:] = np.concatenate([r0[i], v0[i]])
                tay.propagate_until(t_end)
                end[i] = tay.state[:3]
            return end

        ref = run_hy(ta_ref)

        def run_ours(r, v, t1, _m=model):
            return propagate_batch(
                body, r, v, t1, gravity=_m, rtol=rtol, surface=False, threads=1,
                spin_accel=0.0, escape_radius=1e6,
            )  # fmt: skip

        run_ours(r0[:2], v0[:2], 60.0)  # JIT compile / cache load, not counted
        # Interleaved repeats, best of each: both see the same contention on a shared machine.
        t_hy = t_ours = np.inf
        for _ in range(repeats):
            t = time.perf_counter()
            end_hy = run_hy(ta)
            t_hy = min(t_hy, time.perf_counter() - t)
            t = time.perf_counter()
            res = run_ours(r0, v0, t_end)
            t_ours = min(t_ours, time.perf_counter() - t)
        assert np.all(res.t_end == t_end), "a coast ended early"
        e_ours = float(np.linalg.norm(res.r_end_N - ref, axis=1).max())
        e_hy = float(np.linalg.norm(end_hy - ref, axis=1).max())
        print(f"  {name} (heyoka build {t_build:.1f} s, compact mode {compact}, not counted)")
        for label, tt, ee in (
            ("    heyoka taylor_adaptive, 1 thread", t_hy, e_hy),
            ("    ejecta propagate_batch, 1 thread", t_ours, e_ours),
        ):
            print(f"{label:44s}{tt:10.3f}{1e3 * tt / n:19.3f}{ee:13.2e}")
        faster = "heyoka" if t_hy < t_ours else "ejecta"
        ratio = max(t_hy, t_ours) / min(t_hy, t_ours)
        print(f"    -> {faster} is {ratio:.1f}x faster per particle (errors vs heyoka tol 1e-15)")
        out[name] = {
            "n": n,
            "t_end_s": t_end,
            "heyoka_s": t_hy,
            "ejecta_1thread_s": t_ours,
            "heyoka_over_ejecta_speed": t_ours / t_hy,
            "heyoka_err_max_m": e_hy,
            "ejecta_err_max_m": e_ours,
            "heyoka_build_s": t_build,
        }
    return out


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
    gf = [surface_gap(body, p, with_facet=True) for p in e_b]
    gap = np.array([g for g, _ in gf])
    # The facet under SciPy's position at our impact time against our impact facet.
    same_facet = np.array([f for _, f in gf]) == res2.impact_facet[hit]
    # Tolerance-scaled check: a reference at rtol / REF_TIGHTEN (SciPy, same kernel) to our
    # impact times; our impact point's distance from it against SciPy's own distance from it
    # at the benchmark tolerance. Both are DOP853 at the same rtol, so their global errors
    # (which grow with flight time) should be alike.
    ih = np.flatnonzero(hit)
    end_ref, t_ref, _ = scipy_run(
        f_kernel, r0[ih], v0[ih], res2.t_end[ih], args.rtol / REF_TIGHTEN, atol / REF_TIGHTEN
    )
    err_ours = np.linalg.norm(res2.r_end_N[ih] - end_ref, axis=1)
    err_scipy = np.linalg.norm(end_sp[ih] - end_ref, axis=1)
    allowed = np.maximum(IMPACT_FLOOR_M, ERR_FACTOR * err_scipy)
    worst = int(np.argmax(err_ours / allowed)) if ih.size else 0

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
    print(
        f"impact facets: SciPy's facet at our impact time equals ours for {int(same_facet.sum())}"
        f" of {int(hit.sum())} impacts"
    )
    if ih.size:
        iw = ih[int(np.argmax(np.abs(gap)))]
        print(
            f"largest gap: particle {iw}, flight {res2.t_end[iw] / 3600:.1f} h,"
            f" {int(res2.n_steps[iw])} steps"
        )
        print(
            f"reference (SciPy rtol {args.rtol / REF_TIGHTEN:g}, {t_ref:.1f} s) at our impact"
            f" times: ours median {np.median(err_ours):.2e} m, max {err_ours.max():.2e} m;"
            f" SciPy at rtol {args.rtol:g} median {np.median(err_scipy):.2e} m, max"
            f" {err_scipy.max():.2e} m"
        )
        print(
            f"  worst ours / allowed: particle {ih[worst]} (flight"
            f" {res2.t_end[ih[worst]] / 3600:.1f} h): ours {err_ours[worst]:.2e} m, SciPy"
            f" {err_scipy[worst]:.2e} m, allowed max({IMPACT_FLOOR_M:g} m,"
            f" {ERR_FACTOR:g} x SciPy's)"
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
        "impact_gap_max_m": float(np.max(np.abs(gap))) if gap.size else None,
        "impact_facets_same": int(same_facet.sum()),
        "impacts": int(hit.sum()),
        "impact_error_vs_reference_ours_max_m": float(err_ours.max()) if ih.size else None,
        "impact_error_vs_reference_scipy_max_m": float(err_scipy.max()) if ih.size else None,
        "impact_error_over_allowed_max": float((err_ours / allowed).max()) if ih.size else None,
    }
    out["coast_heyoka"] = heyoka_section(body, args.rtol, args.quick)
    out["load_before"], out["load_after"] = load_before, machine_load("after")
    tg = Targets("bench_propagation", quick=args.quick)
    tg.check(f"A: scipy + model API / ours ({nt} threads)", t_api / t_sub2, ">=", 20.0, "x")
    tg.check(f"B: scipy + kernel / ours ({nt} threads)", t_sp / t2, ">=", 5.0, "x")
    if gap.size:
        tg.check(
            f"impacts: ours vs reference / max({IMPACT_FLOOR_M:g} m, {ERR_FACTOR:g} x SciPy's)",
            float((err_ours / allowed).max()), "<=", 1.0, "",
        )  # fmt: skip
        tg.check("impact facets differing from SciPy's", int((~same_facet).sum()), "<=", 0, "")
    tg.report()
    out["targets"] = tg.as_dict()
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"wrote {path}")
    raise SystemExit(tg.exit_code())


if __name__ == "__main__":
    main()

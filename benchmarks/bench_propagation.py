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
tolerance; identical impact facets; and accuracy comparable to SciPy's at the same tolerance:

D. smooth field (the exact polyhedron, analytic outside the body): the longest impact flights
   integrated to 95 % of their flight time (still above the surface) by both at the benchmark
   rtol, against SciPy at rtol / 1000. Per particle our error is within a factor ERR_FACTOR of
   SciPy's (same step control: measured the same to 2 digits on every particle).
E. the fast field, at our impact times, against SciPy at rtol / 1000, for rtol x JITTER: the
   median, 90 % and 99 % points of our error distribution (impacts x jitters) within ERR_FACTOR
   of SciPy's. The fast field is C^1 (cubic B-splines, knots every 2.4-7 m near the body),
   which DOP853's error estimate cannot see, so on long flights each integrator's error is a
   draw from a heavy-tailed distribution that changes with the tolerance: a per-particle
   comparison at one rtol is a coin toss in the tail. Measured (issue 20, 103 impacts): with
   the grid to 1.45 R_B (5 jitters), SciPy's own error on the 44 h flight went from 1.7e-5 m
   to 2.1e-2 m under a 3 % change of rtol, and on the exact polyhedron (smooth) both errors
   were ~1e-6 m and equal to 2 digits on every particle; with the grid to 2.1 R_B (the
   default since; 3 jitters) the 50 / 90 / 99 % points are 1.9e-5 / 6.1e-4 / 4.8e-3 m (ours)
   and 1.8e-5 / 5.2e-4 / 8.3e-3 m (SciPy), max 2.6e-2 / 1.8e-2 m. The max and the worst
   per-particle ratio are printed, not targets. The step control is SciPy's (error norm,
   factors, exponent and, since issue 20, the initial step's exponent 1/8 of SciPy's
   ``select_initial_step`` for the error estimator's order 7: before, 1/9 gave a 31 % larger
   first step and different steps thereafter); the earlier reading "our DOP853 takes 0.6x
   SciPy's steps" compared our accepted steps with SciPy's nfev / 12, which counts rejected
   steps too (164 accepted steps against SciPy's 159 on the 44 h flight).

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

#: The references of checks D and E integrate at rtol / REF_TIGHTEN (and atol likewise).
REF_TIGHTEN = 1e3
#: Our error may be this factor times SciPy's (D: per particle; E: per quantile).
ERR_FACTOR = 2.0
#: E: both integrate at rtol times each of these (the error distribution, not one draw).
JITTER = (1.0, 0.97, 1.03)
#: E: the quantiles of the error distributions compared.
QUANTILES = (0.5, 0.9, 0.99)
#: D: this many of the longest impact flights, to this fraction of their flight time.
N_SMOOTH = 8
SMOOTH_FRACTION = 0.95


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


def smooth_field_check(body, r0, v0, t_imp, rtol, atol):
    """D: ours and SciPy (same kernel) on the exact polyhedron, smooth outside the body: the
    N_SMOOTH longest flights to SMOOTH_FRACTION of their (fast-field) impact time, each against
    SciPy at rtol / REF_TIGHTEN; ``max_factor`` is the largest per-particle error ratio either
    way (1 when both integrators are the same algorithm)."""
    k = min(N_SMOOTH, len(t_imp))
    if k == 0:
        return {"n": 0, "err_ours_m": [], "err_scipy_m": [], "max_factor": 1.0}
    sel = np.argsort(t_imp)[::-1][:k]
    t_end = SMOOTH_FRACTION * t_imp[sel]
    poly = body.gravity_model("polyhedron")
    kern, data, w = poly.kernel, poly.kernel_data, body.spin_rate

    def f(t, y):
        c, s = np.cos(w * t), np.sin(w * t)
        ab = np.empty(3)
        kern(np.array([c * y[0] + s * y[1], -s * y[0] + c * y[1], y[2]]), data, ab)
        return np.array([y[3], y[4], y[5], c * ab[0] - s * ab[1], s * ab[0] + c * ab[1], ab[2]])

    ours = propagate_batch(
        body, r0[sel], v0[sel], t_end, gravity=poly, rtol=rtol, atol=atol, surface=False,
        escape_radius=1e9,
    )  # fmt: skip
    sp = scipy_run(f, r0[sel], v0[sel], t_end, rtol, atol)[0]
    ref = scipy_run(f, r0[sel], v0[sel], t_end, rtol / REF_TIGHTEN, atol / REF_TIGHTEN)[0]
    e_o = np.linalg.norm(ours.r_end_N - ref, axis=1)
    e_s = np.linalg.norm(sp - ref, axis=1)
    return {
        "n": int(k),
        "t_end_s": t_end.tolist(),
        "err_ours_m": e_o.tolist(),
        "err_scipy_m": e_s.tolist(),
        "max_factor": float(np.exp(np.abs(np.log(e_o / e_s)).max())),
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
    gf = [surface_gap(body, p, with_facet=True) for p in e_b]
    gap = np.array([g for g, _ in gf])
    # The facet under SciPy's position at our impact time against our impact facet.
    same_facet = np.array([f for _, f in gf]) == res2.impact_facet[hit]
    # E: error distributions on the fast field at our impact times, rtol x JITTER, against a
    # reference at rtol / REF_TIGHTEN (SciPy, same kernel); ours without surface events to the
    # same times for the jittered tolerances (at JITTER[0] = 1 the impact run itself).
    ih = np.flatnonzero(hit)
    end_ref, t_ref, _ = scipy_run(
        f_kernel, r0[ih], v0[ih], res2.t_end[ih], args.rtol / REF_TIGHTEN, atol / REF_TIGHTEN
    )
    err_ours = np.empty((len(JITTER), ih.size))
    err_scipy = np.empty((len(JITTER), ih.size))
    for j, k in enumerate(JITTER):
        if k == 1.0:
            e_o, e_s = res2.r_end_N[ih], end_sp[ih]
        else:
            e_o = propagate_batch(
                body, r0[ih], v0[ih], res2.t_end[ih], gravity=model, rtol=k * args.rtol,
                atol=k * atol, surface=False, escape_radius=1e9,
            ).r_end_N  # fmt: skip
            e_s = scipy_run(f_kernel, r0[ih], v0[ih], res2.t_end[ih], k * args.rtol, k * atol)[0]
        err_ours[j] = np.linalg.norm(e_o - end_ref, axis=1)
        err_scipy[j] = np.linalg.norm(e_s - end_ref, axis=1)
    q_ours = np.quantile(err_ours, QUANTILES) if ih.size else np.zeros(len(QUANTILES))
    q_scipy = np.quantile(err_scipy, QUANTILES) if ih.size else np.ones(len(QUANTILES))
    worst = int(np.argmax(err_ours[0] / err_scipy[0])) if ih.size else 0
    smooth = smooth_field_check(body, r0[ih], v0[ih], res2.t_end[ih], args.rtol, atol)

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
            f"E) fast field, reference SciPy rtol {args.rtol / REF_TIGHTEN:g} ({t_ref:.1f} s), at"
            f" our impact times, rtol x {JITTER}: error quantiles {QUANTILES}"
        )
        print(
            "     ours "
            + " ".join(f"{x:.2e}" for x in q_ours)
            + f" m, max {err_ours.max():.2e} m; SciPy "
            + " ".join(f"{x:.2e}" for x in q_scipy)
            + f" m, max {err_scipy.max():.2e} m"
        )
        print(
            f"     largest ours / SciPy at rtol {args.rtol:g} (not a target): particle"
            f" {ih[worst]} (flight {res2.t_end[ih[worst]] / 3600:.1f} h): ours"
            f" {err_ours[0, worst]:.2e} m, SciPy {err_scipy[0, worst]:.2e} m"
        )
    print(
        f"D) smooth field (exact polyhedron), {smooth['n']} longest impact flights to"
        f" {SMOOTH_FRACTION:g} of their time: errors vs SciPy rtol / {REF_TIGHTEN:g}: ours "
        + " ".join(f"{x:.1e}" for x in smooth["err_ours_m"])
        + " m; SciPy "
        + " ".join(f"{x:.1e}" for x in smooth["err_scipy_m"])
        + f" m; max |log ratio| -> factor {smooth['max_factor']:.3f}"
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
        "impact_error_jitter": list(JITTER),
        "impact_error_quantiles": list(QUANTILES),
        "impact_error_ours_quantiles_m": q_ours.tolist(),
        "impact_error_scipy_quantiles_m": q_scipy.tolist(),
        "impact_error_ours_max_m": float(err_ours.max()) if ih.size else None,
        "impact_error_scipy_max_m": float(err_scipy.max()) if ih.size else None,
        "smooth_field": smooth,
    }
    out["coast_heyoka"] = heyoka_section(body, args.rtol, args.quick)
    out["load_before"], out["load_after"] = load_before, machine_load("after")
    tg = Targets("bench_propagation", quick=args.quick)
    tg.check(f"A: scipy + model API / ours ({nt} threads)", t_api / t_sub2, ">=", 20.0, "x")
    tg.check(f"B: scipy + kernel / ours ({nt} threads)", t_sp / t2, ">=", 5.0, "x")
    if gap.size:
        for qq, xo, xs in zip(QUANTILES, q_ours, q_scipy, strict=True):
            tg.check(
                f"E: fast field, impact error {100 * qq:g} % point, ours / SciPy's",
                float(xo / xs), "<=", ERR_FACTOR, "x",
            )  # fmt: skip
        tg.check("impact facets differing from SciPy's", int((~same_facet).sum()), "<=", 0, "")
    if smooth["n"]:
        tg.check(
            "D: smooth field, per-particle error ratio (ours vs SciPy, either way)",
            smooth["max_factor"], "<=", ERR_FACTOR, "x",
        )  # fmt: skip
    tg.report()
    out["targets"] = tg.as_dict()
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    print(f"wrote {path}")
    raise SystemExit(tg.exit_code())


if __name__ == "__main__":
    main()

"""Gravity benchmarks, side by side with the anchors in one process (ratios printed).

1. Exact polyhedron on the 12,288-facet OSIRIS-REx v20 Bennu shape: ejecta (numba, 1 and 2
   threads) vs Basilisk's PolyhedralGravityModel (bsk, one core, called per point from Python as
   its users do) and ESA polyhedral-gravity 3.3.1 (GravityEvaluable, serial and parallel), on the
   same points; agreement as max relative difference of the accelerations.
2. The "fast" model: precomputation time (or cache hit), throughput on points from the surface to
   10 Brillouin radii (batch API on 2 threads, and per-call kernel cost from a jitted loop on one
   thread, as an integrator sees it) and its max relative error against the exact polyhedron.

Targets (printed beside each figure; exit status 1 when one is missed, 2 when an anchor or the
v20 shape is missing -- no silent fallback): fast model >= 1e6 accelerations/s on 2 threads in
every altitude band (0 m, 0-10 m, 10-50 m, 1.3-1.5 R_B, the grid/harmonics blend shell
r_in-r_out (2.0-2.1 R_B by default since issue 20; it was 1.35-1.45 R_B, inside the 1.3-1.5 band),
1.5-10 R_B; the slowest band is the target figure) and max relative error <= 1e-3 against the exact
polyhedron at every altitude from 0 m to 10 R_B (issue 20); the exact polyhedron agrees with
Basilisk and with ESA polyhedral-gravity to 1e-9.

Run:  .venv/bin/python benchmarks/bench_gravity.py [--quick] [--default-shape]
(``--default-shape``: the built-in synthetic shape, on request only.) Writes
results/bench/gravity.json. Timings on a shared machine are contended: compare ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit, set_num_threads

from _common import Targets, machine_load, require_anchor

REPO = Path(__file__).resolve().parents[1]
V20 = (
    Path(os.environ.get("EJECTA_SHARED_DATA", REPO.parent / "shared" / "data" / "bennu"))
    / "g_12580mm_spc_obj_0000n00000_v020_noComments.obj"
)


CPU_RATES = {}


def _rate(fn, n_items, repeat=3, key=None):
    """Best wall-clock rate [items/s]; also stores items per CPU-second (all threads) in
    CPU_RATES[key], a contention-insensitive figure on a shared machine."""
    best = np.inf
    best_cpu = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        c = time.process_time()
        fn()
        best = min(best, time.perf_counter() - t)
        best_cpu = min(best_cpu, time.process_time() - c)
    if key is not None:
        CPU_RATES[key] = n_items / best_cpu
    return n_items / best


def _points(rng, n, r_lo, r_hi):
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    return u * rng.uniform(r_lo, r_hi, n)[:, None]


def _surface_offsets(body, rng, n, alt):
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, n)))
    lon = rng.uniform(-180, 180, n)
    r, _, nrm = body.surface_point(lat, lon)
    return r + alt * nrm


@njit(cache=True)
def _kernel_loop(kernel, data, pts, out):
    for i in range(pts.shape[0]):
        kernel(pts[i], data, out[i])


def bench_polyhedron(body, n_pts, rng):
    poly = body.gravity_model("polyhedron")
    rb = body.shape.max_radius
    pts = np.vstack(
        [
            _points(rng, n_pts // 2, 1.05 * rb, 3 * rb),
            _surface_offsets(body, rng, n_pts - n_pts // 2, 5.0),
        ]
    )
    poly.acceleration(pts[:4])
    out = {"n_points": len(pts), "n_facets": body.shape.n_faces}
    set_num_threads(1)
    out["ejecta_1thread_per_s"] = _rate(lambda: poly.acceleration(pts), len(pts), key="ejecta")
    set_num_threads(2)
    out["ejecta_2threads_per_s"] = _rate(lambda: poly.acceleration(pts), len(pts))
    a_ref = poly.acceleration(pts)
    gravityEffector = require_anchor("Basilisk.simulation.gravityEffector", "bsk")

    m = gravityEffector.PolyhedralGravityModel()
    m.muBody = body.mu
    m.xyzVertex = body.shape.vertices.tolist()
    m.orderFacet = (body.shape.faces + 1).tolist()
    m.initializeParameters()
    plist = [list(p) for p in pts]
    m.computeField(plist[0])
    res = {}

    def run_bsk():
        res["a"] = np.array([np.asarray(m.computeField(p)).ravel() for p in plist])

    out["basilisk_per_s"] = _rate(run_bsk, len(pts), repeat=2, key="basilisk")
    # Interleave one more round of ours so both sides see similar contention.
    set_num_threads(1)
    out["ejecta_1thread_per_s"] = max(
        out["ejecta_1thread_per_s"], _rate(lambda: poly.acceleration(pts), len(pts), key="e2")
    )
    CPU_RATES["ejecta"] = max(CPU_RATES["ejecta"], CPU_RATES.pop("e2"))
    set_num_threads(2)
    out["basilisk_max_rel_diff"] = float(
        np.max(np.linalg.norm(res["a"] - a_ref, axis=1) / np.linalg.norm(a_ref, axis=1))
    )
    pg = require_anchor("polyhedral_gravity", "polyhedral-gravity")

    # Its mesh-integrity check misfires with metre coordinates: build it in km.
    poly_esa = pg.Polyhedron(
        (body.shape.vertices / 1e3, body.shape.faces),
        body.density * 1e9,
        pg.NormalOrientation.OUTWARDS,
        pg.PolyhedronIntegrity.VERIFY,
        pg.MetricUnit.KILOMETER,
    )
    ev = pg.GravityEvaluable(poly_esa)
    pk = pts / 1e3
    res = {}

    def run_esa(par):
        r = ev(pk, parallel=par)
        res["a"] = np.array([x[1] for x in r])

    out["esa_1thread_per_s"] = _rate(lambda: run_esa(False), len(pts), repeat=1, key="esa")
    out["esa_parallel_per_s"] = _rate(lambda: run_esa(True), len(pts), repeat=1)
    a = res["a"]
    # ESA returns -grad(potential) in its own sign/unit convention: fit the scale once.
    scale = float(np.median(np.einsum("ij,ij->i", a_ref, a) / np.einsum("ij,ij->i", a, a)))
    out["esa_scale_to_si"] = scale
    out["esa_max_rel_diff"] = float(
        np.max(np.linalg.norm(scale * a - a_ref, axis=1) / np.linalg.norm(a_ref, axis=1))
    )
    return out


def bench_fast(body, n_pts, n_err, rng):
    t = time.perf_counter()
    fast = body.gravity_model("fast")
    build = time.perf_counter() - t
    rb = body.shape.max_radius
    out = {
        "spacing_m": fast.spacing,
        "exact_below_m": fast.options.get("exact_below", float("nan")),
        "options": {k: v for k, v in fast.options.items() if not isinstance(v, np.ndarray)},
        "from_cache": fast.from_cache,
        "precompute_s": fast.precompute_seconds,
        "precompute_cpu_s": fast.precompute_cpu_seconds,
        "load_or_build_s": build,
        "cache_path": str(fast.cache_path),
    }
    # Throughput: points with r uniform from the surface region to 10 Brillouin radii.
    pts = _points(rng, n_pts, body.shape.min_radius, 10 * rb)
    pts = pts[~body.is_inside(pts)] if n_pts <= 200_000 else pts
    fast.acceleration(pts[:4])
    set_num_threads(2)
    out["batch_2threads_per_s"] = _rate(lambda: fast.acceleration(pts), len(pts))
    set_num_threads(1)
    out["batch_1thread_per_s"] = _rate(lambda: fast.acceleration(pts), len(pts), key="fast")
    set_num_threads(2)
    buf = np.empty_like(pts)
    _kernel_loop(fast.kernel, fast.kernel_data, pts[:4], buf[:4])
    out["kernel_loop_1thread_per_s"] = _rate(
        lambda: _kernel_loop(fast.kernel, fast.kernel_data, pts, buf), len(pts)
    )
    # The target holds "at any altitude": the same batch rate per altitude band.
    nb = max(20_000, n_pts // 5)
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, nb)))
    sp, _, nrm = body.surface_point(lat, rng.uniform(-180, 180, nb))
    bands = {
        "0 m": sp,
        "0-10 m": sp + rng.uniform(0.0, 10.0, nb)[:, None] * nrm,
        "10-50 m": sp + rng.uniform(10.0, 50.0, nb)[:, None] * nrm,
        "1.3-1.5 R_B": _points(rng, nb, 1.3 * rb, 1.5 * rb),
        "1.5-10 R_B": _points(rng, nb, 1.5 * rb, 10 * rb),
    }
    # The blend shell itself (grid + series both evaluated there), wherever the options put it.
    r_in, r_out = fast.options["r_in"], fast.options["r_out"]
    bands[f"blend {r_in:g}-{r_out:g} R_B"] = _points(rng, nb, r_in * rb, r_out * rb)
    out["bands_2threads_per_s"] = {}
    out["bands_per_cpu_s"] = {}
    for name, q in bands.items():
        q = np.ascontiguousarray(q)
        out["bands_2threads_per_s"][name] = _rate(lambda q=q: fast.acceleration(q), len(q), key="b")
        out["bands_per_cpu_s"][name] = CPU_RATES.pop("b")
    # Error against the exact polyhedron: altitudes above the surface and radial shells.
    poly = body.gravity_model("polyhedron")
    errs = {}
    for alt in (0.0, 0.5, 1.0, 2.0, 4.0, 6.0, 10.0, 20.0, 50.0):
        p = _surface_offsets(body, rng, n_err, alt)
        p = p[~body.is_inside(p)]
        errs[f"alt_{alt:g}m"] = fast.error_stats(p, poly)["max"]
    mid = 0.5 * (r_in + r_out)  # the blend's largest error: (U_h - U_g) s'(r) peaks there
    for f in sorted({1.1, 1.3, 1.4, 1.5, 2.0, mid, 5.0, 10.0}):
        errs[f"r_{f:g}RB"] = fast.error_stats(_points(rng, n_err, f * rb, f * rb), poly)["max"]
    out["max_rel_error"] = errs
    out["max_rel_error_overall"] = max(errs.values())
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer points (a short run)")
    ap.add_argument(
        "--default-shape", action="store_true", help="use the synthetic default shape (no v20)"
    )
    args = ap.parse_args(argv)
    sys.path.insert(0, str(REPO / "src"))
    from ejecta.body import Body

    # Anchors first: a missing one stops the benchmark before any timing (exit 2).
    require_anchor("Basilisk.simulation.gravityEffector", "bsk")
    require_anchor("polyhedral_gravity", "polyhedral-gravity")
    rng = np.random.default_rng(2024)
    if args.default_shape:
        body, shape_name = Body.default("bennu"), "synthetic default (--default-shape)"
    elif not V20.is_file():
        print(
            f"v20 shape not found at {V20} (set EJECTA_SHARED_DATA); the benchmark is defined on"
            " v20 -- pass --default-shape to run it on the built-in shape instead",
            file=sys.stderr,
        )
        return 2
    else:
        body, shape_name = Body.from_obj(V20, units="km", density=1190.0), "v20 (12,288 facets)"
    n_poly = 300 if args.quick else 2000
    res = {"shape": shape_name, "machine": platform.platform(), "cpus": os.cpu_count()}
    res["load_before"] = machine_load("before")
    res["polyhedron"] = bench_polyhedron(body, n_poly, rng)
    print("polyhedron done:", json.dumps(res["polyhedron"]), flush=True)
    res["fast"] = bench_fast(
        body, 100_000 if args.quick else 1_000_000, 200 if args.quick else 1000, rng
    )

    res["per_cpu_second"] = dict(CPU_RATES)
    p = res["polyhedron"]
    print(f"\nExact polyhedron, {shape_name}, {p['n_points']} points")
    print(
        f"  {'model':34s} {'eval/s':>12s} {'ratio ours(1 thr)/it':>22s}"
        f" {'ratio ours(2 thr)/it':>22s}"
    )
    print(f"  {'ejecta 1 thread':34s} {p['ejecta_1thread_per_s']:12.0f}")
    print(f"  {'ejecta 2 threads':34s} {p['ejecta_2threads_per_s']:12.0f}")
    for key, label in (
        ("basilisk_per_s", "Basilisk PolyhedralGravityModel"),
        ("esa_1thread_per_s", "ESA polyhedral-gravity serial"),
        ("esa_parallel_per_s", "ESA polyhedral-gravity parallel"),
    ):
        if key in p:
            print(
                f"  {label:34s} {p[key]:12.0f} {p['ejecta_1thread_per_s'] / p[key]:22.2f}"
                f" {p['ejecta_2threads_per_s'] / p[key]:22.2f}"
            )
    c = CPU_RATES
    if "basilisk" in c:
        print(
            f"  per CPU-second (single thread): ejecta {c['ejecta']:.0f}, Basilisk"
            f" {c['basilisk']:.0f}, ratio {c['ejecta'] / c['basilisk']:.2f}"
        )
    for key, label in (("basilisk_max_rel_diff", "Basilisk"), ("esa_max_rel_diff", "ESA")):
        if key in p:
            print(f"  max relative difference vs {label}: {p[key]:.2e}")
    f = res["fast"]
    print(f"\nFast model (h = {f['spacing_m']:.2f} m, exact below {f['exact_below_m']:.2f} m)")
    print(
        f"  precompute {f['precompute_s']:.1f} s wall, {f['precompute_cpu_s']:.1f} s CPU"
        f" ({'cache hit' if f['from_cache'] else 'built now'}),"
        f" load/build {f['load_or_build_s']:.1f} s"
    )
    print(f"  batch, 2 threads : {f['batch_2threads_per_s']:12.0f} acc/s (r uniform to 10 R_B)")
    for k, v in f["bands_2threads_per_s"].items():
        print(
            f"    band {k:12s}: {v:12.0f} acc/s on 2 threads, {f['bands_per_cpu_s'][k]:12.0f}"
            " per CPU-second (target >= 1e6 on 2 threads in every band)"
        )
    print(f"  batch, 1 thread  : {f['batch_1thread_per_s']:12.0f} acc/s")
    print(f"  per CPU-second, 1 thread: {c['fast']:12.0f} acc/s (x2 for 2 free cores)")
    print(f"  jitted kernel loop, 1 thread: {f['kernel_loop_1thread_per_s']:12.0f} acc/s")
    print(
        "  vs exact polyhedron: speed-up"
        f" {f['batch_2threads_per_s'] / p['ejecta_2threads_per_s']:.0f}x"
    )
    print("  max relative error vs exact polyhedron (target <= 1e-3):")
    for k, v in f["max_rel_error"].items():
        print(f"    {k:10s} {v:.2e}")
    res["load_after"] = machine_load("after")
    tg = Targets("bench_gravity", quick=args.quick)
    slow = min(f["bands_2threads_per_s"], key=f["bands_2threads_per_s"].get)
    tg.check(
        f"fast: batch accelerations/s, 2 threads, slowest band ({slow})",
        f["bands_2threads_per_s"][slow], ">=", 1e6, "/s",
    )  # fmt: skip
    for k, v in f["max_rel_error"].items():
        tg.check(f"fast: max rel. error vs exact polyhedron, {k}", v, "<=", 1e-3)
    tg.check("polyhedron: max rel. diff vs Basilisk", p["basilisk_max_rel_diff"], "<=", 1e-9)
    tg.check(
        "polyhedron: max rel. diff vs ESA polyhedral-gravity", p["esa_max_rel_diff"], "<=", 1e-9
    )
    tg.report()
    res["targets"] = tg.as_dict()
    out = REPO / "results" / "bench"
    out.mkdir(parents=True, exist_ok=True)
    (out / "gravity.json").write_text(json.dumps(res, indent=2, default=str))
    print(f"\nwrote {out / 'gravity.json'}")
    return tg.exit_code()


if __name__ == "__main__":
    raise SystemExit(main())

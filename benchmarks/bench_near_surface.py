"""Near-surface gravity benchmark: the default fast field side by side with the exact
polyhedron and the two former fast settings, on the same points (issue 20).

Fields compared (all on the same shape):

- ``new``: ``body.gravity_model("fast")``, the B-spline grid of the smooth remainder plus the
  windowed closed-form terms of the nearby facets (:mod:`ejecta.core.near_surface`);
- ``old-grid``: the former grid-everywhere setting (``near_field=False, exact_below=0``, what
  populations and the mission used);
- ``old-shell``: the former default, exact polyhedron below 1.25 h (``near_field=False``);
- ``exact``: the polyhedron itself (Werner & Scheeres 1997), the reference.

Printed per altitude band: the max and median relative acceleration error of each field against
the exact one, and the throughput [accelerations/s] of each (batch API, NUMBA threads as set by
``--threads``; also per CPU-second), with the ratio new / exact and new / old-grid.

Targets (issue 20): max error <= 1e-3 at every altitude from 0 m to 10 R_B, and >= 1e6
accelerations/s on 2 threads at any altitude. Exit status 1 when a target is missed.

Run:  .venv/bin/python benchmarks/bench_near_surface.py [--shape builtin|v20] [--threads 2]
      [--quick]
Writes results/bench/near_surface_<shape>.json. Timings on a shared machine are contended.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from numba import njit

from ejecta.core import field_grid as fg
from ejecta.core import near_surface as ns

REPO = Path(__file__).resolve().parents[1]
V20 = (
    Path(os.environ.get("EJECTA_SHARED_DATA", REPO.parent / "shared" / "data" / "bennu"))
    / "g_12580mm_spc_obj_0000n00000_v020_noComments.obj"
)
ALTITUDES = (0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
ERROR_TARGET = 1e-3
RATE_TARGET = 1e6


def _surface_offsets(body, rng, n, alt):
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, n)))
    lon = rng.uniform(-180, 180, n)
    r, _, nrm = body.surface_point(lat, lon)
    return r + alt * nrm


def _rate(model, p, repeat=3):
    model.acceleration(p[:8])  # compile / warm
    best = np.inf
    best_cpu = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        c = time.process_time()
        model.acceleration(p)
        best = min(best, time.perf_counter() - t)
        best_cpu = min(best_cpu, time.process_time() - c)
    return len(p) / best, len(p) / max(best_cpu, 1e-9)


@njit(cache=True)
def _profile_loop(data, p, out, part):
    """One thread, per point: part 0 the whole kernel, 1 the B-spline only, 2 the near-surface
    correction only; returns (listed, in-window, in-plateau) facet counts summed over p."""
    lo, inv_h, ns_ptr, st, fac, rec = data[1], data[2], data[23], data[24], data[25], data[26]
    listed = 0
    inwin = 0
    plat = 0
    for i in range(p.shape[0]):
        r = p[i]
        if part == 0:
            fg.accel_into(r, data, out[i])
            continue
        if part == 1:
            fg._spline_eval(r, data[0], lo, inv_h, out[i])
            continue
        ix = int(np.floor((r[0] - lo[0]) * inv_h))
        iy = int(np.floor((r[1] - lo[1]) * inv_h))
        iz = int(np.floor((r[2] - lo[2]) * inv_h))
        c = ns_ptr[ix, iy, iz]
        if c < 0:
            continue
        if part == 2:
            ns.correction_at(r, c, data[16], st, fac, rec, data[27], out[i])
            continue
        for q in range(st[c], st[c + 1]):
            f = rec[fac[q]]
            s2 = (r[0] - f[0]) ** 2 + (r[1] - f[1]) ** 2 + (r[2] - f[2]) ** 2
            listed += 1
            inwin += s2 < f[4]
            plat += s2 <= f[3]
    return listed, inwin, plat


def profile(model, bands: dict) -> dict:
    """Where a near-surface evaluation spends its time (one thread, CPU time per point)."""
    out = {}
    d = model.kernel_data
    print("\nprofile, 1 thread, CPU us per evaluation: whole kernel = B-spline + correction "
          "(facets listed in the cell / inside their window / on its plateau)")  # fmt: skip
    for band, p in bands.items():
        p = np.ascontiguousarray(p)
        buf = np.zeros_like(p)
        row = {}
        for part, name in ((0, "kernel"), (1, "spline"), (2, "correction")):
            _profile_loop(d, p[:4], buf[:4], part)
            best = np.inf
            for _ in range(3):
                c = time.process_time()
                _profile_loop(d, p, buf, part)
                best = min(best, time.process_time() - c)
            row[name] = 1e6 * best / len(p)
        cnt = _profile_loop(d, p, buf, 3)
        names = ("listed", "in_window", "plateau")
        row.update({k: v / len(p) for k, v in zip(names, cnt, strict=True)})
        out[band] = row
        print(
            f"{band:>10} kernel {row['kernel']:.2f} = spline {row['spline']:.2f} + correction"
            f" {row['correction']:.2f}; facets {row['listed']:.1f} / {row['in_window']:.1f} /"
            f" {row['plateau']:.1f}"
            + (
                f"; {1e3 * row['correction'] / row['in_window']:.0f} ns per facet in window"
                if row["in_window"] > 0.5
                else ""
            )
        )
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--shape", choices=("builtin", "v20"), default="builtin")
    ap.add_argument("--threads", type=int, default=2, help="numba threads for the timings")
    ap.add_argument("--quick", action="store_true", help="fewer points")
    ap.add_argument("--no-old", action="store_true", help="skip the two former fast settings")
    args = ap.parse_args(argv)
    from numba import set_num_threads

    from ejecta.body import Body
    from ejecta.gravity import FastGravity

    set_num_threads(args.threads)
    if args.shape == "v20":
        if not V20.is_file():
            print(f"v20 shape not found at {V20}", file=sys.stderr)
            return 2
        body = Body.from_obj(V20, units="km")
    else:
        body = Body.default("bennu")
    shape = body.shape
    print(f"shape: {args.shape} ({len(shape.faces)} facets), threads: {args.threads}")
    models = {}
    t = time.perf_counter()
    models["new"] = body.gravity_model("fast")
    new = models["new"]
    print(
        f"new: {'cache hit' if new.from_cache else 'built'} in {time.perf_counter() - t:.1f} s"
        f" (build: {new.precompute_seconds:.1f} s wall, {new.precompute_cpu_seconds:.1f} s CPU);"
        f" h = {new.spacing:.2f} m, options {new.options.get('near_field')}"
    )
    if not args.no_old:
        for name, opts in (
            ("old-grid", {"near_field": False, "exact_below": 0.0}),
            ("old-shell", {"near_field": False}),
        ):
            # The former fields also had the former grid extent (to 1.45 R_B; 2.1 since).
            opts = {**opts, "r_in": 1.35, "r_out": 1.45}
            t = time.perf_counter()
            models[name] = FastGravity(shape, **opts)
            m = models[name]
            print(
                f"{name}: {'cache hit' if m.from_cache else 'built'} in"
                f" {time.perf_counter() - t:.1f} s"
            )
    poly = body.gravity_model("polyhedron")
    rng = np.random.default_rng(20)
    n_err = 150 if args.quick else 500
    n_rate = 20_000 if args.quick else 100_000
    bands = {f"{a:g} m": _surface_offsets(body, rng, n_err, a) for a in ALTITUDES}
    u = rng.normal(size=(n_err * 2, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    bands["1-10 R_B"] = u * rng.uniform(1.0, 10.0, len(u))[:, None] * shape.max_radius
    ok = True
    errors: dict[str, dict[str, float]] = {}
    print(f"\nmax (median) relative acceleration error vs exact polyhedron, {n_err} points/band")
    print(f"{'band':>10} " + " ".join(f"{k:>22}" for k in models))
    for band, p in bands.items():
        a0 = poly.acceleration(p)
        row = []
        for k, m in models.items():
            rel = np.linalg.norm(m.acceleration(p) - a0, axis=1) / np.linalg.norm(a0, axis=1)
            errors.setdefault(k, {})[band] = float(rel.max())
            row.append(f"{rel.max():.2e} ({np.median(rel):.1e})")
        if errors["new"][band] > ERROR_TARGET:
            ok = False
        print(f"{band:>10} " + " ".join(f"{c:>22}" for c in row))
    print("\nthroughput [accelerations/s] (per CPU-second in brackets)")
    rates: dict[str, dict[str, float]] = {}
    rate_bands = {
        "0 m": _surface_offsets(body, rng, n_rate, 0.0),
        "10-50 m": _surface_offsets(body, rng, n_rate, 30.0),
        "1-10 R_B": bands["1-10 R_B"][np.resize(np.arange(len(bands["1-10 R_B"])), n_rate)],
    }
    # 0-10 m: altitudes uniform in [0, 10] m.
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, n_rate)))
    r, _, nrm = body.surface_point(lat, rng.uniform(-180, 180, n_rate))
    rate_bands["0-10 m"] = r + rng.uniform(0.0, 10.0, n_rate)[:, None] * nrm
    n_exact = max(200, n_rate // (50 if len(shape.faces) > 4000 else 10))
    for band, p in rate_bands.items():
        row = {}
        for k, m in [*models.items(), ("exact", poly)]:
            q = p[:n_exact] if k in ("exact", "old-shell") else p
            row[k] = _rate(m, q, repeat=2 if k == "exact" else 3)
        rates[band] = {k: v[0] for k, v in row.items()}
        cells = " ".join(f"{k}: {v[0]:.3g} [{v[1]:.3g}]" for k, v in row.items())
        ratio = row["new"][0] / row["exact"][0]
        extra = (
            f", new/old-grid {row['new'][0] / row['old-grid'][0]:.2f}" if "old-grid" in row else ""
        )
        print(f"{band:>10} {cells}  | new/exact {ratio:.0f}x{extra}")
        if row["new"][0] < RATE_TARGET:
            ok = False
    set_num_threads(1)
    # Near-surface bands only (the B-spline part alone is meaningless beyond the grid).
    near = {k: v for k, v in rate_bands.items() if k != "1-10 R_B"}
    prof = profile(new, {k: v[: max(2000, n_rate // 5)] for k, v in near.items()})
    set_num_threads(args.threads)
    worst = max(errors["new"].values())
    slowest = min(r["new"] for r in rates.values())
    print(
        f"\nnew field: worst error {worst:.2e} (target {ERROR_TARGET:g}),"
        f" slowest band {slowest:.3g} acc/s on {args.threads} threads (target {RATE_TARGET:g})"
    )
    out = REPO / "results" / "bench" / f"near_surface_{args.shape}.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "shape": args.shape,
                "threads": args.threads,
                "errors": errors,
                "rates": rates,
                "profile_1thread_us": prof,
                "build_seconds": new.precompute_seconds,
                "build_cpu_seconds": new.precompute_cpu_seconds,
                "targets_met": ok,
            },
            indent=1,
        )
    )
    print(f"wrote {out}; targets {'met' if ok else 'MISSED'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

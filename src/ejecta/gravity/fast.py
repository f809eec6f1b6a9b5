"""Fast field model for Monte Carlo: a precomputed cubic B-spline potential grid near the body,
blended into spherical harmonics further out. Cached on disk.

Construction (see :mod:`ejecta.core.field_grid` for the evaluation):

1. A cubic grid of spacing ``h`` covers the sphere ``r <= r_out`` plus a stencil margin.
2. Node values of the potential: the exact polyhedron (Werner & Scheeres 1997) at nodes outside
   the body with ``r < poly_radius``; the spherical-harmonic series (degree ``node_degree``) at
   nodes beyond it (all outside the Brillouin sphere, where the series converges).
3. Nodes *inside* the body within ``band`` of the surface hold the analytic continuation of the
   exterior potential rather than the interior one: crossing facet k inward only changes the
   branch of its solid angle w_k by 4 pi, so the exterior formula continued through facet k is
   ``U_in + 2 pi G rho d_k^2`` (d_k the distance to facet k's plane); the grid uses
   ``U_in + 2 pi G rho d^2`` with d the distance to the surface (the nearest facet), which is
   continuous. This removes the kink of the field at the surface (its Laplacian jumps from 0 to
   -4 pi G rho there) that would otherwise spoil the interpolation just outside. For a sphere it
   matches the true continuation GM/r to second order in depth.
4. Cubic B-spline prefilter (scipy.ndimage.spline_filter) gives the coefficients.

Inside the body the model returns the smooth continuation of the *exterior* field, not the
interior field: check :meth:`ejecta.body.Body.is_inside` (or use impact detection) and use the
"polyhedron" model if the interior field is wanted.

5. Within ``exact_below`` of the surface (default 1.25 h) the exact polyhedron is evaluated,
   handed over smoothly to the grid (see :mod:`ejecta.core.field_grid`).

Measured error against the exact polyhedron (max relative acceleration error, default options,
benchmarks/bench_gravity.py; v20 shape, h = 7.16 m): 0 below 4.5 m altitude (exact), <= 4.4e-4
at 10 m, 8e-5 at 20 m, <= 1.5e-4 in the grid/harmonics blend (1.35-1.45 R_B), <= 1e-5 from
1.45 to 10 R_B. With ``exact_below=0`` (grid everywhere) the error is 4.2e-3 at the surface
(median 8e-4), 1.6e-3 at 4 m and below 1e-3 above ~8 m, and a point near the surface costs
0.5-0.7 us instead of the exact sum's 140 us (built-in shape, 2,048 facets) or 800 us (v20,
12,288 facets; one thread): population runs, whose particles spend much of their flight near
the surface, use it (``ejecta.environment.DynamicsConfig.fast_exact_below_m``). Tests:
tests/gravity/test_gravity_fast.py; figures: :mod:`ejecta.plotting.gravity`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ejecta.constants import G
from ejecta.core import field_grid as _k
from ejecta.core import harmonics as _h
from ejecta.gravity.base import GravityModel, as_points, register_gravity_model
from ejecta.gravity.polyhedron import polyhedron_kernel_data
from ejecta.kernel_binding import cache_lock, cache_root
from ejecta.shape import Shape

#: Bump when the precomputation changes, so stale caches are ignored.
CACHE_VERSION = 1

#: Near-surface cells list the facets within this many grid spacings (the largest exact_below).
EXACT_REACH = 2.0


def cache_dir() -> Path:
    """Directory of precomputed fields: ``$EJECTA_CACHE_DIR`` or ``~/.cache/ejecta``."""
    return cache_root()


def cache_key(shape: Shape, density: float, options: dict[str, Any]) -> str:
    """Hash of the mesh, density [kg/m^3], grid options and :data:`CACHE_VERSION`.

    ``tol`` and ``exact_below`` only affect evaluation and are left out.
    """
    opts = {k: v for k, v in options.items() if k not in ("tol", "exact_below")}
    payload = {"mesh": shape.mesh_hash(), "density": float(density), "v": CACHE_VERSION, **opts}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:24]


class FastGravity(GravityModel):
    """Precomputed gravity for Monte Carlo near a small body (grid + harmonics).

    Parameters
    ----------
    shape : Shape
        Constant-density shape (body-fixed, centred).
    density : float, optional
        [kg/m^3]; default ``shape.density``.
    spacing : float, optional
        Grid spacing h [m]; default ``max_radius / 40`` (7.1 m for Bennu). The precomputation
        cost grows as h^-3; the near-surface error roughly as h.
    r_in, r_out : float
        Grid-only inside ``r_in * max_radius``, harmonics-only beyond ``r_out * max_radius``,
        blended between (defaults 1.35, 1.45).
    degree : int
        Harmonic degree used outside ``r_in`` (default 20; truncated adaptively with ``tol``).
    node_degree : int
        Harmonic degree used for grid nodes beyond ``poly_radius`` (default 30).
    poly_radius : float
        Grid nodes with r below ``poly_radius * max_radius`` use the exact polyhedron (1.25).
    tol : float
        Truncation: the harmonic series stops at the degree n where (R_B/r)^n < tol (1e-3;
        the normalised coefficients are below ~1e-2, so the truncation error is ~1e-5).
    exact_below : float
        Distance [m]: points closer than this to the surface (inside or out) are evaluated with
        the exact polyhedron (slower there; near-surface cells carry facet lists so the test is
        exact). At most ``2 * spacing``; default ``1.25 * spacing`` (9 m for Bennu), above which
        the grid error is below 1e-3 on both the default and the v20 shape (see
        benchmarks/bench_gravity.py); 0 puts the grid everywhere. Evaluation-only: changing it
        does not rebuild the cache.
    use_cache : bool
        Read/write the precomputed grid under :func:`cache_dir` (default True). The key is a
        hash of the mesh, density and all options.
    progress : callable, optional
        ``progress(done, total)`` during the polyhedron node evaluations.
    """

    name = "fast"

    def __init__(
        self,
        shape: Shape,
        density: float | None = None,
        *,
        spacing: float | None = None,
        r_in: float = 1.35,
        r_out: float = 1.45,
        degree: int = 20,
        node_degree: int = 30,
        poly_radius: float = 1.25,
        tol: float = 1e-3,
        exact_below: float | None = None,
        use_cache: bool = True,
        progress: Callable[[int, int], None] | None = None,
    ) -> None:
        rho = shape.density if density is None else float(density)
        if not (math.isfinite(rho) and rho > 0):
            raise ValueError(f"density must be positive [kg/m^3], got {density!r}")
        rb = shape.max_radius
        h = rb / 40.0 if spacing is None else float(spacing)
        if not (math.isfinite(h) and rb / 400.0 <= h <= rb / 5.0):
            raise ValueError(
                f"spacing must lie in [{rb / 400:.3g}, {rb / 5:.3g}] m, got {spacing!r}"
            )
        if not (1.05 <= poly_radius and poly_radius < r_in < r_out <= 3.0):
            raise ValueError(
                "need 1.05 <= poly_radius < r_in < r_out <= 3 (multiples of the Brillouin radius),"
                f" got poly_radius={poly_radius}, r_in={r_in}, r_out={r_out}"
            )
        for nm, d in (("degree", degree), ("node_degree", node_degree)):
            if not (isinstance(d, int) and 2 <= d <= 60):
                raise ValueError(f"{nm} must be an int in [2, 60], got {d!r}")
        if not (0 < tol <= 0.1):
            raise ValueError(f"tol must lie in (0, 0.1], got {tol!r}")
        if exact_below is None:
            exact_below = 1.25 * h
        if not (math.isfinite(exact_below) and 0.0 <= exact_below <= EXACT_REACH * h):
            raise ValueError(
                f"exact_below must lie in [0, {EXACT_REACH * h:.3g}] m ({EXACT_REACH:g} x spacing),"
                f" got {exact_below!r}"
            )
        self.shape = shape
        self.density = rho
        self.mu = G * rho * shape.volume
        self.spacing = h
        self.options = {
            "spacing": h,
            "r_in": r_in,
            "r_out": r_out,
            "degree": degree,
            "node_degree": node_degree,
            "poly_radius": poly_radius,
            "tol": tol,
            "exact_below": float(exact_below),
            "exact_reach": EXACT_REACH * h,
        }
        self.cache_path = cache_dir() / f"fast_gravity_{cache_key(shape, rho, self.options)}.npz"
        self.precompute_seconds = 0.0
        #: CPU time of the build, all threads [s] (wall time is inflated on a shared machine).
        self.precompute_cpu_seconds = float("nan")
        self.from_cache = False
        self.node_counts: dict[str, int] = {}
        rref = shape.radius_vol_eq
        if use_cache:
            # One build per machine: processes that need the same field at once (Dask workers,
            # test workers) wait for the first to write it, then load it.
            with cache_lock(self.cache_path.name):
                if self.cache_path.is_file():
                    coef, lo, cc, ss, csr = self._load()
                else:
                    coef, lo, cc, ss, csr = self._build(progress)
                    self._save(coef, lo, cc, ss, csr)
        else:
            coef, lo, cc, ss, csr = self._build(progress)
        self.r_in = r_in * rb
        self.r_out = r_out * rb
        self.kernel = _k.accel_into
        self.potential_kernel = _k.potential_at
        self.kernel_data = (
            np.ascontiguousarray(coef),
            np.ascontiguousarray(lo, dtype=np.float64),
            1.0 / h,
            self.r_in,
            self.r_out,
            self.mu,
            rref,
            np.ascontiguousarray(cc),
            np.ascontiguousarray(ss),
            rb,
            float(tol),
            np.ascontiguousarray(csr[0], dtype=np.int64),
            np.ascontiguousarray(csr[1], dtype=np.int64),
            np.ascontiguousarray(csr[2], dtype=np.int64),
            self._cell_lower_bounds(csr, lo),
            float(exact_below) ** 2,
            *polyhedron_kernel_data(shape, rho),
        )

    def _load(self) -> tuple:
        z = np.load(self.cache_path)
        self.from_cache = True
        self.precompute_seconds = float(z["seconds"])
        if "cpu_seconds" in z.files:
            self.precompute_cpu_seconds = float(z["cpu_seconds"])
        csr = (z["cell_ptr"], z["cell_start"], z["cell_facets"])
        return z["coef"], z["lo"], z["C"], z["S"], csr

    def _build(self, progress: Callable[[int, int], None] | None) -> tuple:
        t0 = time.perf_counter()
        c0 = time.process_time()
        out = self._precompute(progress)
        self.precompute_seconds = time.perf_counter() - t0
        self.precompute_cpu_seconds = time.process_time() - c0
        return out

    def _save(
        self, coef: np.ndarray, lo: np.ndarray, cc: np.ndarray, ss: np.ndarray, csr: tuple
    ) -> None:
        self.cache_path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.cache_path.with_suffix(f".tmp{os.getpid()}.npz")
        np.savez(
            tmp,
            coef=coef,
            lo=lo,
            C=cc,
            S=ss,
            cell_ptr=csr[0],
            cell_start=csr[1],
            cell_facets=csr[2],
            seconds=self.precompute_seconds,
            cpu_seconds=self.precompute_cpu_seconds,
        )
        os.replace(tmp, self.cache_path)

    def _cell_lower_bounds(self, csr: tuple, lo: np.ndarray) -> np.ndarray:
        """Per listed cell, a lower bound of its distance to the surface [m] (cheap skip test)."""
        ptr, start, facets = csr
        if len(start) <= 1:
            return np.zeros(0)
        h = self.spacing
        cells = np.flatnonzero(ptr.ravel() >= 0)
        order = ptr.ravel()[cells]
        ijk = np.stack(np.unravel_index(cells[np.argsort(order)], ptr.shape), axis=1)
        centres = np.ascontiguousarray(lo + h * (ijk + 0.5))
        return _k.cell_lower_bounds(
            centres,
            np.ascontiguousarray(start, dtype=np.int64),
            np.ascontiguousarray(facets, dtype=np.int64),
            self.shape.vertices,
            self.shape.faces,
            0.5 * math.sqrt(3.0) * h,
        )

    # -- precomputation ----------------------------------------------------------------------

    def _precompute(
        self, progress: Callable[[int, int], None] | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple]:
        from scipy.ndimage import label, spline_filter
        from scipy.spatial import cKDTree

        o = self.options
        shape, h, rho = self.shape, self.spacing, self.density
        rb = shape.max_radius
        rref = shape.radius_vol_eq
        # Harmonic coefficients: one set at node_degree; the evaluation uses its first `degree`.
        c_node, s_node = _h.polyhedron_coefficients(
            shape.vertices, shape.faces, o["node_degree"], rref
        )
        d = o["degree"]
        cc = np.ascontiguousarray(c_node[: d + 1, : d + 1])
        ss = np.ascontiguousarray(s_node[: d + 1, : d + 1])
        half = o["r_out"] * rb + 4.0 * h
        n = int(math.ceil(2.0 * half / h)) + 1
        lo = np.full(3, -0.5 * (n - 1) * h)
        ax = lo[0] + h * np.arange(n)
        gx, gy, gz = np.meshgrid(ax, ax, ax, indexing="ij")
        pts = np.stack([gx.ravel(), gy.ravel(), gz.ravel()], axis=1)
        r = np.linalg.norm(pts, axis=1)
        u = np.zeros(len(pts))
        # Distance to the surface for nodes that can be near it.
        band = 3.0 * h
        cand_mask = r < rb + band
        tree = cKDTree(shape.facet_centers)
        kq = 16
        _, cand = tree.query(pts[cand_mask], k=kq)
        cand = np.ascontiguousarray(cand, dtype=np.int64)
        dist = np.empty(cand.shape)
        _k.nearest_facets(
            np.ascontiguousarray(pts[cand_mask]), cand, shape.vertices, shape.faces, dist
        )
        dmin = np.full(len(pts), np.inf)
        dmin[cand_mask] = dist.min(axis=1)
        near = dmin < band
        # Flood fill: non-near nodes connected to the grid corner are outside.
        lab, _ = label(~near.reshape(n, n, n))
        outside_far = (lab == lab[0, 0, 0]).ravel() & ~near
        deep = ~near & ~outside_far
        # Interior nodes (deep ones included) get the continued exterior potential: a smooth
        # extension is what keeps the B-spline accurate just outside the surface.
        poly_mask = near | deep | (outside_far & (r < o["poly_radius"] * rb))
        harm_mask = outside_far & ~poly_mask
        # Exact polyhedron at near and inner exterior nodes.
        pdata = polyhedron_kernel_data(shape, rho)
        idx = np.flatnonzero(poly_mask)
        omega = np.empty(len(idx))
        up = np.empty(len(idx))
        chunk = 20000
        for s0 in range(0, len(idx), chunk):
            sl = slice(s0, s0 + chunk)
            q = np.ascontiguousarray(pts[idx[sl]])
            _k.polyhedron_nodes(q, pdata, up[sl], omega[sl])
            if progress is not None:
                progress(min(s0 + chunk, len(idx)), len(idx))
        u[idx] = up
        inside = np.zeros(len(pts), dtype=bool)
        inside[idx] = omega > 2.0 * np.pi
        inside |= deep
        # Continuation of the exterior potential at near interior nodes (see module docstring).
        cidx = np.flatnonzero(inside)
        if len(cidx):
            sel = np.searchsorted(np.flatnonzero(cand_mask), cidx)
            dd = dist[sel].min(axis=1)
            # Third-order term of the continuation for a locally spherical surface of radius
            # R_loc = r + d (exact expansion of GM/r - U_in for a sphere: 4/3 pi G rho d^3/R).
            r_loc = r[cidx] + dd
            u[cidx] += math.pi * G * rho * (2.0 * dd**2 + (4.0 / 3.0) * dd**3 / r_loc)
        # Harmonics at the outer nodes (all beyond poly_radius > Brillouin radius).
        hidx = np.flatnonzero(harm_mask)
        uh = np.empty(len(hidx))
        _k.harmonics_nodes(np.ascontiguousarray(pts[hidx]), self.mu, rref, c_node, s_node, uh)
        u[hidx] = uh
        ug = u.reshape(n, n, n)
        self.node_counts = {
            "polyhedron": int(poly_mask.sum()),
            "harmonics": int(harm_mask.sum()),
            "continued": len(cidx),
            "total": n**3,
        }
        coef = spline_filter(ug, order=3, mode="mirror")
        csr = (
            self._exact_cells(n, lo, tree)
            if o["exact_reach"] > 0.0
            else (
                np.full((1, 1, 1), -1, dtype=np.int64),
                np.zeros(1, dtype=np.int64),
                np.zeros(0, dtype=np.int64),
            )
        )
        return coef, lo, cc, ss, csr

    def _exact_cells(self, n: int, lo: np.ndarray, tree: Any) -> tuple:
        """Per-cell lists of the facets within exact_below of some point of the cell (CSR)."""
        shape, h = self.shape, self.spacing
        eb = self.options["exact_reach"]
        half_diag = 0.5 * math.sqrt(3.0) * h
        v, f = shape.vertices, shape.faces
        circ = float(np.max(np.linalg.norm(v[f] - shape.facet_centers[:, None, :], axis=2)))
        ax = lo[0] + h * (np.arange(n - 1) + 0.5)
        cx, cy, cz = np.meshgrid(ax, ax, ax, indexing="ij")
        centres = np.stack([cx.ravel(), cy.ravel(), cz.ravel()], axis=1)
        rc = np.linalg.norm(centres, axis=1)
        maybe = np.flatnonzero(rc < shape.max_radius + eb + half_diag)
        lists = tree.query_ball_point(centres[maybe], r=eb + half_diag + circ)
        counts = np.array([len(c) for c in lists], dtype=np.int64)
        cell_of = np.repeat(maybe, counts)
        cand = np.concatenate([np.asarray(c, dtype=np.int64) for c in lists if c] or [[]]).astype(
            np.int64
        )
        d = np.empty((len(cand), 1))
        _k.nearest_facets(
            np.ascontiguousarray(centres[cell_of]), np.ascontiguousarray(cand[:, None]), v, f, d
        )
        keep = d[:, 0] < eb + half_diag
        cell_of, flat = cell_of[keep], cand[keep]  # grouped by cell, cells ascending
        cells, first, cnt = np.unique(cell_of, return_index=True, return_counts=True)
        ptr = np.full((n - 1) ** 3, -1, dtype=np.int64)
        ptr[cells] = np.arange(len(cells))
        start = np.concatenate([[0], np.cumsum(cnt)]).astype(np.int64)
        self.node_counts["exact_cells"] = len(cells)
        return ptr.reshape(n - 1, n - 1, n - 1), np.asarray(start, dtype=np.int64), flat

    # -- evaluation ----------------------------------------------------------------------------

    def acceleration_potential(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(a (N,3) [m/s^2], U (N,) [m^2/s^2])`` at body-fixed points [m]."""
        p = as_points(points)
        a = np.empty_like(p)
        u = np.empty(len(p))
        _k.accel_potential_batch(p, self.kernel_data, a, u)
        return a, u

    def acceleration(self, points: np.ndarray) -> np.ndarray:
        """Accelerations (N, 3) [m/s^2] at (N, 3) body-fixed points [m].

        Inside the body this is the continued exterior field (see the module docstring).
        """
        return self.acceleration_potential(points)[0]

    def potential(self, points: np.ndarray) -> np.ndarray:
        """Potential U (N,) [m^2/s^2] at (N, 3) body-fixed points [m]."""
        return self.acceleration_potential(points)[1]

    def error_stats(self, points: np.ndarray, reference: GravityModel) -> dict[str, Any]:
        """Relative acceleration error |a - a_ref| / |a_ref| at points against a reference."""
        a = self.acceleration(points)
        a0 = reference.acceleration(points)
        rel = np.linalg.norm(a - a0, axis=1) / np.linalg.norm(a0, axis=1)
        return {
            "max": float(rel.max()),
            "median": float(np.median(rel)),
            "p99": float(np.quantile(rel, 0.99)),
            "rel": rel,
        }

    def __repr__(self) -> str:
        return (
            f"FastGravity(h={self.spacing:.3g} m, grid r<{self.r_in:.1f} m, harmonics "
            f"r>{self.r_out:.1f} m, mu={self.mu:.6g})"
        )


@register_gravity_model("fast")
def _make_fast(body: Any, **options: Any) -> FastGravity:
    return FastGravity(body.shape, **options)

"""Fast field model for Monte Carlo: a precomputed cubic B-spline grid near the body plus a local
near-surface correction from the closed-form terms of the nearby facets, blended into spherical
harmonics further out. Cached on disk.

Construction (see :mod:`ejecta.core.field_grid` and :mod:`ejecta.core.near_surface` for the
evaluation):

1. A cubic grid of spacing ``h`` covers the sphere ``r <= r_out`` plus a stencil margin.
2. Node values of the potential: the exact polyhedron (Werner & Scheeres 1997), interior value
   inside the body, at nodes with ``r < poly_radius``; the spherical-harmonic series (degree
   ``node_degree``) at nodes beyond it (all outside the Brillouin sphere).
3. Near-surface correction (default, ``near_field=True``): the polyhedron potential is the sum
   of one closed-form term U_f per facet, and all the non-smoothness of U at the surface (the
   kink where the Laplacian jumps from 0 to -4 pi G rho, the facet-edge logarithms) lies in the
   terms of the facets there. Each node holds the smooth remainder ``U - C`` with
   ``C = sum_f W_f (U_f - P_f)``: W_f a C^2 window around the facet (1 within the plateau,
   0 beyond ``b_f``), P_f a smooth proxy of U_f (its single layer on 3 quadrature points with
   the kernel 1/s smoothed over a blob of radius ``near_kappa * h``, equal to U_f's far field to
   quadrupole order). The evaluation adds C back from the listed facets of the point's cell: no
   sum over the whole mesh, no exact-polyhedron shell, and the field is the polyhedron's on both
   sides of the surface (the same mesh the inside test and the impact events use). Method:
   singularity subtraction with local closed-form near-field terms, as in the precorrected-FFT
   method (Phillips & White 1997, IEEE TCAD 16:1059) with partition-of-unity windows (Ying,
   Biros & Zorin 2006, J. Comput. Phys. 219:247), applied to the closed-form polyhedron terms.
   Fine layer (default ``near_refine = 3``): two-level singularity subtraction. The coarse
   grid holds ``U - C_w`` for wide windows (blob radius ``near_coarse_kappa * h``, so that the
   coarse remainder is smooth to its 1e-4 level), a fine B-spline grid of spacing
   ``h / near_refine`` on a box around the body holds ``C_w - C_n`` (both computed from the
   closed-form facet terms alone, no exact-polyhedron sum: cheap), and the evaluation adds
   ``C_n``, the windows sized on the fine spacing: fewer facets per point (v20 at the
   surface: 12 listed per cell instead of 41). The fine spline's outer three layers of
   coefficients are zero, so it vanishes at and beyond its box (no seam). Window plateaus also
   cover ``NEAR_GAMMA`` circumradii for a facet of circumradius ``max_radius / 16``, scaled as
   radius^(5/3) (the proxy's residual at the plateau edge ~ area (radius / a)^3): large facets
   get wide windows without forcing them on small ones. Facet records are stored in Morton
   order of their centroids (Morton 1966) and batches are evaluated in grid-cell order, for
   memory locality (results are independent of the order).
   Without it (``near_field=False``, the version-1 field), nodes inside the body within
   ``band`` of the surface hold the analytic continuation of the exterior potential
   ``U_in + 2 pi G rho d^2`` (d the distance to the surface), which removes the kink; the grid
   error at the surface is then 4.2e-3.
4. Cubic B-spline prefilter (scipy.ndimage.spline_filter) gives the coefficients.
5. Optionally (``exact_below > 0``, for validation) the exact polyhedron is evaluated within
   ``exact_below`` of the surface, handed over smoothly to the grid field.

Measured error against the exact polyhedron (max relative acceleration error, default options,
h = R_B / 40, ``benchmarks/bench_gravity.py``, 1,000 seeded points per altitude): built-in shape
(2,048 facets) <= 4.6e-4 from 0 to 20 m, <= 2.2e-4 from 1 to 10 R_B; v20 (12,288 facets)
<= 3.8e-4 from 0 to 10 m, 1.4e-4 at 20 m, <= 1.2e-4 from 1 to 10 R_B. The largest error beyond
50 m is 1.2e-4-1.5e-4 in the middle of the grid/harmonics blend (2.05 R_B, both shapes: the
blend's (U_h - U_g) s'(r) term amplifies the degree-10 series' truncation). Grid to 2.1 R_B
(issue 20; it was 1.45 R_B, where the blend needed the degree-20 series): 177^3 float64
coefficients (44 MB), cache file 235 MB (built-in); cold build 84 s CPU built-in, 336 s CPU
v20 (215 s wall on 2 shared cores). Speed (batch API, ``bench_gravity.py``, 2 threads on 2
unshared cores, load ~1-1.5; in brackets per CPU-second): v20 1.47e6 (7.5e5) at the surface,
1.63e6 (8.5e5) from 0 to 10 m, 3.3e6 from 10 to 50 m, 4.6e6 from 1.3 to 1.5 R_B (was 1.3e6),
2.3e6 (1.2e6) in the blend shell, 3.5e6 from 1.5 to 10 R_B; built-in 1.61e6 (8.5e5), 1.60e6
(8.3e5), 2.6e6, 5.7e6, 2.7e6 (1.4e6), 4.6e6. Batches are put in grid-cell order by an O(N)
radix sort (numpy's argsort and copies had cost ~20 % of a surface batch: 0.96e6 -> 1.47e6 on
v20). The surface bands are the facet terms (~10 facets in window per point, each 3
logarithms, an arctangent and 3 square roots): 7.5e5-8.5e5 per CPU-second, so 1e6/s needs
both cores. Fine layer memory: float32, ~90 MB for Bennu at h / 3. Tests:
tests/gravity/test_gravity_near_surface.py, test_gravity_fast.py.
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
from ejecta.core import near_surface as _ns
from ejecta.gravity.base import BatchKernelGravity, GravityModel, register_gravity_model
from ejecta.gravity.polyhedron import polyhedron_kernel_data
from ejecta.kernel_binding import cache_lock, cache_root
from ejecta.shape import Shape

#: Bump when the precomputation changes, so stale caches are ignored.
CACHE_VERSION = 3  # 3: the fine layer (coarse remainder + fine difference grid), issue 20

#: Default near-surface correction (multiples of the spacing h): blob radius kappa h of the smooth
#: facet proxies; window plateau to the blobs' reach, then a smooth fall to zero over beta h
#: (:mod:`ejecta.core.near_surface`).
#: 3.0 / 0.5 (was 3.5 / 1.0): 2.2x fewer facets per window on v20 (1.4x on the built-in shape)
#: for a max error of 6.5e-4 instead of 3.9e-4 (benchmarks/bench_near_surface.py, issue 20).
NEAR_KAPPA = 3.0
NEAR_BETA = 0.5

#: Fine layer: the evaluation windows are sized on the fine spacing ``h / NEAR_REFINE``; the
#: coarse grid holds the remainder of wider windows (blob radius ``NEAR_COARSE_KAPPA * h``, fall
#: ``NEAR_COARSE_BETA * h``, never evaluated at run time), and a fine B-spline grid in a box
#: around the body holds the difference of the two corrections (module docstring).
NEAR_REFINE = 3.0

#: Window plateaus reach at least this many facet circumradii from the centroid (windows
#: adapt to the facet size: the proxy's quadrature residual falls as (radius / distance)^3)...
NEAR_GAMMA = 1.75
#: ... for a facet of circumradius max_radius / NEAR_GAMMA_SIZE (smaller facets need less:
#: the floor is NEAR_GAMMA radius (radius / (max_radius / NEAR_GAMMA_SIZE))^(2/3)).
NEAR_GAMMA_SIZE = 16.0
NEAR_COARSE_KAPPA = 4.5
NEAR_COARSE_BETA = 1.0

#: Batches of at least this many points are evaluated in grid-cell order (memory locality).
LOCALITY_SORT_MIN = 256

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
    # Without the near-surface correction the build is that of version 1 (same key, same file).
    version = CACHE_VERSION if "near_field" in opts else 1
    payload = {"mesh": shape.mesh_hash(), "density": float(density), "v": version, **opts}
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:24]


class FastGravity(BatchKernelGravity):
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
        blended between (defaults 2.0, 2.1: the blend sits where the adaptive truncation needs
        degree <= 10, not 20 as at 1.35 R_B; the grid beyond ``poly_radius`` holds the
        degree-``node_degree`` series, so the extension is cheap to build).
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
        exact). At most ``2 * spacing``. Default 0 with ``near_field`` (the corrected grid is
        below 1e-3 everywhere; the exact shell is a validation option), else ``1.25 * spacing``.
        Evaluation-only: changing it does not rebuild the cache.
    use_cache : bool
        Read/write the precomputed grid under :func:`cache_dir` (default True). The key is a
        hash of the mesh, density and all options.
    progress : callable, optional
        ``progress(done, total)`` during the polyhedron node evaluations.
    near_field : bool
        Near-surface facet correction (default True; False gives the version-1 field).
    near_kappa : float
        Blob radius of the facet proxies in grid spacings (default 3.0; the remainder's
        interpolation error falls roughly as near_kappa^-3.5, the cost grows as its square).
    near_beta : float
        Width of the windows' fall in grid spacings (default 0.5; 0.5 and 1.0 give the same
        error at kappa 3.5, 0.5 lists 14 % fewer facets).
    cache_only : bool
        Raise FileNotFoundError instead of building when the cache file is missing.
    """

    # Inside the body: the interior field with ``near_field`` (the default), the continued
    # exterior field without it (see the module docstring).
    batch_kernel = staticmethod(_k.accel_potential_batch)

    name = "fast"

    def __init__(
        self,
        shape: Shape,
        density: float | None = None,
        *,
        spacing: float | None = None,
        r_in: float = 2.0,
        r_out: float = 2.1,
        degree: int = 20,
        node_degree: int = 30,
        poly_radius: float = 1.25,
        tol: float = 1e-3,
        exact_below: float | None = None,
        use_cache: bool = True,
        progress: Callable[[int, int], None] | None = None,
        near_field: bool = True,
        near_kappa: float = NEAR_KAPPA,
        near_beta: float = NEAR_BETA,
        cache_only: bool = False,
        near_refine: float = NEAR_REFINE,
        near_coarse_kappa: float = NEAR_COARSE_KAPPA,
        near_gamma: float = NEAR_GAMMA,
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
        if not isinstance(near_field, bool):
            raise ValueError(f"near_field must be a bool, got {near_field!r}")
        if not (math.isfinite(near_kappa) and 1.0 <= near_kappa <= 6.0):
            raise ValueError(f"near_kappa must lie in [1, 6], got {near_kappa!r}")
        if not (math.isfinite(near_beta) and 0.5 <= near_beta <= 6.0):
            raise ValueError(f"near_beta must lie in [0.5, 6], got {near_beta!r}")
        if not (isinstance(near_refine, (int, float)) and 1.0 <= near_refine <= 4.0):
            raise ValueError(f"near_refine must lie in [1, 4], got {near_refine!r}")
        if not (math.isfinite(near_coarse_kappa) and 1.0 <= near_coarse_kappa <= 8.0):
            raise ValueError(f"near_coarse_kappa must lie in [1, 8], got {near_coarse_kappa!r}")
        if not (math.isfinite(near_gamma) and 0.0 <= near_gamma <= 4.0):
            raise ValueError(f"near_gamma must lie in [0, 4], got {near_gamma!r}")
        if exact_below is None:
            exact_below = 0.0 if near_field else 1.25 * h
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
        self._ns_geom = None
        self._ns_coarse = None
        self._gamma = float(near_gamma)
        if near_field:
            nf = {"kappa": float(near_kappa), "beta": float(near_beta)}
            nf["refine"] = float(near_refine)
            nf["gamma"] = float(near_gamma)
            nf["gamma_size"] = NEAR_GAMMA_SIZE
            if near_refine > 1.0:
                nf["coarse_kappa"] = float(near_coarse_kappa)
                nf["coarse_beta"] = NEAR_COARSE_BETA
            self.options["near_field"] = nf
            self._ns_geom = self._near_geometry(near_kappa, near_beta, h / near_refine)
            if near_refine > 1.0:
                self._ns_coarse = self._near_geometry(near_coarse_kappa, NEAR_COARSE_BETA, h)
            # The corrections must vanish where the harmonics take over (r >= r_out).
            reach = float(np.sqrt(self._ns_geom[2].max()))
            if self._ns_coarse is not None:
                reach = max(reach, float(np.sqrt(self._ns_coarse[2].max())))
            room = r_out * rb - float(np.linalg.norm(self._ns_geom[0], axis=1).max())
            if reach >= room:
                raise ValueError(
                    f"the near-surface windows reach {reach:.3g} m from a facet, beyond r_out"
                    f" ({room:.3g} m); lower near_kappa / near_beta or the spacing, or raise"
                    " r_out"
                )
        self.cache_path = cache_dir() / f"fast_gravity_{cache_key(shape, rho, self.options)}.npz"
        self.precompute_seconds = 0.0
        #: CPU time of the build, all threads [s] (wall time is inflated on a shared machine).
        self.precompute_cpu_seconds = float("nan")
        self.from_cache = False
        self.node_counts: dict[str, int] = {}
        rref = shape.radius_vol_eq
        if cache_only and not self.cache_path.is_file():
            raise FileNotFoundError(f"no cached fast field at {self.cache_path}")
        if use_cache:
            # One build per machine: processes that need the same field at once (Dask workers,
            # test workers) wait for the first to write it, then load it.
            with cache_lock(self.cache_path.name):
                if self.cache_path.is_file():
                    coef, lo, cc, ss, csr, nsl, fine = self._load()
                elif cache_only:
                    raise FileNotFoundError(f"no cached fast field at {self.cache_path}")
                else:
                    coef, lo, cc, ss, csr, nsl, fine = self._build(progress)
                    self._save(coef, lo, cc, ss, csr, nsl, fine)
        else:
            coef, lo, cc, ss, csr, nsl, fine = self._build(progress)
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
            # int32 cell map (built so; older caches hold int64): half the memory of int64
            np.ascontiguousarray(csr[0], dtype=np.int32),
            np.ascontiguousarray(csr[1], dtype=np.int64),
            np.ascontiguousarray(csr[2], dtype=np.int64),
            self._cell_lower_bounds(csr, lo),
            float(exact_below) ** 2,
            *polyhedron_kernel_data(shape, rho),
            *self._near_data(nsl),
            *self._fine_data(fine),
        )

    def _load(self) -> tuple:
        z = np.load(self.cache_path)
        self.from_cache = True
        self.precompute_seconds = float(z["seconds"])
        if "cpu_seconds" in z.files:
            self.precompute_cpu_seconds = float(z["cpu_seconds"])
        csr = (z["cell_ptr"], z["cell_start"], z["cell_facets"])
        nsl = (z["ns_ptr"], z["ns_start"], z["ns_facets"]) if "ns_ptr" in z.files else None
        fine = (z["fine_coef"], z["fine_lo"]) if "fine_coef" in z.files else None
        return z["coef"], z["lo"], z["C"], z["S"], csr, nsl, fine

    def _build(self, progress: Callable[[int, int], None] | None) -> tuple:
        t0 = time.perf_counter()
        c0 = time.process_time()
        out = self._precompute(progress)
        self.precompute_seconds = time.perf_counter() - t0
        self.precompute_cpu_seconds = time.process_time() - c0
        return out

    def _save(
        self,
        coef: np.ndarray,
        lo: np.ndarray,
        cc: np.ndarray,
        ss: np.ndarray,
        csr: tuple,
        nsl: tuple | None,
        fine: tuple | None = None,
    ) -> None:
        self.cache_path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.cache_path.with_suffix(f".tmp{os.getpid()}.npz")
        extra = {}
        if nsl is not None:
            extra = {"ns_ptr": nsl[0], "ns_start": nsl[1], "ns_facets": nsl[2]}
        if fine is not None:
            extra.update(fine_coef=fine[0], fine_lo=fine[1])
        np.savez(
            tmp,
            **extra,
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

    # -- near-surface correction (ejecta.core.near_surface) --------------------------------------

    def _near_geometry(self, kappa: float, beta: float, h: float) -> tuple:
        """Windows sized on spacing h [m]: (centroids (F,3), a^2 (F,), b^2 (F,), packed facet
        records (F, 40) of :func:`ejecta.core.near_surface.pack_facets`, 1 / blob radius)."""
        sh = self.shape
        verts = np.ascontiguousarray(sh.vertices, dtype=np.float64)
        faces = np.ascontiguousarray(sh.faces, dtype=np.int64)
        fnorm = np.ascontiguousarray(sh.facet_normals, dtype=np.float64)
        # Records in Morton (Z-curve) order of the centroids: a cell's facets then lie in a few
        # contiguous runs of memory (the correction's indices are its own; nothing else sees them).
        order = _ns.morton_order(verts[faces].mean(axis=1))
        faces, fnorm = np.ascontiguousarray(faces[order]), np.ascontiguousarray(fnorm[order])
        cent, circ, emn, elen, quad, area = _ns.facet_geometry(verts, faces, fnorm)
        rk = kappa * h
        qmax = np.linalg.norm(quad - cent[:, None, :], axis=2).max(axis=1)
        # Plateau: every blob and the facet itself (plus h / 2) lie inside it.
        # Facet-size-adaptive floor (module constant NEAR_GAMMA): the proxy's residual at the
        # plateau edge scales as area x (radius / a)^3 ~ radius^5 / a^3, so a large facet needs
        # a ~ radius^(5/3); a small facet does not force a large window on the others.
        rho_ref = sh.max_radius / NEAR_GAMMA_SIZE
        big = self._gamma * circ * (circ / rho_ref) ** (2.0 / 3.0)
        a = np.maximum(np.maximum(qmax + rk, circ + 0.5 * h), big)
        b = a + beta * h
        rec = _ns.pack_facets(verts, faces, fnorm, cent, a * a, b * b, emn, elen, quad, area)
        return cent, a * a, b * b, rec, 1.0 / rk

    def _near_data(self, nsl: tuple | None) -> tuple:
        """The five near-surface kernel-data items (unused placeholders without it)."""
        if nsl is None or self._ns_geom is None:
            return (
                np.full((1, 1, 1), -1, dtype=np.int32),
                np.zeros(1, dtype=np.int64),
                np.zeros(0, dtype=np.int32),
                np.zeros((1, _ns.REC_WIDTH)),
                1.0,
            )
        rec, inv_rk = self._ns_geom[3], self._ns_geom[4]
        # int32 cell map (built so; older caches hold int64): fewer cache misses
        return (
            np.ascontiguousarray(nsl[0], dtype=np.int32),
            np.ascontiguousarray(nsl[1], dtype=np.int64),
            np.ascontiguousarray(nsl[2], dtype=np.int32),
            rec,
            float(inv_rk),
        )

    def _fine_data(self, fine: tuple | None) -> tuple:
        """The three fine-layer kernel-data items (a (1, 1, 1) placeholder without it)."""
        if fine is None:
            return (np.zeros((1, 1, 1), dtype=np.float32), np.zeros(3), 1.0)
        refine = self.options["near_field"]["refine"]
        return (
            np.ascontiguousarray(fine[0], dtype=np.float32),
            np.ascontiguousarray(fine[1], dtype=np.float64),
            refine / self.spacing,
        )

    def _near_cells(self, n: int, lo: np.ndarray, geom: tuple) -> tuple:
        """Per-cell lists (CSR) of the facets whose window (``geom``) reaches some point of the
        cell, on the (n - 1)^3 cells of the grid of origin ``lo``."""
        cent, b2 = geom[0], geom[2]
        h = self.spacing
        half_diag = 0.5 * math.sqrt(3.0) * h
        ax = lo[0] + h * (np.arange(n - 1) + 0.5)
        cx, cy, cz = np.meshgrid(ax, ax, ax, indexing="ij")
        centres = np.stack([cx.ravel(), cy.ravel(), cz.ravel()], axis=1)
        rc = np.linalg.norm(centres, axis=1)
        reach = float(np.sqrt(b2.max())) + half_diag
        maybe = np.flatnonzero(rc < self.shape.max_radius + reach)
        start, facets = _ns.window_lists(centres[maybe], half_diag, cent, np.sqrt(b2))
        cnt = np.diff(start)
        has = cnt > 0
        cells = maybe[has]
        ptr = np.full((n - 1) ** 3, -1, dtype=np.int32)  # < 2^31 cells
        ptr[cells] = np.arange(len(cells))
        start = np.concatenate([[0], np.cumsum(cnt[has])]).astype(np.int64)
        return ptr.reshape(n - 1, n - 1, n - 1), start, facets

    def _cell_correction(
        self, pts: np.ndarray, lo: np.ndarray, lists: tuple, geom: tuple
    ) -> np.ndarray:
        """The correction C [m^2/s^2] of the windows ``geom`` at points (N,3) of the grid of
        origin ``lo`` (0 where no window reaches), from the cell lists ``lists``."""
        ptr, start, facets = lists
        out = np.zeros(len(pts))
        r = np.linalg.norm(pts, axis=1)
        idx = np.flatnonzero(r < self.shape.max_radius + float(np.sqrt(geom[2].max())))
        if len(idx) == 0:
            return out
        u = np.empty(len(idx))
        q = np.ascontiguousarray(pts[idx])
        grho = G * self.density
        _ns.correction_cells(
            q, lo, 1.0 / self.spacing, ptr, start, facets, grho, geom[3], geom[4], u
        )
        out[idx] = u
        return out

    def _fine_layer(self, lo: np.ndarray, lists_c: tuple, lists_f: tuple) -> tuple:
        """Fine B-spline coefficients (float32) of C_coarse - C_fine on a box of spacing
        h / refine around the body, and the box origin [m]; the outer three layers of
        coefficients are zero, so the layer's spline is exactly 0 at and beyond the box."""
        from scipy.ndimage import spline_filter

        gc, gf = self._ns_coarse, self._ns_geom
        hf = self.spacing / self.options["near_field"]["refine"]
        reach = float(np.sqrt(max(gc[2].max(), gf[2].max())))
        cent = gc[0]
        flo = cent.min(axis=0) - (reach + 6.0 * hf)
        nf = np.ceil((cent.max(axis=0) + reach + 6.0 * hf - flo) / hf).astype(np.int64) + 1
        d = np.empty(tuple(int(k) for k in nf))
        _ns.difference_nodes(
            flo, hf, lo, 1.0 / self.spacing,
            (lists_c[0], lists_c[1], lists_c[2], gc[3], gc[4]),
            (lists_f[0], lists_f[1], lists_f[2], gf[3], gf[4]),
            G * self.density, d,
        )  # fmt: skip
        coef = spline_filter(d, order=3, mode="mirror")
        for axis in range(3):
            sl = [slice(None)] * 3
            sl[axis] = np.r_[0:3, -3:0]
            coef[tuple(sl)] = 0.0
        self.node_counts["fine_nodes"] = int(d.size)
        self.node_counts["fine_nonzero"] = int(np.count_nonzero(d))
        return coef.astype(np.float32), flo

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
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, tuple, tuple | None, tuple | None]:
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
        cidx = np.flatnonzero(inside) if self._ns_geom is None else np.zeros(0, dtype=np.int64)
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
        nsl = None
        fine = None
        if self._ns_geom is not None:
            # Smooth remainder U - C on the grid. Without the fine layer C is the evaluation
            # correction, added back at run time; with it, C uses wider windows (C_coarse) and
            # the fine layer carries C_coarse - C_fine, so that spline + fine spline + C_fine
            # is the field and only C_fine (fewer facets) is evaluated.
            geom_c = self._ns_geom if self._ns_coarse is None else self._ns_coarse
            lists_c = self._near_cells(n, lo, geom_c)
            u -= self._cell_correction(pts, lo, lists_c, geom_c)
            nsl = lists_c if self._ns_coarse is None else self._near_cells(n, lo, self._ns_geom)
            cnt = np.diff(nsl[1])
            self.node_counts["near_cells"] = len(cnt)
            self.node_counts["near_list_mean"] = float(cnt.mean()) if len(cnt) else 0.0
            if self._ns_coarse is not None:
                fine = self._fine_layer(lo, lists_c, nsl)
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
        return coef, lo, cc, ss, csr, nsl, fine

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
        ptr = np.full((n - 1) ** 3, -1, dtype=np.int32)  # < 2^31 cells
        ptr[cells] = np.arange(len(cells))
        start = np.concatenate([[0], np.cumsum(cnt)]).astype(np.int64)
        self.node_counts["exact_cells"] = len(cells)
        return ptr.reshape(n - 1, n - 1, n - 1), np.asarray(start, dtype=np.int64), flat

    # -- evaluation ----------------------------------------------------------------------------

    def acceleration_potential(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(a (N,3) [m/s^2], U (N,) [m^2/s^2])`` at (N, 3) body-fixed points [m].

        Batches of at least :data:`LOCALITY_SORT_MIN` points are evaluated in the order of
        their grid cell (:func:`ejecta.core.field_grid.locality_order`, an O(N) radix sort of
        ~13 ns a point; numpy's argsort took ~50) and put back, so that
        nearby points share the cached grid coefficients and facet records; each point's
        result is independent of the order (bit-identical).
        """
        p = self._points(points)
        a = np.empty_like(p)
        u = np.empty(len(p))
        if len(p) < LOCALITY_SORT_MIN:
            self.batch_kernel(p, self.kernel_data, a, u)
            return a, u
        lo, inv_h, n = self.kernel_data[1], self.kernel_data[2], self.kernel_data[0].shape[0]
        order = _k.locality_order(p, lo, float(inv_h), int(n))
        # gathered into a contiguous copy: faster than visiting p in order in place (measured)
        q = p[order]
        aq = np.empty_like(q)
        uq = np.empty(len(q))
        self.batch_kernel(q, self.kernel_data, aq, uq)
        a[order] = aq
        u[order] = uq
        return a, u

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

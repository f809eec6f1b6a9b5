"""Contoured air-bearing table that mimics a small body's planar gravity (the paper's closing demo).

A frictionless puck on a surface ``z = h(x, y)`` under Earth gravity ``g`` obeys, exactly
(constrained particle on a surface; e.g. Goldstein, Classical Mechanics, Lagrange multipliers),

    a_xy = -(g + v^T H v) grad h / (1 + |grad h|^2),                         (1)

with ``H`` the Hessian of ``h`` and ``v`` the horizontal velocity. The table is designed so that a
puck at rest feels the scaled target acceleration ``a_t`` exactly (not only in the small-slope
limit ``grad h = -a_t / g``): with slope magnitude ``k`` along ``-a_t``,
``g k / (1 + k^2) = |a_t|``, so ``k = (1 - sqrt(1 - 4 (|a_t|/g)^2)) g / (2 |a_t|)`` (the small
root; ``|a_t| <= g/2`` is the 45-degree limit). The required slope field is integrated into a
height map by sparse least squares (its curl-free part; for a point mass it is exactly
curl-free), clipped to the maximum slope and rounded to the machining resolution.

Scaling: a table length of 1 m stands for ``scale`` metres of the body and 1 s of table time for
``time_scale`` seconds of body time, so ``a_table = a_body * time_scale^2 / scale``.

What a static table cannot reproduce (reported in :attr:`TableDesign.metrics` and by the puck
simulation): the Coriolis acceleration ``-2 w x v`` of the rotating body frame (velocity-dependent,
no potential; the centrifugal term can be built in with ``include_centrifugal=True``), the
curvature term ``v^T H v`` of (1) (grows with puck speed), the out-of-plane gravity of the slice,
slopes beyond the clip, the field inside the body, and the machining / levelling errors.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import RectBivariateSpline
from scipy.sparse.linalg import spsolve

from ejecta.constants import get_body_constants

G_EARTH = 9.80665  # standard gravity [m/s^2] (CGPM 1901, exact)
GRAVITY_CHOICES = ("point_mass", "polyhedron")


def exact_slope(a_mag: np.ndarray, g: float) -> np.ndarray:
    """Slope magnitude ``k`` with ``g k / (1 + k^2) = a`` (small root), NaN where ``a > g/2``."""
    a = np.asarray(a_mag, dtype=float)
    ratio = a / g
    # 2r / (1 + sqrt(1 - 4 r^2)) is the small root without the cancellation of 1 - sqrt(...).
    with np.errstate(invalid="ignore"):
        k = 2.0 * ratio / (1.0 + np.sqrt(1.0 - 4.0 * ratio**2))
    return np.where(ratio <= 0.5, k, np.nan)


def static_acceleration(grad_h: np.ndarray, g: float) -> np.ndarray:
    """Planar acceleration of a puck at rest on slope ``grad_h`` (..., 2): eq. (1) with v = 0."""
    s2 = np.sum(grad_h**2, axis=-1, keepdims=True)
    return -g * grad_h / (1.0 + s2)


def integrate_slope(sx: np.ndarray, sy: np.ndarray, dx: float) -> np.ndarray:
    """Least-squares height map ``h`` (ny, nx) whose forward differences best match the slopes.

    Minimises ``sum (D_x h - s_x)^2 + (D_y h - s_y)^2`` with slopes averaged to the cell faces
    (the curl-free part of the field; Harker & O'Leary 2008 style integration), ``h`` = 0 at
    the grid centre.
    """
    ny, nx = sx.shape

    def d1(n: int) -> sp.csr_matrix:
        return sp.diags([-np.ones(n - 1), np.ones(n - 1)], [0, 1], shape=(n - 1, n)) / dx

    Dx = sp.kron(sp.eye(ny), d1(nx)).tocsr()
    Dy = sp.kron(d1(ny), sp.eye(nx)).tocsr()
    bx = 0.5 * (sx[:, 1:] + sx[:, :-1]).ravel()
    by = 0.5 * (sy[1:, :] + sy[:-1, :]).ravel()
    L = (Dx.T @ Dx + Dy.T @ Dy).tolil()
    rhs = Dx.T @ bx + Dy.T @ by
    c = (ny // 2) * nx + nx // 2
    # Pin the gauge: h(centre) = 0.
    L[c, :] = 0.0
    L[c, c] = 1.0
    rhs[c] = 0.0
    h = spsolve(L.tocsc(), rhs)
    return h.reshape(ny, nx)


@dataclass
class TableDesign:
    """A designed table: grid, height map and the fields it was designed for.

    Attributes
    ----------
    x, y : (nx,), (ny,) [m]
        Table coordinates (origin at the body's centre of mass).
    h : (ny, nx) [m]
        Machined height (after slope clip and machining rounding).
    a_target : (ny, nx, 2) [m/s^2]
        Scaled planar target acceleration on the table.
    inside : (ny, nx) bool
        Grid points inside the body (the field there is not part of the analogue).
    params : dict
        Body, gravity model, scales, size, limits.
    metrics : dict
        Static acceleration errors, clipped fraction, breakdown estimates.
    """

    x: np.ndarray
    y: np.ndarray
    h: np.ndarray
    a_target: np.ndarray
    inside: np.ndarray
    params: dict[str, Any]
    metrics: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._spline = RectBivariateSpline(self.y, self.x, self.h, kx=3, ky=3)

    @property
    def g(self) -> float:
        """Gravity of the table site [m/s^2]."""
        return float(self.params["g"])

    def surface(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Height, gradient (..., 2) and Hessian (..., 2, 2) of the machined surface at ``xy``."""
        p = np.atleast_2d(xy)
        X, Y = p[:, 0], p[:, 1]
        s = self._spline
        h = s.ev(Y, X)
        hx, hy = s.ev(Y, X, dy=1), s.ev(Y, X, dx=1)
        hxx, hyy, hxy = s.ev(Y, X, dy=2), s.ev(Y, X, dx=2), s.ev(Y, X, dx=1, dy=1)
        grad = np.stack([hx, hy], axis=-1)
        hess = np.stack([np.stack([hxx, hxy], -1), np.stack([hxy, hyy], -1)], -2)
        return h, grad, hess

    def puck_acceleration(self, xy: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Exact planar acceleration (1) of a free puck at ``xy`` moving at ``v`` [m/s]."""
        _, grad, hess = self.surface(xy)
        v2 = np.atleast_2d(v)
        q = np.einsum("ni,nij,nj->n", v2, hess, v2)
        s2 = np.sum(grad**2, axis=-1)
        return -((self.g + q) / (1.0 + s2))[:, None] * grad

    # ------------------------------------------------------------------ export
    def save(self, out_dir: str | Path) -> dict[str, Path]:
        """Write ``height.npy``, ``height.csv`` (x, y, z in mm), ``table.stl``, ``design.json``
        (params + metrics) and ``fields.npz`` into ``out_dir`` (the figure:
        :func:`ejecta.app.testbed.design_and_write`)."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {
            "npy": out / "height.npy",
            "csv": out / "height.csv",
            "stl": out / "table.stl",
            "json": out / "design.json",
        }
        np.save(paths["npy"], np.stack([*np.meshgrid(self.x, self.y), self.h]))
        X, Y = np.meshgrid(self.x, self.y)
        np.savetxt(
            paths["csv"],
            np.column_stack([X.ravel(), Y.ravel(), self.h.ravel()]) * 1e3,
            delimiter=",",
            header="x_mm,y_mm,z_mm",
            comments="",
            fmt="%.6f",
        )
        write_stl(paths["stl"], self.x, self.y, self.h, base_m=self.params["base_thickness_m"])
        np.savez_compressed(
            out / "fields.npz",
            x=self.x,
            y=self.y,
            h=self.h,
            a_target=self.a_target,
            inside=self.inside,
        )
        paths["json"].write_text(
            json.dumps({"params": self.params, "metrics": self.metrics}, indent=2)
        )
        return paths

    @classmethod
    def load(cls, out_dir: str | Path) -> TableDesign:
        """Read a design written by :meth:`save`."""
        out = Path(out_dir)
        f = np.load(out / "fields.npz")
        meta = json.loads((out / "design.json").read_text())
        return cls(
            f["x"], f["y"], f["h"], f["a_target"], f["inside"], meta["params"], meta["metrics"]
        )


def write_stl(path: str | Path, x: np.ndarray, y: np.ndarray, h: np.ndarray, base_m: float) -> Path:
    """Binary STL of a closed solid: the contoured top, vertical walls and a flat bottom
    ``base_m`` below the lowest point (millimetres, the usual CAM unit)."""
    X, Y = np.meshgrid(x, y)
    Z = h
    z0 = float(np.min(h)) - base_m
    tris: list[np.ndarray] = []
    ny, nx = h.shape
    P = np.stack([X, Y, Z], axis=-1)
    a, b = P[:-1, :-1].reshape(-1, 3), P[:-1, 1:].reshape(-1, 3)
    c, d = P[1:, 1:].reshape(-1, 3), P[1:, :-1].reshape(-1, 3)
    tris.append(np.stack([a, b, c], 1))
    tris.append(np.stack([a, c, d], 1))
    # Bottom (outward normal -z).
    B = P.copy()
    B[..., 2] = z0
    a, b = B[:-1, :-1].reshape(-1, 3), B[:-1, 1:].reshape(-1, 3)
    c, d = B[1:, 1:].reshape(-1, 3), B[1:, :-1].reshape(-1, 3)
    tris.append(np.stack([a, c, b], 1))
    tris.append(np.stack([a, d, c], 1))

    def wall(top: np.ndarray, flip: bool) -> None:
        bot = top.copy()
        bot[:, 2] = z0
        t0, t1, b0, b1 = top[:-1], top[1:], bot[:-1], bot[1:]
        if flip:
            tris.append(np.stack([t0, b1, t1], 1))
            tris.append(np.stack([t0, b0, b1], 1))
        else:
            tris.append(np.stack([t0, t1, b1], 1))
            tris.append(np.stack([t0, b1, b0], 1))

    wall(P[0, :, :], True)
    wall(P[-1, :, :], False)
    wall(P[:, 0, :], False)
    wall(P[:, -1, :], True)
    T = np.concatenate(tris) * 1e3
    n = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    nn = np.linalg.norm(n, axis=1, keepdims=True)
    n = n / np.where(nn > 0, nn, 1.0)
    path = Path(path)
    with path.open("wb") as fh:
        fh.write(b"ejecta air-bearing table (mm)".ljust(80, b" "))
        fh.write(struct.pack("<I", T.shape[0]))
        rec = np.zeros(T.shape[0], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        rec["n"] = n
        rec["v"] = T
        fh.write(rec.tobytes())
    return path


def _target_field(
    body: str | Any,
    gravity: str,
    pts_body: np.ndarray,
    include_centrifugal: bool,
) -> tuple[np.ndarray, np.ndarray, dict[str, Any]]:
    """Planar body acceleration [m/s^2] at body-plane points (N, 2), inside mask, body info."""
    if gravity not in GRAVITY_CHOICES:
        raise ValueError(f"gravity must be one of {GRAVITY_CHOICES}, got {gravity!r}")
    name = body if isinstance(body, str) else body.name
    consts = get_body_constants(name)
    r = np.linalg.norm(pts_body, axis=1)
    info: dict[str, Any] = {"mu_m3_s2": consts.gm, "spin_rate_rad_s": consts.spin_rate}
    if gravity == "point_mass":
        R = consts.radius_vol_eq
        # Outside: -mu r / |r|^3; inside a homogeneous sphere of the same volume: -mu r / R^3.
        rr = np.maximum(r, R)[:, None]
        a = -consts.gm * pts_body / rr**3
        inside = r < R
        info["body_radius_m"] = R
    else:
        from ejecta.body import Body

        b = Body.default(name) if isinstance(body, str) else body
        g = b.gravity_model("polyhedron")
        p3 = np.column_stack([pts_body, np.zeros(len(pts_body))])
        a = g.acceleration(p3)[:, :2]
        inside = b.is_inside(p3)
        info["mu_m3_s2"] = b.mu
        info["body_radius_m"] = float(b.shape.max_radius)
    if include_centrifugal:
        a = a + consts.spin_rate**2 * pts_body
    return a, inside, info


#: Fewest machining steps the surface relief may span; below, rounding flattens the table.
MIN_MACHINING_STEPS = 20


def design_table(
    body: str | Any = "bennu",
    *,
    gravity: str = "point_mass",
    scale: float = 500.0,
    time_scale: float = 1500.0,
    size_m: float = 2.4,
    resolution_m: float = 0.01,
    max_slope_deg: float = 20.0,
    machining_m: float = 2e-6,
    g: float = G_EARTH,
    include_centrifugal: bool = False,
    base_thickness_m: float = 0.02,
) -> TableDesign:
    """Design a table surface reproducing the scaled planar gravity of ``body``'s equatorial plane.

    Parameters
    ----------
    body : str or Body
        Body name (cited constants) or an ``ejecta.body.Body`` (polyhedron gravity).
    gravity : {"point_mass", "polyhedron"}
        ``"polyhedron"`` uses the equatorial slice (z = 0) of the constant-density polyhedron.
    scale : float [body m per table m]
        Length scale ``L``.
    time_scale : float [body s per table s]
        Time scale ``T``; table accelerations are ``a_body T^2 / L``.
    size_m : float [m]
        Edge of the square table (centred on the body's centre of mass).
    resolution_m : float [m]
        Grid spacing of the height map.
    max_slope_deg : float [deg]
        Slopes are clipped here (air bearings and machining limit them).
    machining_m : float [m]
        Height rounding (machining resolution); 0 for none.
    g : float [m/s^2]
        Local gravity at the table.
    include_centrifugal : bool
        Build the body-frame centrifugal term into the surface (then only Coriolis is missing).
    base_thickness_m : float [m]
        Solid below the lowest point in the STL.

    Returns
    -------
    TableDesign
    """
    for nm, val in (
        ("scale", scale),
        ("time_scale", time_scale),
        ("size_m", size_m),
        ("resolution_m", resolution_m),
        ("g", g),
    ):
        if not (np.isfinite(val) and val > 0):
            raise ValueError(f"{nm} must be > 0, got {val}")
    if not 0.0 < max_slope_deg < 45.0:
        raise ValueError(f"max_slope_deg must be in (0, 45) deg, got {max_slope_deg}")
    if machining_m < 0:
        raise ValueError(f"machining_m must be >= 0 m, got {machining_m}")
    n = int(round(size_m / resolution_m)) + 1
    if n < 5 or n > 1201:
        raise ValueError(f"size_m / resolution_m gives {n} grid points; allowed 5..1201 per side")
    x = np.linspace(-0.5 * size_m, 0.5 * size_m, n)
    y = x.copy()
    X, Y = np.meshgrid(x, y)
    pts_body = np.column_stack([X.ravel(), Y.ravel()]) * scale
    a_body, inside, info = _target_field(body, gravity, pts_body, include_centrifugal)
    a_t = (a_body * time_scale**2 / scale).reshape(n, n, 2)
    inside = inside.reshape(n, n)
    a_mag = np.linalg.norm(a_t, axis=-1)
    k = exact_slope(a_mag, g)
    k_max = np.tan(np.radians(max_slope_deg))
    clipped = ~np.isfinite(k) | (k > k_max)
    k = np.where(clipped, k_max, k)
    with np.errstate(invalid="ignore", divide="ignore"):
        ahat = np.where(a_mag[..., None] > 0, a_t / a_mag[..., None], 0.0)
    s = -k[..., None] * ahat
    h = integrate_slope(s[..., 0], s[..., 1], x[1] - x[0])
    h_exact = h.copy()
    relief = float(h_exact.max() - h_exact.min())
    if machining_m > 0 and relief < MIN_MACHINING_STEPS * machining_m:
        # Rounded to the machining resolution such a surface is (nearly) a flat table.
        raise ValueError(
            f"the surface relief {relief:.3g} m is below {MIN_MACHINING_STEPS} machining steps "
            f"(machining_m = {machining_m:.3g} m): the machined table would be flat; use a "
            f"smaller scale (body metres per table metre, now {scale:.3g}) or a finer machining_m"
        )
    if machining_m > 0:
        h = np.round(h / machining_m) * machining_m
    # Small-slope design for comparison: grad h = -a_t / g.
    s_small = -a_t / g
    h_small = integrate_slope(s_small[..., 0], s_small[..., 1], x[1] - x[0])
    dx = x[1] - x[0]

    def static_err(hh: np.ndarray) -> np.ndarray:
        gy, gx = np.gradient(hh, dx)
        a = static_acceleration(np.stack([gx, gy], -1), g)
        return np.linalg.norm(a - a_t, axis=-1)

    valid = ~inside & ~clipped
    valid[[0, -1], :] = False
    valid[:, [0, -1]] = False
    rel = static_err(h)[valid] / np.maximum(a_mag[valid], 1e-300)
    rel_exact = static_err(h_exact)[valid] / np.maximum(a_mag[valid], 1e-300)
    rel_small = static_err(h_small)[valid] / np.maximum(a_mag[valid], 1e-300)
    w_table = info["spin_rate_rad_s"] * time_scale
    params = {
        "body": body if isinstance(body, str) else body.name,
        "gravity": gravity,
        "scale": scale,
        "time_scale": time_scale,
        "size_m": size_m,
        "resolution_m": float(dx),
        "max_slope_deg": max_slope_deg,
        "machining_m": machining_m,
        "g": g,
        "include_centrifugal": include_centrifugal,
        "base_thickness_m": base_thickness_m,
        **info,
        "spin_rate_table_rad_s": w_table,
    }
    pct = lambda v, q: float(np.percentile(v, q)) if v.size else float("nan")  # noqa: E731
    metrics = {
        "grid": [n, n],
        "height_range_m": float(h.max() - h.min()),
        "max_slope_deg": float(np.degrees(np.arctan(np.max(k)))),
        "clipped_fraction": float(np.mean(clipped & ~inside)),
        "inside_fraction": float(np.mean(inside)),
        "static_rel_err_median": pct(rel, 50),
        "static_rel_err_p95": pct(rel, 95),
        "static_rel_err_max": float(rel.max()) if rel.size else float("nan"),
        "static_rel_err_p95_before_machining": pct(rel_exact, 95),
        "small_slope_design_rel_err_p95": pct(rel_small, 95),
        "target_accel_max_m_s2": float(a_mag[valid].max()) if valid.any() else 0.0,
        "target_accel_min_m_s2": float(a_mag[valid].min()) if valid.any() else 0.0,
        "machining_slope_err_bound": machining_m / float(dx),
        "coriolis_note": (
            "a static table cannot give the Coriolis term 2 w x v of the rotating body frame: "
            f"w_table = {w_table:.3g} rad/s; relative error ~ 2 w_table |v| / |a| along a path "
            "(see the puck simulation's coriolis_ratio)"
        ),
    }
    return TableDesign(x, y, h, a_t, inside, params, metrics)

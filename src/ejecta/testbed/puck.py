"""Puck simulation on the contoured table and comparison with the orbits it stands for.

The puck is a 3-DOF rigid body (x, y, yaw) on a frictionless air bearing following the exact
surface dynamics (eq. (1) of :mod:`ejecta.testbed.table`), with optional residual friction
(Coulomb ``mu g`` and viscous), a table tilt (levelling) error, and an optional planar thruster
layout (an :class:`ejecta.thrusters.ThrusterSet` whose thrusters lie in the table plane) that
tracks the reference with a PD law and minimum-fuel allocation.

The reference is the real scaled motion: in the inertial frame in the body's rotating field
(``include_centrifugal=False`` designs) or in the body frame with centrifugal and Coriolis terms
(``include_centrifugal=True``), integrated with the same scaled field (point mass: analytic;
polyhedron: bicubic interpolant of the sampled slice). The similarity error is the distance between
the puck and the reference over time, in table metres and relative to the reference's radius.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp
from scipy.interpolate import RectBivariateSpline
from scipy.optimize import fsolve

from ejecta.testbed.table import TableDesign

CASES = ("hop", "orbit", "intercept")


class ScaledField:
    """Scaled planar target acceleration on the table, body frame [m/s^2 at table scale]."""

    def __init__(self, design: TableDesign) -> None:
        self.design = design
        p = design.params
        self.point_mass = p["gravity"] == "point_mass"
        self.mu_t = p["mu_m3_s2"] * p["time_scale"] ** 2 / p["scale"] ** 3
        self.r_body_t = p["body_radius_m"] / p["scale"]
        self.w = float(p["spin_rate_table_rad_s"])
        self.centrifugal = bool(p["include_centrifugal"])
        if not self.point_mass:
            self._ax = RectBivariateSpline(design.y, design.x, design.a_target[..., 0])
            self._ay = RectBivariateSpline(design.y, design.x, design.a_target[..., 1])

    def gravity_body(self, r: np.ndarray) -> np.ndarray:
        """Gravity only (no centrifugal) at body-frame table point ``r`` (2,)."""
        if self.point_mass:
            d = max(float(np.hypot(r[0], r[1])), self.r_body_t)
            return -self.mu_t * r / d**3
        a = np.array([self._ax.ev(r[1], r[0]), self._ay.ev(r[1], r[0])])
        if self.centrifugal:
            a = a - self.w**2 * r
        return a


@dataclass
class PuckResult:
    """Puck vs reference time histories and similarity metrics."""

    case: str
    history: pd.DataFrame
    metrics: dict[str, Any]


def _rot(th: float) -> np.ndarray:
    c, s = np.cos(th), np.sin(th)
    return np.array([[c, -s], [s, c]])


def _reference_rhs(field: ScaledField) -> Callable[[float, np.ndarray], np.ndarray]:
    """Right-hand side of the scaled orbital motion the table imitates (reference_trajectory)."""
    w = field.w

    def rhs(tt: float, y: np.ndarray) -> np.ndarray:
        r, v = y[:2], y[2:]
        if field.centrifugal:
            a = field.gravity_body(r) + w * w * r + 2.0 * w * np.array([v[1], -v[0]])
        elif field.point_mass or w == 0.0:
            a = field.gravity_body(r)
        else:
            rot = _rot(w * tt)
            a = rot @ field.gravity_body(rot.T @ r)
        return np.concatenate([v, a])

    return rhs


def reference_trajectory(
    field: ScaledField, r0: np.ndarray, v0: np.ndarray, t: np.ndarray, rtol: float = 1e-10
) -> np.ndarray:
    """Reference (T, 4) [x, y, vx, vy] in the table's (body-fixed at t = 0) axes.

    Body-frame dynamics ``a = g(r) + w^2 r - 2 w x v`` when the table has the centrifugal term
    built in; otherwise the inertial motion in the rotating field, expressed in inertial axes
    (for a point mass the two coincide with the static field).
    """
    sol = solve_ivp(
        _reference_rhs(field),
        (t[0], t[-1]),
        np.concatenate([r0, v0]),
        t_eval=t,
        method="DOP853",
        rtol=rtol,
        atol=1e-12,
    )
    out = np.full((t.size, 4), np.nan)
    out[: sol.y.shape[1]] = sol.y.T
    return out


def planar_ring_layout(n: int = 6, radius: float = 0.1, max_thrust: float = 0.05) -> Any:
    """Planar puck layout: ``n`` (even, >= 4) tangential thrusters on a ring, alternating spin
    sense. Equal thrusts are a strictly positive null vector, so the set positively spans the
    planar wrench space (x, y force and yaw torque)."""
    from ejecta.thrusters import ThrusterSet

    if n < 4 or n % 2:
        raise ValueError(f"n must be even and >= 4, got {n}")
    phi = 2 * np.pi * np.arange(n) / n
    pos = radius * np.column_stack([np.cos(phi), np.sin(phi), np.zeros(n)])
    sgn = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    dirs = sgn[:, None] * np.column_stack([-np.sin(phi), np.cos(phi), np.zeros(n)])
    return ThrusterSet(pos, dirs, max_thrust, radius, name=f"puck_ring{n}")


def planar_columns(layout: Any) -> np.ndarray:
    """(3, N) planar wrench columns [u_x; u_y; (r x u)_z] of a thruster set in the table plane."""
    u = layout.directions
    r = layout.positions
    return np.vstack([u[:, 0], u[:, 1], r[:, 0] * u[:, 1] - r[:, 1] * u[:, 0]])


def simulate_puck(
    design: TableDesign,
    r0: np.ndarray,
    v0: np.ndarray,
    t: np.ndarray,
    *,
    mu_friction: float = 0.0,
    viscous_per_s: float = 0.0,
    tilt_rad: tuple[float, float] = (0.0, 0.0),
    thrusters: Any | None = None,
    mass_kg: float = 1.0,
    inertia_kg_m2: float = 0.01,
    reference: np.ndarray | None = None,
    bandwidth_rad_s: float = 2.0,
    rtol: float = 1e-8,
) -> np.ndarray:
    """Integrate the puck (T, 6) [x, y, yaw, vx, vy, yaw_rate] on the machined surface.

    Parameters
    ----------
    design : TableDesign
    r0, v0 : (2,) [m, m/s]
    t : (T,) [s]
        Output times (table time).
    mu_friction : float
        Residual Coulomb friction coefficient (force ``mu m g`` against the velocity).
    viscous_per_s : float [1/s]
        Residual viscous drag ``-c v``.
    tilt_rad : (2,) [rad]
        Table levelling error about y and x: adds ``-g (tilt_x, tilt_y)``.
    thrusters : ThrusterSet, optional
        Planar layout (positions and directions in the plane); with ``reference`` (T, 4) given,
        a PD law (``bandwidth_rad_s``, damping 0.9) tracks it through a minimum-fuel allocation
        (:func:`ejecta.core.thrusters.lp_box`), yaw held at 0.
    """
    g = design.g
    tilt = np.asarray(tilt_rad, dtype=float)
    use_thr = thrusters is not None and reference is not None
    if use_thr:
        from ejecta.core.thrusters import lp_box

        P = planar_columns(thrusters)
        fmax = thrusters.max_thrust
        cols = P * fmax[None, :]
        t_ref = t

    def thrust_accel(tt: float, y: np.ndarray) -> tuple[np.ndarray, float]:
        if not use_thr:
            return np.zeros(2), 0.0
        ref = np.array([np.interp(tt, t_ref, reference[:, k]) for k in range(4)])
        wn, zeta = bandwidth_rad_s, 0.9
        a_cmd = wn * wn * (ref[:2] - y[:2]) + 2 * zeta * wn * (ref[2:] - y[3:5])
        m_cmd = inertia_kg_m2 * (-wn * wn * y[2] - 2 * zeta * wn * y[5])
        R = _rot(y[2])
        f_body = R.T @ (mass_kg * a_cmd)
        w = np.array([f_body[0], f_body[1], m_cmd])
        n = cols.shape[1]
        c = np.concatenate([fmax, [1e4 * n * float(fmax.max())]])
        a_eq = np.hstack([cols, w[:, None]])
        x, st = lp_box(c, a_eq, w, np.ones(n + 1), 50 * (n + 4))
        frac = x[:n] if st == 0 else np.zeros(n)
        wr = cols @ frac
        return (R @ wr[:2]) / mass_kg, wr[2] / inertia_kg_m2

    def rhs(tt: float, y: np.ndarray) -> np.ndarray:
        r, v = y[:2], y[3:5]
        a = design.puck_acceleration(r, v)[0] - g * tilt
        sp = float(np.hypot(v[0], v[1]))
        if mu_friction > 0 and sp > 1e-9:
            a = a - mu_friction * g * v / sp
        a = a - viscous_per_s * v
        at, alpha = thrust_accel(tt, y)
        return np.array([v[0], v[1], y[5], a[0] + at[0], a[1] + at[1], alpha])

    y0 = np.array([r0[0], r0[1], 0.0, v0[0], v0[1], 0.0])
    sol = solve_ivp(rhs, (t[0], t[-1]), y0, t_eval=t, method="DOP853", rtol=rtol, atol=1e-12)
    out = np.full((t.size, 6), np.nan)
    out[: sol.y.shape[1]] = sol.y.T
    return out


def landing_time(field: ScaledField, r0: np.ndarray, v0: np.ndarray) -> float:
    """Time [table s] at which the reference path from (r0, v0) descends to the body radius.

    The hop ends there: past it the reference would fly through the body (the point-mass field
    is clamped inside it), which is not a trajectory the table can show.

    Raises
    ------
    ValueError
        If the path does not come back to the body radius within 5 local circular periods.
    """
    R = field.r_body_t
    a = np.linalg.norm(field.gravity_body(r0))
    period = 2 * np.pi * np.linalg.norm(r0) / np.sqrt(a * np.linalg.norm(r0))

    def down(tt: float, y: np.ndarray) -> float:
        return float(np.hypot(y[0], y[1]) - R)

    down.terminal = True  # type: ignore[attr-defined]
    down.direction = -1.0  # type: ignore[attr-defined]
    sol = solve_ivp(
        _reference_rhs(field),
        (0.0, 5.0 * period),
        np.concatenate([r0, v0]),
        events=down,
        rtol=1e-10,
        atol=1e-12,
    )
    if not sol.t_events[0].size:
        raise ValueError("the hop does not land within 5 periods: not a hop")
    return float(sol.t_events[0][0])


def case_initial_conditions(
    field: ScaledField, case: str, n_periods: float = 1.0
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray | None]:
    """Initial state, duration and (intercept) target for a standard case, table units.

    ``orbit``: circular orbit at 2 body radii (speed from the local field), ``n_periods``
    revolutions. ``hop``: from 1.05 body radii, 45 deg elevation at 0.6 of the local circular
    speed, until it lands (returns to the body radius, :func:`landing_time`). ``intercept``:
    from (2 R, 0) to the point 2.2 R at 100 deg, in a quarter of the 2 R orbit period (initial
    velocity by shooting on the reference).
    """
    R = field.r_body_t
    if case not in CASES:
        raise ValueError(f"case must be one of {CASES}, got {case!r}")
    if case == "orbit":
        r0 = np.array([2.0 * R, 0.0])
        a = np.linalg.norm(field.gravity_body(r0))
        vc = np.sqrt(a * 2.0 * R)
        if field.centrifugal:
            vc -= field.w * 2.0 * R  # prograde orbit seen in the rotating frame
        return r0, np.array([0.0, vc]), n_periods * 2 * np.pi * 2.0 * R / np.sqrt(a * 2 * R), None
    if case == "hop":
        r0 = np.array([1.05 * R, 0.0])
        a = np.linalg.norm(field.gravity_body(r0))
        v = 0.6 * np.sqrt(a * 1.05 * R)
        el = np.radians(45.0)
        v0 = v * np.array([np.sin(el), np.cos(el)])
        return r0, v0, landing_time(field, r0, v0), None
    r0 = np.array([2.0 * R, 0.0])
    a = np.linalg.norm(field.gravity_body(r0))
    T = 2 * np.pi * 2.0 * R / np.sqrt(a * 2 * R)
    ang = np.radians(100.0)
    target = 2.2 * R * np.array([np.cos(ang), np.sin(ang)])
    return r0, np.array([0.0, np.sqrt(a * 2 * R)]), 0.25 * T, target


def run_case(
    design: TableDesign,
    case: str = "orbit",
    *,
    n_out: int = 400,
    thrusters: Any | None = None,
    duration_factor: float = 1.0,
    **puck_options: Any,
) -> PuckResult:
    """Fly a standard case on the table and compare with the scaled orbital trajectory.

    ``duration_factor`` scales the hop / orbit duration (not the intercept's fixed arrival time);
    ``puck_options`` go to :func:`simulate_puck`.

    Returns the histories (table units: t_s, puck and reference x, y, error) and metrics:
    ``err_max_m``, ``err_final_m``, ``err_rms_m``, the same relative to the reference's mean
    radius (``rel_err_*``), ``coriolis_ratio_max`` (|2 w v| / |a| along the reference: what a
    static table cannot give) and ``curvature_ratio_max`` (|v^T H v| / g along the puck path).
    """
    field = ScaledField(design)
    r0, v0, t_end, target = case_initial_conditions(field, case)
    if not duration_factor > 0:
        raise ValueError(f"duration_factor must be > 0, got {duration_factor}")
    if case == "hop" and duration_factor > 1.0:
        raise ValueError(
            f"duration_factor must be <= 1 for the hop (it ends when it lands), "
            f"got {duration_factor}"
        )
    if target is None:
        t_end *= duration_factor
    t = np.linspace(0.0, t_end, n_out)
    if target is not None:

        def miss(vv: np.ndarray) -> np.ndarray:
            return (
                reference_trajectory(field, r0, vv, np.array([0.0, t_end]), 1e-10)[-1, :2] - target
            )

        v0 = fsolve(miss, v0, xtol=1e-10)
    ref = reference_trajectory(field, r0, v0, t)
    half = 0.5 * min(design.x[-1] - design.x[0], design.y[-1] - design.y[0])
    reach = float(np.nanmax(np.abs(ref[:, :2])))
    if reach > half:
        raise ValueError(
            f"case {case!r} does not fit the table: the reference reaches |x|, |y| = {reach:.3f} m "
            f"but the table half-size is {half:.3f} m; enlarge size_m or increase scale"
        )
    puck = simulate_puck(
        design,
        r0,
        v0,
        t,
        thrusters=thrusters,
        reference=ref if thrusters is not None else None,
        **puck_options,
    )
    err = np.linalg.norm(puck[:, :2] - ref[:, :2], axis=1)
    rad = np.linalg.norm(ref[:, :2], axis=1)
    scale = float(np.nanmean(rad))
    a_ref = np.array([np.linalg.norm(field.gravity_body(r)) for r in ref[:, :2]])
    vmag = np.linalg.norm(ref[:, 2:], axis=1)
    # Coriolis is what the static table misses in the body frame; in the inertial frame it
    # misses the rotation of a non-axisymmetric field instead (none for a point mass).
    cor = 2.0 * abs(field.w) * vmag / np.maximum(a_ref, 1e-300) if field.centrifugal else 0 * vmag
    _, _, hess = design.surface(puck[:, :2])
    q = np.abs(np.einsum("ni,nij,nj->n", puck[:, 3:5], hess, puck[:, 3:5])) / design.g
    ok = np.isfinite(err)
    hist = pd.DataFrame(
        {
            "t_s": t,
            "x_puck_m": puck[:, 0],
            "y_puck_m": puck[:, 1],
            "yaw_rad": puck[:, 2],
            "x_ref_m": ref[:, 0],
            "y_ref_m": ref[:, 1],
            "err_m": err,
            "rel_err": err / scale,
        }
    )
    metrics: dict[str, Any] = {
        "case": case,
        "duration_table_s": float(t_end),
        "duration_body_s": float(t_end * design.params["time_scale"]),
        "err_max_m": float(np.nanmax(err)),
        "err_final_m": float(err[ok][-1]),
        "err_rms_m": float(np.sqrt(np.nanmean(err**2))),
        "rel_err_max": float(np.nanmax(err) / scale),
        "rel_err_final": float(err[ok][-1] / scale),
        "reference_mean_radius_m": scale,
        # The reference stays outside the body (the hop ends at its landing time).
        "min_radius_over_body": float(np.nanmin(rad) / field.r_body_t),
        "coriolis_ratio_max": float(np.nanmax(cor)),
        "body_rotation_during_case_deg": float(np.degrees(field.w * t_end)),
        "curvature_ratio_max": float(np.nanmax(q)),
        "thrusters": thrusters is not None,
    }
    if target is not None:
        metrics["miss_m"] = float(np.linalg.norm(puck[-1, :2] - target))
        metrics["reference_miss_m"] = float(np.linalg.norm(ref[-1, :2] - target))
    return PuckResult(case, hist, metrics)

"""Closed-loop 6-DOF time histories: PWM thrusters tracking a manoeuvre through a failure.

The paper's Figure 10 (lower half) shows time-history performance of a redundant layout. Here a
rigid nanospacecraft (free space, no gravity: the terminal manoeuvres last minutes, where Bennu's
~1e-5 m/s^2 differential gravity is a disturbance the loop rejects) follows a rest-to-rest
translation and slew on quintic profiles:

* controller: computed-torque PD on position (inertial) and attitude (quaternion error), giving a
  body force and torque command each control period (Wie 2008, Space Vehicle Dynamics and Control,
  2nd ed., section 7.3 quaternion feedback);
* allocation: any allocator of :data:`ejecta.thrusters.ALLOCATORS`;
* pulse-width modulation: thrust fraction -> on-time in each period, with a minimum impulse bit
  (on-times below ``MIB / F`` are rounded to 0 or to the minimum pulse, the rounding error carried
  into the next period, a sigma-delta modulator that keeps the average impulse right);
* failure: a thruster fails off at a period boundary and the allocator keeps using it until the
  failure is detected ``detection_delay_s`` later, then re-allocates without it;
* optional reaction wheels (three orthogonal, torque- and momentum-limited) take the attitude
  torque, leaving the thrusters the force and whatever torque the wheels cannot give.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import pandas as pd

from ejecta.core.thrusters import pwm_period
from ejecta.thrusters.allocation import G0, make_allocator
from ejecta.thrusters.config import FailureConfig, ManoeuvreConfig, SimulationConfig, WheelsConfig
from ejecta.thrusters.geometry import ThrusterSet

TRANSIENT_WINDOW_S = 20.0


def _quintic(t: float, t0: float, T: float) -> tuple[float, float, float]:
    tau = min(max((t - t0) / T, 0.0), 1.0)
    if tau <= 0.0 or tau >= 1.0:
        return (0.0 if tau <= 0.0 else 1.0), 0.0, 0.0
    s = tau**3 * (10 - 15 * tau + 6 * tau * tau)
    ds = 30 * tau**2 * (1 - tau) ** 2 / T
    dds = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2
    return s, ds, dds


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    w1, v1 = a[0], a[1:]
    w2, v2 = b[0], b[1:]
    return np.concatenate([[w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)])


def _dcm(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@dataclass
class SimResult:
    """Time history and summary of one closed-loop run."""

    allocator: str
    metrics: dict[str, Any]
    history: pd.DataFrame
    on_time: np.ndarray = field(repr=False)
    thrust_cmd: np.ndarray = field(repr=False)


def pwm_quantize(
    on_time: np.ndarray, carry: np.ndarray, t_min: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-impulse-bit PWM with error carry (sigma-delta).

    Parameters
    ----------
    on_time : (N,) [s]
        Desired on-times in the period ``dt``.
    carry : (N,) [s]
        On-time owed from earlier periods.
    t_min : (N,) [s]
        Minimum pulse (``MIB / F_max``).

    Returns
    -------
    actual, carry : (N,) [s]
        Commanded on-times (0, or in [t_min, dt]) and the new carry.
    """
    want = on_time + carry
    out = np.clip(want, 0.0, dt)
    small = out < t_min
    out = np.where(small, np.where(want >= 0.5 * t_min, t_min, 0.0), out)
    out = np.where(t_min > dt, 0.0, out)
    new_carry = np.clip(want - out, -t_min, np.maximum(t_min, 0.0))
    return out, new_carry


@dataclass(frozen=True)
class _Plant:
    """The rigid body and its thrusters as one run sees them (after the config's overrides)."""

    layout: ThrusterSet
    m: float  # [kg]
    J: np.ndarray  # (3, 3) [kg m^2]
    Jinv: np.ndarray
    W: np.ndarray  # (6, N) wrench matrix
    fmax: np.ndarray  # (N,) [N]
    t_min: np.ndarray  # (N,) minimum pulse [s]


def _plant(layout: ThrusterSet, cfg: SimulationConfig) -> _Plant:
    if cfg.max_thrust_n is not None:
        layout = replace(layout, max_thrust=np.full(layout.n, cfg.max_thrust_n))
    J = np.diag(cfg.inertia_kg_m2).astype(float)
    fmax = layout.max_thrust
    mib = (
        np.full(layout.n, cfg.min_impulse_bit_n_s)
        if cfg.min_impulse_bit_n_s is not None
        else layout.min_impulse_bit
    )
    return _Plant(
        layout, cfg.mass_kg, J, np.linalg.inv(J), layout.wrench_matrix(), fmax, mib / fmax
    )


@dataclass(frozen=True)
class _Reference:
    """The manoeuvre's reference at one instant: position, velocity, acceleration [m, m/s,
    m/s^2], attitude quaternion and slew rate and acceleration about ``axis`` [rad/s, rad/s^2]."""

    r: np.ndarray
    v: np.ndarray
    a: np.ndarray
    q: np.ndarray
    dth: float
    ddth: float


def _reference(
    man: ManoeuvreConfig, t: float, d_r: np.ndarray, axis: np.ndarray, theta_f: float
) -> _Reference:
    s, ds, dds = _quintic(t, man.start_s, man.duration_s)
    th, dth, ddth = theta_f * s, theta_f * ds, theta_f * dds
    q_ref = np.concatenate([[np.cos(0.5 * th)], axis * np.sin(0.5 * th)])
    return _Reference(d_r * s, d_r * ds, d_r * dds, q_ref, dth, ddth)


def _attitude_error(q_ref: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, float]:
    """Error quaternion q_ref^-1 q (scalar part >= 0) and its angle [deg]."""
    q_e = _qmul(np.concatenate([[q_ref[0]], -q_ref[1:]]), q)
    if q_e[0] < 0:
        q_e = -q_e
    return q_e, 2.0 * np.degrees(np.arccos(min(1.0, abs(q_e[0]))))


def _control(
    cfg: SimulationConfig,
    plant: _Plant,
    y: np.ndarray,
    ref: _Reference,
    q_e: np.ndarray,
    axis: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Computed-torque PD law: body force f_B [N] and torque l_B [N m] commands."""
    wp, wa, zeta = cfg.pos_bandwidth_rad_s, cfg.att_bandwidth_rad_s, cfg.damping
    r, v, q, w, hw = y[0:3], y[3:6], y[6:10], y[10:13], y[13:16]
    J = plant.J
    C_BN = _dcm(q).T
    f_B = plant.m * C_BN @ (ref.a + 2 * zeta * wp * (ref.v - v) + wp * wp * (ref.r - r))
    C_BR = _dcm(q_e).T
    w_ref_B = C_BR @ (axis * ref.dth)
    al_ref_B = C_BR @ (axis * ref.ddth)
    dtheta = 2.0 * q_e[1:]
    l_B = J @ (al_ref_B - 2 * zeta * wa * (w - w_ref_B) - wa * wa * dtheta) + np.cross(
        w, J @ w + hw
    )
    return f_B, l_B


def _wheel_torque(wheels: WheelsConfig, l_B: np.ndarray, hw: np.ndarray, dt: float) -> np.ndarray:
    """Torque on the reaction wheels [N m]: -L within the torque limit, zero on an axis whose
    momentum would pass its limit (0 without wheels)."""
    if not wheels.enabled:
        return np.zeros(3)
    # Wheel torque on the wheels is -L (the body gets +L), within torque and momentum.
    tau_w = np.clip(-l_B, -wheels.max_torque_n_m, wheels.max_torque_n_m)
    h_next = hw + tau_w * dt
    over = np.abs(h_next) > wheels.max_momentum_n_m_s
    return np.where(over, 0.0, tau_w)


_HISTORY_COLUMNS = [
    "t_s",
    "x_m",
    "y_m",
    "z_m",
    "x_ref_m",
    "y_ref_m",
    "z_ref_m",
    "pos_err_m",
    "att_err_deg",
    "wx_rad_s",
    "wy_rad_s",
    "wz_rad_s",
]


def _metrics(
    cfg: SimulationConfig,
    allocator: str,
    alloc_nominal: Any,
    hist: pd.DataFrame,
    on_hist: np.ndarray,
    fmax: np.ndarray,
    sat_count: int,
    failed_idx: int | None,
) -> dict[str, Any]:
    """Summary of one run (see :func:`simulate`)."""
    impulse = float(np.sum(on_hist * fmax[None, :]))
    metrics: dict[str, Any] = {
        "allocator": allocator,
        "pos_err_rms_m": float(np.sqrt(np.mean(hist.pos_err_m**2))),
        "pos_err_max_m": float(hist.pos_err_m.max()),
        "att_err_rms_deg": float(np.sqrt(np.mean(hist.att_err_deg**2))),
        "att_err_max_deg": float(hist.att_err_deg.max()),
        "final_pos_err_m": float(hist.pos_err_m.iloc[-1]),
        "final_att_err_deg": float(hist.att_err_deg.iloc[-1]),
        "total_impulse_n_s": impulse,
        "propellant_kg": impulse / (cfg.isp_s * G0),
        "firings": int(np.count_nonzero(on_hist > 0.0)),
        "saturated_periods": sat_count,
        "failed_thruster": failed_idx,
        "controllable_after_failure": None
        if failed_idx is None
        else alloc_nominal.with_failed(failed_idx).controllable,
    }
    if failed_idx is not None:
        metrics.update(_failure_transient(cfg.failure, hist))
    return metrics


def _failure_transient(fail: FailureConfig, hist: pd.DataFrame) -> dict[str, float]:
    """Largest errors in the 20 s after the failure and their excess over the 20 s before."""
    out: dict[str, float] = {}
    t_arr = hist.t_s.to_numpy()
    after = (t_arr >= fail.time_s) & (t_arr <= fail.time_s + TRANSIENT_WINDOW_S)
    before = (t_arr < fail.time_s) & (t_arr >= fail.time_s - TRANSIENT_WINDOW_S)
    for col, key in (("pos_err_m", "pos"), ("att_err_deg", "att")):
        a = float(hist[col][after].max()) if after.any() else 0.0
        b = float(hist[col][before].max()) if before.any() else 0.0
        unit = "m" if key == "pos" else "deg"
        out[f"transient_{key}_err_max_{unit}"] = a
        out[f"transient_{key}_err_excess_{unit}"] = a - b
    out["failure_time_s"] = fail.time_s
    out["detection_time_s"] = fail.time_s + fail.detection_delay_s
    return out


def simulate(
    layout: ThrusterSet, config: SimulationConfig | None = None, allocator: str = "lp"
) -> SimResult:
    """Run one closed-loop 6-DOF manoeuvre with ``allocator``.

    Parameters
    ----------
    layout : ThrusterSet
        Geometry of the thrusters; the config's ``max_thrust_n`` [N] and ``min_impulse_bit_n_s``
        [N s] override the layout's values when set (layouts are designed in units of 1 N).
    config : SimulationConfig, optional
    allocator : str
        Key of :data:`ejecta.thrusters.ALLOCATORS`.

    Returns
    -------
    SimResult
        ``metrics``: position error rms / max [m], attitude error rms / max [deg], total impulse
        [N s], propellant [kg], firings, and for a failure the transient (max errors within
        20 s after the failure minus the max in the 20 s before).
    """
    cfg = config or SimulationConfig()
    plant = _plant(layout, cfg)
    n = plant.layout.n
    fail = cfg.failure
    failed_idx: int | None = fail.thruster if isinstance(fail.thruster, int) else None
    if failed_idx is not None and failed_idx >= n:
        raise ValueError(
            f"failure.thruster must be in [0, {n - 1}] for this layout, got {failed_idx}"
        )
    dt = cfg.control_period_s
    steps = int(round(cfg.duration_s / dt))
    fmax = plant.fmax
    man = cfg.manoeuvre
    d_r = np.asarray(man.translation_m, dtype=float)
    axis = np.asarray(man.slew_axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    theta_f = np.radians(man.slew_deg)

    alloc_nominal = make_allocator(allocator, plant.layout)
    alloc = alloc_nominal
    detected = False
    y = np.zeros(16)
    y[6] = 1.0
    carry = np.zeros(n)
    rows = np.zeros((steps + 1, 12))
    on_hist = np.zeros((steps, n))
    cmd_hist = np.zeros((steps, n))
    sat_count = 0
    for k in range(steps + 1):
        t = k * dt
        ref = _reference(man, t, d_r, axis, theta_f)
        r, w = y[0:3], y[10:13]
        q_e, att_err = _attitude_error(ref.q, y[6:10])
        pos_err = float(np.linalg.norm(r - ref.r))
        rows[k, :] = [t, *r, *ref.r, pos_err, att_err, *w]
        if k == steps:
            break
        failed_now = fail.thruster is not None and t >= fail.time_s - 1e-12
        if failed_now and failed_idx is None:
            failed_idx = int(np.argmax(on_hist[:k].sum(axis=0) * fmax))
        if failed_now and not detected and t >= fail.time_s + fail.detection_delay_s - 1e-12:
            alloc = alloc_nominal.with_failed(failed_idx)
            detected = True
        f_B, l_B = _control(cfg, plant, y, ref, q_e, axis)
        tau_w = _wheel_torque(cfg.wheels, l_B, y[13:16], dt)
        res = alloc.allocate(np.concatenate([f_B, l_B + tau_w]))
        sat_count += int(res.scale < 1.0 - 1e-9)
        cmd_hist[k] = res.thrust
        on, carry = pwm_quantize(res.thrust / fmax * dt, carry, plant.t_min, dt)
        if failed_now:
            on[failed_idx] = 0.0
            carry[failed_idx] = 0.0
        on_hist[k] = on
        y = pwm_period(
            y, on, plant.W, fmax, dt, tau_w, plant.m, plant.J, plant.Jinv, cfg.max_step_s
        )

    hist = pd.DataFrame(rows, columns=_HISTORY_COLUMNS)
    metrics = _metrics(cfg, allocator, alloc_nominal, hist, on_hist, fmax, sat_count, failed_idx)
    return SimResult(allocator, metrics, hist, on_hist, cmd_hist)


def compare_allocators(
    layout: ThrusterSet, config: SimulationConfig | None = None
) -> dict[str, SimResult]:
    """Run the same manoeuvre with every allocator named in ``config.allocators``."""
    cfg = config or SimulationConfig()
    return {name: simulate(layout, cfg, name) for name in cfg.allocators}

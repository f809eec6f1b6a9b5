"""Simulated terminal approach and docking: closed-loop 6-DOF relative guidance (issue 15, item 3).

From the last mid-course re-plan (a few hundred metres to a few kilometres of range) to contact,
in the caller's gravity field, with the thrusters room's layout, allocator and PWM. Truth moves
the world and judges the contact; every decision uses the on-board estimate.

Public API (all keyword-only)::

    simulate_terminal(*, t0_s, craft_true, craft_est, craft_cov, target_true_fn, target_est,
                      target_cov, spin_axis_true, spin_rate_rad_s, mass, cfg, accel_fn, rng,
                      attitude0=None, cross_cov=None) -> TerminalResult
    simulate_docking(*, t0_s, craft_true, craft_est, craft_cov, target_true_fn, target_est,
                     target_cov, port_axis, mass, cfg, accel_fn, rng, attitude0=None,
                     cross_cov=None)
                     -> TerminalResult

* ``t0_s`` [s]: start time (the last mid-course re-plan); ``craft_true`` (6,) inertial truth
  [m, m/s]; ``craft_est`` / ``craft_cov`` (6,) / (6, 6): the craft's own estimate;
  ``target_est`` / ``target_cov``: the target's (particle's or mothership's) estimate; the
  relative filter starts from ``target_est - craft_est`` with covariance
  ``target_cov + craft_cov - cross_cov - cross_cov^T``; ``cross_cov`` (6, 6), optional, is
  ``E[(target error)(craft error)^T]`` from a joint filter (default 0: independent errors).
* ``target_true_fn(t) -> (6,)``: inertial truth of the target, used only to move the world and
  make measurements; when it also accepts an array of times (returning (T, 6), as
  ``Trajectory.state_at`` does) it is called once on the ``gravity_step_s`` grid of
  ``[t0_s, t0_s + max_duration_s]``, otherwise once per grid time. ``accel_fn(t, r_N (3,)) ->
  (3,)``: gravity (+ perturbations) [m/s^2]; see ``cfg.differential_gravity`` for how often
  it is called (2 calls per run by default, none with ``cfg.point_mass_gm_m3_s2``).
* ``spin_axis_true`` (3,), ``spin_rate_rad_s``: the particle's true spin (truth; judges the
  alignment and gives the estimated axis through the stated error model).
* ``port_axis`` (3,): outward axis of the mothership's docking port (a cooperative target that
  tells its attitude: known exactly); the craft approaches along it.
* ``mass``: :class:`CraftMass` at ``t0_s`` (dry + propellant + sample). ``rng``: numpy Generator.
* ``attitude0`` (7,), optional: craft quaternion q_NB (scalar first) and body rate [rad/s] at
  ``t0_s``; default: already pointed at the reference attitude (it slewed during the coast), at
  rest.

Models (every figure a :class:`TerminalConfig` field; defaults and sources there):

* **Craft**: rigid body, mass from :class:`CraftMass`, principal inertia ``inertia_kg_m2``;
  translation in the inertial frame: the target moves on its truth, the craft feels the
  target's acceleration (from that truth) plus the craft-minus-target gravity, either
  ``accel_fn`` at both bodies sampled every ``gravity_step_s`` (``differential_gravity =
  "field"``) or, by default, the point-mass difference with GM fitted to ``accel_fn`` at the
  target at ``t0_s`` (error: the non-spherical part of the field's difference between the two
  bodies, ~1% of the differential gravity at 600 m from Bennu); attitude by Euler's equations.
* **Sensing**: camera bearing every control period (Gaussian angle ``bearing_sigma_rad`` per
  perpendicular axis, attitude known from a star tracker, far better than the bearing noise) to
  the particle's photocentre, offset from its centre by a constant Gaussian
  ``centroid_sigma_m`` per axis (irregular, partly lit rock; none for the mothership's port);
  laser range inside ``range_max_m`` with ``sqrt(range_sigma_m^2 + (range_sigma_frac rho)^2)``.
* **Estimator**: 6-state relative EKF, predicted with the commanded thrust and the on-board
  model of the differential gravity (the same model kind at the *estimated* positions; the
  craft's own navigation error held at its hand-over value ``craft_est - craft_true``); white
  acceleration noise ``accel_sigma_m_s2`` plus ``thrust_sigma_frac`` of the commanded
  acceleration. Far out the bearings alone leave the range poorly observed; the rangefinder
  fixes it inside ``range_max_m``.
* **Spin axis**: estimated once (light curve / optical flow before the terminal phase) as the
  true axis tilted by a 2-D Gaussian of ``spin_axis_sigma_deg`` per axis (Rayleigh-distributed
  angle); the grappler axis (body +z) is aligned with the estimated axis, the craft approaching
  from the side it is on.
* **Guidance**: ZEM/ZEV feedback ``a = 6 ZEM / t_go^2 - 2 ZEV / t_go`` with the on-board
  differential gravity (Ebrahimi, Bahrami & Roshanian 2008, Acta Astronautica 62, 556-562; Guo,
  Hawkins & Wie 2013, JGCD 36(3), 810-820), on the estimate only. Leg 1 flies to a gate
  ``gate_distance_m`` out on the estimated axis; its
  time-to-go is chosen on the estimate by :func:`choose_tgo` (open-loop Delta-v plus
  ``time_weight_m_s_per_s`` per second, peak acceleration within ``accel_fraction`` of the
  worst-direction capability) and pushed back (at most ``MAX_REPLANS`` times) when the estimate
  moves so that the remaining arc would need more; it arrives at the gate at the glideslope's
  speed there. Leg 2 flies along the axis with the time-to-go from the estimated axial distance
  ``D`` beyond the contact plane along the exponential glideslope ``v(D) = closing_speed_m_s +
  glideslope_rate_s max(0, D - glideslope_final_m)`` (Hablani, Tapper & Dana-Bashian 2002, JGCD
  25(2), 248-260), the last ``glideslope_final_m`` at the commanded closing speed, to contact
  (``contact_distance_m`` between the craft's centre of mass and the target's centre along the
  grappler axis); guidance is off for the last ``coast_time_s``.
  Control period ``control_period_s``, or ``far_control_period_s`` while the estimated range
  exceeds ``far_range_m`` (attitude bandwidth then capped at ``ATT_BANDWIDTH_PERIOD / period``).
* **Attitude**: PD on the quaternion error (bandwidth ``att_bandwidth_rad_s``, damping
  ``att_damping``) plus the gyroscopic term (Wie 2008, sec. 7.3), by the same thrusters.
* **Actuation**: ``ejecta.thrusters`` layout (``load_default_layout`` / ``load_layout``) at
  ``max_thrust_n`` per thruster with true thrusts scaled by a per-run Gaussian
  ``thrust_sigma_frac``; allocation by the room's LP (``ejecta.core.thrusters.lp_box``, the
  :class:`~ejecta.thrusters.LPAllocator` formulation) or pinv + null vector; PWM at the control
  period with the minimum impulse bit and error carry. ``failed_thruster``: a thruster known to
  have failed (off, removed from the allocation).
* **Propellant**: mass flow of the open valves, ``mdot = F / (Isp g0)``; Delta-v reported as the
  ideal-rocket value of the propellant spent, ``Isp g0 ln(m0 / m1)`` summed per pulse piece, so
  ``propellant = m0 (1 - exp(-dv / (Isp g0)))`` (Tsiolkovsky with the mass history).

Contact state (truth, interpolated to the crossing of the contact plane): lateral offset of the
target's centre from the grappler axis, closing speed along the axis, angle between the grappler
axis and the TRUE spin axis (sign-free), and the relative spin about the grappler axis.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from ejecta.config import StrictModel
from ejecta.mission import terminal_args as tka
from ejecta.mission import terminal_kernels as tk
from ejecta.thrusters import (
    load_default_layout,
    load_layout,
    positive_null_vector,
)
from ejecta.thrusters.allocation import G0, LPAllocator
from ejecta.thrusters.geometry import CUBE_DIRECTIONS

StateFn = Callable[[float], np.ndarray]
#: The attitude loop's bandwidth is kept below this over the control period (sampled PD).
ATT_BANDWIDTH_PERIOD = 0.25
AccelFn = Callable[[float, np.ndarray], np.ndarray]


class TerminalConfig(StrictModel):
    """Terminal approach and docking (units in the names; sources of the defaults stated)."""

    # actuation (defaults: the thrusters room's SimulationConfig: 50 mN, 1e-4 N s, 60 s cold gas)
    layout: str = Field("default", description="'default' (ft9_best) or a shipped name / path")
    allocator: Literal["lp", "pinv_null"] = "lp"
    failed_thruster: int = Field(-1, ge=-1, description="index of a failed thruster; -1: none")
    max_thrust_n: float = Field(0.05, gt=0, le=10.0, description="per thruster [N]")
    min_impulse_bit_n_s: float = Field(1e-4, ge=0, description="minimum impulse bit [N s]")
    isp_s: float = Field(60.0, gt=0, le=500.0, description="specific impulse [s] (cold gas)")
    thrust_sigma_frac: float = Field(
        0.02, ge=0, le=0.5, description="1-sigma per-thruster thrust scale error (assumed)"
    )
    inertia_kg_m2: list[float] = Field(
        default=[0.016, 0.016, 0.016],
        min_length=3,
        max_length=3,
        description="principal inertia [kg m^2] (thrusters room default, 4 kg on a 0.1 m bus)",
    )
    # timing
    control_period_s: float = Field(2.0, gt=0, le=10.0, description="guidance/PWM period [s]")
    far_control_period_s: float = Field(
        10.0, gt=0, le=60.0, description="period while the estimated range > far_range_m [s]"
    )
    far_range_m: float = Field(30.0, ge=0, description="beyond: far_control_period_s [m]")
    gravity_step_s: float = Field(
        30.0, gt=0, le=300.0, description="field / target-truth sample interval [s]"
    )
    max_duration_s: float = Field(3600.0, gt=0, description="timeout [s]")
    # sensing and estimation
    bearing_sigma_rad: float = Field(
        5e-4,
        ge=0,
        le=0.1,
        description="camera bearing 1-sigma per axis [rad] (assumed: centroiding on a ~1 mrad "
        "pixel navigation camera; the brief's 0.1-1 mrad)",
    )
    range_sigma_m: float = Field(
        0.01, ge=0, description="laser range 1-sigma floor [m] (assumed, cm-class rangefinder)"
    )
    range_sigma_frac: float = Field(
        0.01, ge=0, le=0.5, description="range 1-sigma fraction of the range (assumed 1%)"
    )
    range_max_m: float = Field(
        100.0,
        ge=0,
        description="rangefinder reach on a cm-sized dark particle [m] (assumed); beyond it the "
        "camera's bearings alone",
    )
    centroid_sigma_m: float = Field(
        0.002,
        ge=0,
        description="photocentre-to-centre offset of an irregular, partly lit particle, 1-sigma "
        "per axis [m] (assumed ~10% of a 2 cm pebble; not applied to the mothership's port)",
    )
    accel_sigma_m_s2: float = Field(
        1e-6,
        ge=0,
        description="EKF white-acceleration noise (field-model error, unmodelled forces) [m/s^2]",
    )
    spin_axis_sigma_deg: float = Field(
        3.0,
        ge=0,
        le=45.0,
        description="spin-axis estimate error per perpendicular axis [deg] (light curve / optical "
        "flow, assumed; the mission's former align_sigma_deg)",
    )
    # guidance
    closing_speed_m_s: float = Field(
        0.005,
        gt=0,
        le=1.0,
        description="commanded at contact [m/s] (the mission's former approach_speed_m_s, inside "
        "the capture envelope's 0-0.02 m/s)",
    )
    gate_distance_m: float = Field(2.0, gt=0, description="leg-1 gate on the axis [m]")
    contact_distance_m: float = Field(0.3, gt=0, description="CoM to target centre [m]")
    coast_time_s: float = Field(5.0, ge=0, description="guidance off before contact [s]")
    glideslope_rate_s: float = Field(
        0.02,
        ge=0,
        le=1.0,
        description="leg-2 glideslope v(D) = closing_speed + k max(0, D - glideslope_final_m), "
        "D the distance beyond the contact plane [1/s] (Hablani et al. 2002's exponential "
        "approach; 0: constant closing speed from the gate)",
    )
    glideslope_final_m: float = Field(
        0.1, ge=0, description="last stretch flown at the constant closing speed [m]"
    )
    accel_fraction: float = Field(0.5, gt=0, le=1.0, description="of the worst-axis capability")
    time_weight_m_s_per_s: float = Field(
        3e-4, ge=0, description="leg-1 t_go choice: Delta-v worth one second [m/s / s]"
    )
    tgo_min_s: float = Field(30.0, gt=0, description="shortest leg-1 time-to-go [s]")
    miss_radius_m: float = Field(0.5, gt=0, description="lateral offset beyond which: miss [m]")
    att_bandwidth_rad_s: float = Field(0.2, gt=0, le=2.0)
    att_damping: float = Field(0.9, gt=0, le=3.0)
    # docking with the mothership (tolerance default: the mission's ReturnConfig 0.05 m)
    dock_closing_speed_m_s: float = Field(0.01, gt=0, le=1.0)
    dock_gate_distance_m: float = Field(5.0, gt=0)
    dock_contact_distance_m: float = Field(0.2, gt=0, description="craft CoM to port [m]")
    dock_tol_pos_m: float = Field(0.05, gt=0, description="lateral tolerance [m]")
    dock_tol_speed_m_s: float = Field(
        0.03, gt=0, description="closing speed tolerance [m/s] (assumed soft-dock latch)"
    )
    dock_tol_angle_deg: float = Field(5.0, gt=0, le=90.0)
    differential_gravity: Literal["point_mass", "field"] = Field(
        "point_mass",
        description="craft-minus-target gravity: 'field' samples accel_fn at both bodies every "
        "gravity_step_s (4 calls per chunk); 'point_mass' evaluates the point-mass difference "
        "every period (GM: point_mass_gm_m3_s2 or fitted to accel_fn, 2 calls per run)",
    )
    point_mass_gm_m3_s2: float | None = Field(
        None,
        gt=0,
        description="'point_mass' only: GM [m^3/s^2] (no accel_fn call at all); None: fitted "
        "to accel_fn's radial pull at the true (truth model) and estimated (on-board model) "
        "target position at t0_s, 2 calls per run",
    )
    record_history: bool = False

    @field_validator("inertia_kg_m2")
    @classmethod
    def _positive(cls, v: list[float]) -> list[float]:
        if min(v) <= 0:
            raise ValueError("principal inertias must be > 0 kg m^2")
        return v

    @model_validator(mode="after")
    def _periods(self) -> TerminalConfig:
        for name in ("control_period_s", "far_control_period_s"):
            ratio = self.gravity_step_s / getattr(self, name)
            if abs(ratio - round(ratio)) > 1e-9 or round(ratio) < 1:
                raise ValueError(
                    f"gravity_step_s ({self.gravity_step_s}) must be a whole multiple of "
                    f"{name} ({getattr(self, name)})"
                )
        return self


@dataclass
class CraftMass:
    """Mass budget of the daughter craft [kg]."""

    dry_kg: float
    propellant_kg: float
    sample_kg: float = 0.0

    def __post_init__(self) -> None:
        for name in ("dry_kg", "propellant_kg", "sample_kg"):
            val = float(getattr(self, name))
            if not np.isfinite(val) or val < 0 or (name == "dry_kg" and val <= 0):
                op = ">" if name == "dry_kg" else ">="
                raise ValueError(f"mass.{name} must be finite and {op} 0 kg, got {val}")
            setattr(self, name, val)

    @property
    def total_kg(self) -> float:
        """Dry + propellant + sample [kg]."""
        return self.dry_kg + self.propellant_kg + self.sample_kg


@dataclass
class TerminalResult:
    """Outcome of one terminal approach (or docking); see the module docstring."""

    reached: bool
    reason: str
    contact_offset_m: float
    closing_speed_m_s: float
    align_err_deg: float
    rel_spin_rad_s: float
    dv_m_s: float
    propellant_kg: float
    duration_s: float
    t_end_s: float
    craft_state_end: np.ndarray
    history: dict | None = None
    failed_thruster: int = -1
    n_alloc_fail: int = 0
    n_saturated: int = 0
    tgo_leg1_s: float = np.nan
    n_replans: int = 0
    n_steps: int = 0
    spin_axis_est: np.ndarray | None = None


def tsiolkovsky_propellant(m0_kg: float, dv_m_s: float, isp_s: float) -> float:
    """Propellant [kg] of an ideal burn ``dv`` from mass ``m0``: ``m0 (1 - exp(-dv / (Isp g0)))``.

    Tsiolkovsky's rocket equation with g0 = 9.80665 m/s^2 (the thrusters room's constant).
    """
    if not (np.isfinite(m0_kg) and m0_kg > 0):
        raise ValueError(f"m0_kg must be > 0 kg, got {m0_kg}")
    if not (np.isfinite(dv_m_s) and dv_m_s >= 0):
        raise ValueError(f"dv_m_s must be >= 0 m/s, got {dv_m_s}")
    if not (np.isfinite(isp_s) and isp_s > 0):
        raise ValueError(f"isp_s must be > 0 s, got {isp_s}")
    return float(m0_kg * (1.0 - np.exp(-dv_m_s / (isp_s * G0))))


# ----------------------------------------------------------------------------- actuation setup
@dataclass(frozen=True)
class _Actuation:
    """A layout's thrusters and allocator data (``f_true`` nominal: the run draws its own),
    the allocator kind (0: lp, 1: pinv_null), the worst-direction force capability [N] and the
    number of thrusters."""

    thrusters: tka.Thrusters
    kind: int
    force_cap_n: float
    n: int


_ACT_CACHE: dict[tuple, _Actuation] = {}


def _actuation(cfg: TerminalConfig) -> _Actuation:
    key = (cfg.layout, cfg.allocator, cfg.failed_thruster, cfg.max_thrust_n)
    if key in _ACT_CACHE:
        return _ACT_CACHE[key]
    try:
        layout = load_default_layout() if cfg.layout == "default" else load_layout(cfg.layout)
    except (KeyError, FileNotFoundError) as err:
        raise ValueError(f"cfg.layout: {err}") from None
    n = layout.n
    if cfg.failed_thruster >= n:
        raise ValueError(
            f"cfg.failed_thruster must be in [-1, {n - 1}] for layout {layout.name!r}, "
            f"got {cfg.failed_thruster}"
        )
    from dataclasses import replace

    layout = replace(layout, max_thrust=np.full(n, cfg.max_thrust_n))
    failed = None if cfg.failed_thruster < 0 else cfg.failed_thruster
    ref = LPAllocator(layout, failed)
    if not ref.controllable:
        raise ValueError(
            f"cfg.failed_thruster={cfg.failed_thruster}: layout {layout.name!r} is not 6-DOF "
            "controllable without it"
        )
    act_idx = np.asarray(ref.active, dtype=np.int64)
    a_act = np.ascontiguousarray(layout.normalized_columns()[:, act_idx])
    na = act_idx.size
    c_lp = np.concatenate([layout.max_thrust[act_idx] / layout.f_ref, [LPAllocator.penalty * na]])
    wscale = np.array([layout.f_ref] * 3 + [layout.f_ref * layout.bus_radius] * 3)
    pinv = np.ascontiguousarray(np.linalg.pinv(a_act))
    t, v = positive_null_vector(a_act)
    nullv = np.ascontiguousarray(v / np.max(v)) if t > 0 else np.ones(na)
    kind = 0 if cfg.allocator == "lp" else 1
    # worst-direction pure-force capability [N] over the 26 cube directions
    cap = np.inf
    for d in CUBE_DIRECTIONS:
        big = 100.0 * layout.f_ref
        wn = np.concatenate([big * d / wscale[:3], np.zeros(3)])
        _x, scale, ok = tk.allocate(
            wn, a_act, c_lp, pinv, nullv, kind, np.zeros(43), np.zeros(6 + na, dtype=np.int64)
        )
        if ok:
            cap = min(cap, big * scale)
    f_nom = layout.max_thrust.copy()
    thrusters = tka.Thrusters(
        np.ascontiguousarray(layout.wrench_matrix()), f_nom, f_nom, act_idx, a_act, wscale, c_lp,
        pinv, nullv,
    )  # fmt: skip
    act = _Actuation(
        thrusters=thrusters,
        kind=kind,
        force_cap_n=float(cap),
        n=n,
    )
    _ACT_CACHE[key] = act
    return act


# ----------------------------------------------------------------------------- helpers
def _vec(name: str, x: object, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != shape or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite array of shape {shape}, got {np.shape(x)}")
    return a.copy()


def _unit(name: str, x: object) -> np.ndarray:
    a = _vec(name, x, (3,))
    n = np.linalg.norm(a)
    if n < 1e-12:
        raise ValueError(f"{name} must be non-zero")
    return a / n


def _perp(u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ref = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(u, ref)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1)


def _dcm_to_quat(c: np.ndarray) -> np.ndarray:
    """Scalar-first quaternion of the rotation matrix ``c`` (Shepperd's method)."""
    tr = np.trace(c)
    k = int(np.argmax([tr, c[0, 0], c[1, 1], c[2, 2]]))
    if k == 0:
        w = 0.5 * np.sqrt(1 + tr)
        q = [
            w,
            (c[2, 1] - c[1, 2]) / (4 * w),
            (c[0, 2] - c[2, 0]) / (4 * w),
            (c[1, 0] - c[0, 1]) / (4 * w),
        ]
    elif k == 1:
        x = 0.5 * np.sqrt(1 + 2 * c[0, 0] - tr)
        q = [
            (c[2, 1] - c[1, 2]) / (4 * x),
            x,
            (c[0, 1] + c[1, 0]) / (4 * x),
            (c[0, 2] + c[2, 0]) / (4 * x),
        ]
    elif k == 2:
        y = 0.5 * np.sqrt(1 + 2 * c[1, 1] - tr)
        q = [
            (c[0, 2] - c[2, 0]) / (4 * y),
            (c[0, 1] + c[1, 0]) / (4 * y),
            y,
            (c[1, 2] + c[2, 1]) / (4 * y),
        ]
    else:
        z = 0.5 * np.sqrt(1 + 2 * c[2, 2] - tr)
        q = [
            (c[1, 0] - c[0, 1]) / (4 * z),
            (c[0, 2] + c[2, 0]) / (4 * z),
            (c[1, 2] + c[2, 1]) / (4 * z),
            z,
        ]
    q = np.asarray(q)
    return q / np.linalg.norm(q) * (1.0 if q[0] >= 0 else -1.0)


def _pointing_quat(z_N: np.ndarray) -> np.ndarray:
    """q_NB whose body +z is the inertial unit vector ``z_N``."""
    x, y = _perp(z_N)
    return _dcm_to_quat(np.column_stack((x, y, z_N)))


def _tilt(axis: np.ndarray, sigma_rad: float, rng: np.random.Generator) -> np.ndarray:
    """``axis`` tilted by a 2-D Gaussian (``sigma_rad`` per perpendicular axis)."""
    e1, e2 = _perp(axis)
    g = rng.standard_normal(2) * sigma_rad
    ang = float(np.hypot(g[0], g[1]))
    if ang == 0.0:
        return axis.copy()
    d = (g[0] * e1 + g[1] * e2) / ang
    return np.cos(ang) * axis + np.sin(ang) * d


def _state(name: str, fn: StateFn, t: float) -> np.ndarray:
    return _vec(f"{name}({t})", fn(t), (6,))


def _sample_target(fn: StateFn, times: np.ndarray) -> np.ndarray | None:
    """``fn`` on all of ``times`` in one call when it accepts an array (returning (T, 6));
    ``None`` when it does not (then it is called per sample)."""
    try:
        out = np.asarray(fn(times), dtype=float)
    except Exception:  # noqa: BLE001 - a scalar-only function: fall back to per-sample calls
        return None
    if out.shape != (times.size, 6) or not np.all(np.isfinite(out)):
        return None
    return out


_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


def choose_tgo(
    p: np.ndarray,
    u: np.ndarray,
    p_f: np.ndarray,
    u_f: np.ndarray,
    a_max: float,
    tgo_min: float,
    tgo_max: float,
    time_weight: float,
    n_grid: int = 64,
    gd: np.ndarray | None = None,
) -> float:
    """Leg-1 time-to-go [s]: open-loop ZEM/ZEV Delta-v plus ``time_weight`` per second, minimal
    over a log grid in [tgo_min, tgo_max] among the arcs whose peak acceleration is within
    ``a_max`` (the shortest-peak arc if none is).

    Without gravity the ZEM/ZEV (energy-optimal) acceleration is linear in time,
    ``a(tau) = c0 + c1 tau`` with ``c0 = 6 ZEM/T^2 - 2 ZEV/T`` and ``c1 = 6 ZEV/T^2 - 12 ZEM/T^3``,
    so its Delta-v ``int |a|`` is a 16-point Gauss-Legendre sum and its peak is at an end. ``gd``
    (3,): a constant relative gravity [m/s^2] in the ZEM / ZEV (default 0).
    """
    if tgo_max <= tgo_min:
        return float(tgo_min)
    g = np.zeros(3) if gd is None else np.asarray(gd, dtype=float)
    T = np.geomspace(tgo_min, tgo_max, n_grid)[:, None]
    zem = p_f[None] - (p[None] + u[None] * T + 0.5 * g[None] * T**2)
    zev = u_f[None] - (u[None] + g[None] * T)
    c0 = 6 * zem / T**2 - 2 * zev / T
    c1 = 6 * zev / T**2 - 12 * zem / T**3
    tau = 0.5 * T * (_GL_X[None] + 1.0)  # (G, 16)
    a = c0[:, None, :] + c1[:, None, :] * tau[:, :, None]
    dv = 0.5 * T[:, 0] * np.sum(_GL_W[None] * np.linalg.norm(a, axis=2), axis=1)
    peak = np.maximum(np.linalg.norm(c0, axis=1), np.linalg.norm(c0 + c1 * T, axis=1))
    cost = dv + time_weight * T[:, 0]
    ok = peak <= a_max
    if not ok.any():
        return float(T[int(np.argmin(peak)), 0])
    return float(T[np.where(ok)[0][np.argmin(cost[ok])], 0])


def _fit_mu(accel_fn: AccelFn, t: float, r: np.ndarray) -> float:
    """GM [m^3/s^2] of the point mass whose radial pull at ``r`` equals the field's (0 in free
    space)."""
    a = np.asarray(accel_fn(t, r.copy()), dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"accel_fn must return a finite (3,) acceleration, got {a!r}")
    nr = float(np.linalg.norm(r))
    mu = -float(a @ r) / nr * nr**2
    if mu < 0:
        raise ValueError(
            "accel_fn does not pull towards the origin at the target; use "
            "cfg.differential_gravity = 'field'"
        )
    return mu


#: Feasibility re-plans of leg 1 allowed per run.
MAX_REPLANS = 3


# ----------------------------------------------------------------------------- the engine
def _run(
    *,
    kind: str,
    t0_s: float,
    craft_true: np.ndarray,
    craft_est: np.ndarray,
    craft_cov: np.ndarray,
    target_true_fn: StateFn,
    target_est: np.ndarray,
    target_cov: np.ndarray,
    axis_est: np.ndarray,
    axis_true: np.ndarray,
    spin_vec: np.ndarray,
    side_free: bool,
    centroid: bool,
    mass: CraftMass,
    cfg: TerminalConfig,
    accel_fn: AccelFn,
    rng: np.random.Generator,
    attitude0: np.ndarray | None,
    cross_cov: np.ndarray | None,
    closing: float,
    gate: float,
    contact: float,
) -> TerminalResult:
    """The closed loop of :func:`simulate_terminal` and :func:`simulate_docking` (``kind``):
    set up the estimate, attitude, gravity models and leg-1 timing, then fly the chunks."""
    act = _actuation(cfg)
    if mass.propellant_kg <= 0:
        return _failed(f"{kind} propellant exhausted", t0_s, 0.0, craft_true, act, cfg)
    xe, P = _relative_prior(target_est, target_cov, craft_est, craft_cov, cross_cov)
    side = 1.0
    if side_free and float(axis_est @ -xe[:3]) < 0:
        side = -1.0
    h = side * axis_est
    q_ref = _pointing_quat(-h)
    if attitude0 is None:
        q0, w0 = q_ref.copy(), np.zeros(3)
    else:
        q0 = attitude0[:4] / np.linalg.norm(attitude0[:4])
        w0 = attitude0[4:7].copy()
    grav = _gravity_models(cfg, accel_fn, t0_s, target_true_fn, target_est)
    gd0 = _onboard_gravity0(grav, accel_fn, t0_s, craft_est, target_est)
    legs = _plan_legs(cfg, act, mass, t0_s, xe, gd0, h, closing, gate, contact)
    prm = _parameters(cfg, legs, act, mass, grav, craft_est[:3] - craft_true[:3])
    f_nom = act.thrusters.f_nom
    f_true = f_nom * np.maximum(1.0 + cfg.thrust_sigma_frac * rng.standard_normal(act.n), 0.0)
    if cfg.failed_thruster >= 0:
        f_true[cfg.failed_thruster] = 0.0
    bias = cfg.centroid_sigma_m * rng.standard_normal(3) if centroid else np.zeros(3)
    thr = act.thrusters._replace(f_true=f_true)
    app = tka.Approach(
        np.asarray(cfg.inertia_kg_m2, dtype=float), q_ref, h, axis_true, spin_vec, bias
    )
    acc = np.zeros(tk.A_N)
    acc[tk.A_T] = t0_s
    acc[tk.A_DPREV] = np.nan
    st = tka.LoopState(
        y=np.concatenate((craft_true, q0, w0, [mass.total_kg])),
        xe=xe,
        P=P,
        carry=np.zeros(act.n),
        acc=acc,
        out=np.full(tk.O_N, np.nan),
        ws=np.zeros(43),
        wsi=np.zeros(6 + thr.a_act.shape[1], dtype=np.int64),
    )
    status, history = _fly_chunks(st, thr, app, prm, legs, grav, cfg, accel_fn, target_true_fn, rng)
    return _result(kind, status, st, legs, history, cfg, axis_est)


def _relative_prior(
    target_est: np.ndarray,
    target_cov: np.ndarray,
    craft_est: np.ndarray,
    craft_cov: np.ndarray,
    cross_cov: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """Relative estimate (target - craft) (6,) and its covariance (6, 6)."""
    xe = target_est - craft_est
    P = target_cov + craft_cov
    if cross_cov is not None:
        P = P - cross_cov - cross_cov.T
        P = 0.5 * (P + P.T)
        if np.min(np.linalg.eigvalsh(P)) < -1e-9 * max(1.0, float(np.max(np.abs(P)))):
            raise ValueError(
                "cross_cov makes the relative covariance target_cov + craft_cov - cross_cov - "
                "cross_cov^T indefinite"
            )
    return xe, P


@dataclass
class _Gravity:
    """The differential-gravity models (see ``TerminalConfig.differential_gravity``): point
    mass (``pm``) with GM [m^3/s^2] for the truth and the on-board model, or the caller's field
    sampled per chunk."""

    pm: bool
    mu_true: float = np.nan
    mu_est: float = np.nan


def _gravity_models(
    cfg: TerminalConfig,
    accel_fn: AccelFn,
    t0_s: float,
    target_true_fn: StateFn,
    target_est: np.ndarray,
) -> _Gravity:
    """The point-mass GMs, given or fitted to ``accel_fn`` at the target at ``t0_s`` (truth at
    the true position, the on-board model at the estimated one)."""
    if cfg.differential_gravity != "point_mass":
        return _Gravity(False)
    if cfg.point_mass_gm_m3_s2 is not None:
        return _Gravity(True, cfg.point_mass_gm_m3_s2, cfg.point_mass_gm_m3_s2)
    mu_true = _fit_mu(accel_fn, t0_s, _state("target_true_fn", target_true_fn, t0_s)[:3])
    return _Gravity(True, mu_true, _fit_mu(accel_fn, t0_s, target_est[:3]))


@dataclass
class _Legs:
    """Timing of the two legs and what leg 1's re-plan needs: the gate's relative position
    ``p_gate`` [m] and velocity ``u_gate`` [m/s], the acceleration cap ``a_cap`` [m/s^2]."""

    t0_s: float
    t1: float  # end of leg 1 [s]
    tgo2: float  # leg 2's planned duration [s]
    p_gate: np.ndarray
    u_gate: np.ndarray
    a_cap: float
    gate: float
    contact: float
    closing: float
    v_gate: float
    n_replan: int = 0

    @property
    def t2(self) -> float:
        """Planned contact [s]."""
        return self.t1 + self.tgo2


def _onboard_gravity0(
    grav: _Gravity,
    accel_fn: AccelFn,
    t0_s: float,
    craft_est: np.ndarray,
    target_est: np.ndarray,
) -> np.ndarray:
    """The on-board model of the craft-minus-target gravity [m/s^2] at the estimated positions
    at ``t0_s``."""
    if grav.pm:
        return tk.pm_diff(grav.mu_est, craft_est[:3].copy(), target_est[:3].copy())
    return np.asarray(accel_fn(t0_s, craft_est[:3]), dtype=float) - np.asarray(
        accel_fn(t0_s, target_est[:3]), dtype=float
    )


def _plan_legs(
    cfg: TerminalConfig,
    act: _Actuation,
    mass: CraftMass,
    t0_s: float,
    xe: np.ndarray,
    gd0: np.ndarray,
    h: np.ndarray,
    closing: float,
    gate: float,
    contact: float,
) -> _Legs:
    """Leg 2 from the glideslope; leg 1's time-to-go by :func:`choose_tgo` on the estimate
    ``xe`` with the on-board differential gravity ``gd0``; ``h`` the approach axis."""
    a_cap = cfg.accel_fraction * act.force_cap_n / mass.total_kg
    k_gs = cfg.glideslope_rate_s
    span = gate - contact
    v_gate = closing + k_gs * max(0.0, span - cfg.glideslope_final_m)
    tgo2 = float(tk.glide_tgo(span, closing, k_gs, cfg.glideslope_final_m))
    p_gate, u_gate = h * gate, -h * v_gate
    tgo1 = choose_tgo(
        -xe[:3], -xe[3:], p_gate, u_gate, a_cap, cfg.tgo_min_s,
        max(cfg.tgo_min_s, cfg.max_duration_s - tgo2 - 2 * cfg.coast_time_s),
        cfg.time_weight_m_s_per_s, gd=gd0,
    )  # fmt: skip
    return _Legs(t0_s, t0_s + tgo1, tgo2, p_gate, u_gate, a_cap, gate, contact, closing, v_gate)


def _parameters(
    cfg: TerminalConfig,
    legs: _Legs,
    act: _Actuation,
    mass: CraftMass,
    grav: _Gravity,
    nav_err: np.ndarray,
) -> np.ndarray:
    """The kernel's float parameter vector (``terminal_kernels.P_*``); ``P_DT``, ``P_WATT``,
    ``P_GD`` and the leg times are updated per chunk."""
    prm = np.zeros(tk.P_NPRM)
    prm[tk.P_DT] = cfg.control_period_s
    prm[tk.P_C] = cfg.isp_s * G0
    prm[tk.P_TMIN] = cfg.min_impulse_bit_n_s / cfg.max_thrust_n
    prm[tk.P_SIGB] = cfg.bearing_sigma_rad
    prm[tk.P_SIGR_ABS] = cfg.range_sigma_m
    prm[tk.P_SIGR_FRAC] = cfg.range_sigma_frac
    prm[tk.P_RMAX] = cfg.range_max_m
    prm[tk.P_SIGA] = cfg.accel_sigma_m_s2
    prm[tk.P_THRSIG] = cfg.thrust_sigma_frac
    prm[tk.P_WATT] = cfg.att_bandwidth_rad_s
    prm[tk.P_ZATT] = cfg.att_damping
    prm[tk.P_DGATE] = legs.gate
    prm[tk.P_DCONT] = legs.contact
    prm[tk.P_VCLOSE] = legs.closing
    prm[tk.P_GSK] = cfg.glideslope_rate_s
    prm[tk.P_VGATE] = legs.v_gate
    prm[tk.P_GSL] = cfg.glideslope_final_m
    prm[tk.P_T1] = legs.t1
    prm[tk.P_T2] = legs.t2
    prm[tk.P_TCOAST] = cfg.coast_time_s
    prm[tk.P_MMIN] = mass.total_kg - mass.propellant_kg
    prm[tk.P_MISS] = cfg.miss_radius_m
    prm[tk.P_ACAP] = legs.a_cap
    prm[tk.P_ALLOC] = float(act.kind)
    if grav.pm:
        prm[tk.P_MU] = grav.mu_true
        prm[tk.P_MU_EST] = grav.mu_est
    prm[tk.P_NAV : tk.P_NAV + 3] = nav_err
    return prm


def _fly_chunks(
    st: tka.LoopState,
    thr: tka.Thrusters,
    app: tka.Approach,
    prm: np.ndarray,
    legs: _Legs,
    grav: _Gravity,
    cfg: TerminalConfig,
    accel_fn: AccelFn,
    target_true_fn: StateFn,
    rng: np.random.Generator,
) -> tuple[int, dict | None]:
    """The chunks of ``gravity_step_s`` up to ``max_duration_s`` or a final status: per chunk
    the target's truth at its ends, the differential gravity, leg 1's re-plan, the control
    period, then :func:`~ejecta.mission.terminal_kernels.run_chunk`. Returns the kernel's
    status and the history (``None`` unless ``cfg.record_history``)."""
    step = cfg.gravity_step_s
    n_chunks = int(np.ceil(cfg.max_duration_s / step - 1e-9))
    grid = legs.t0_s + step * np.arange(n_chunks + 1)
    tgt_grid = _sample_target(target_true_fn, grid)
    hist_rows: list[np.ndarray] = []
    status = tk.RUNNING
    st_t, thr_t, app_t = tuple(st), tuple(thr), tuple(app)  # see run_chunk
    g_diff = np.zeros(3)
    tg1 = (
        tgt_grid[0] if tgt_grid is not None else _state("target_true_fn", target_true_fn, legs.t0_s)
    )
    for c in range(n_chunks):
        tc0, tc1 = grid[c], grid[c + 1]
        tg0 = tg1
        tg1 = (
            tgt_grid[c + 1]
            if tgt_grid is not None
            else _state("target_true_fn", target_true_fn, tc1)
        )
        if not grav.pm:
            g_diff = _field_gravity(accel_fn, tc0, st, tg0, prm)
        _replan_leg1(st, prm, legs, grav, cfg)
        n_steps = _control_period(st, prm, legs, cfg)
        noise = rng.standard_normal((n_steps, 3))
        hist = np.zeros((n_steps if cfg.record_history else 0, tk.HIST_COLS))
        steps_before = st.acc[tk.A_STEPS]
        # a terminal_args.Chunk, built as the plain tuple run_chunk takes
        chunk = (n_steps, tc0, tc1, tg0, tg1, g_diff, noise, hist)
        status = tk.run_chunk(st_t, chunk, thr_t, app_t, prm)
        if cfg.record_history:
            hist_rows.append(hist[: int(st.acc[tk.A_STEPS] - steps_before)])
        if status != tk.RUNNING:
            break
    history = _history(hist_rows) if cfg.record_history and hist_rows else None
    return status, history


def _field_gravity(
    accel_fn: AccelFn, tc0: float, st: tka.LoopState, tg0: np.ndarray, prm: np.ndarray
) -> np.ndarray:
    """The caller's field sampled at the chunk start: the truth's craft-minus-target gravity
    (returned) and the on-board model's at the estimated positions (into ``prm[P_GD]``; own
    navigation error held at its hand-over value)."""
    y, xe = st.y, st.xe
    r_c_est = y[:3] + prm[tk.P_NAV : tk.P_NAV + 3]
    g_diff = np.asarray(accel_fn(tc0, y[:3].copy()), dtype=float) - np.asarray(
        accel_fn(tc0, tg0[:3].copy()), dtype=float
    )
    gd = np.asarray(accel_fn(tc0, r_c_est), dtype=float) - np.asarray(
        accel_fn(tc0, r_c_est + xe[:3]), dtype=float
    )
    prm[tk.P_GD : tk.P_GD + 3] = gd
    return g_diff


def _replan_leg1(
    st: tka.LoopState, prm: np.ndarray, legs: _Legs, grav: _Gravity, cfg: TerminalConfig
) -> None:
    """Feasibility re-plan of leg 1 on the current estimate: when the remaining open-loop
    ZEM/ZEV arc would need more than the allowed acceleration (an estimate that jumped, e.g. at
    rangefinder acquisition), the gate time is pushed back (at most ``MAX_REPLANS`` times)."""
    t_now = st.acc[tk.A_T]
    if not (
        t_now < legs.t1 - cfg.coast_time_s - cfg.gravity_step_s and legs.n_replan < MAX_REPLANS
    ):
        return
    y, xe = st.y, st.xe
    nav_err = prm[tk.P_NAV : tk.P_NAV + 3]
    t_left = legs.t1 - t_now
    if grav.pm:
        gd = tk.pm_diff(grav.mu_est, y[:3] + nav_err, y[:3] + nav_err + xe[:3])
    else:
        gd = prm[tk.P_GD : tk.P_GD + 3].copy()
    if tk.peak_accel(-xe[:3], -xe[3:], legs.p_gate, legs.u_gate, gd, t_left) <= legs.a_cap:
        return
    t_max = legs.t0_s + cfg.max_duration_s - legs.tgo2 - 2 * cfg.coast_time_s - t_now
    t_new = choose_tgo(
        -xe[:3], -xe[3:], legs.p_gate, legs.u_gate, legs.a_cap, t_left, max(t_left, t_max),
        cfg.time_weight_m_s_per_s, gd=gd,
    )  # fmt: skip
    if t_new > t_left:
        legs.t1 = t_now + t_new
        prm[tk.P_T1] = legs.t1
        prm[tk.P_T2] = legs.t2
        legs.n_replan += 1


def _control_period(st: tka.LoopState, prm: np.ndarray, legs: _Legs, cfg: TerminalConfig) -> int:
    """The chunk's control period (far or near, into ``prm[P_DT]``) and attitude bandwidth
    (capped by the period, into ``prm[P_WATT]``); returns the periods in the chunk."""
    xe = st.xe
    step = cfg.gravity_step_s
    far = math.sqrt(xe[0] ** 2 + xe[1] ** 2 + xe[2] ** 2) > cfg.far_range_m and (
        st.acc[tk.A_T] < legs.t1 - 2 * step
    )
    dt = cfg.far_control_period_s if far else cfg.control_period_s
    prm[tk.P_DT] = dt
    prm[tk.P_WATT] = min(cfg.att_bandwidth_rad_s, ATT_BANDWIDTH_PERIOD / dt)
    return int(round(step / dt))


def _history(hist_rows: list[np.ndarray]) -> dict:
    """The recorded history rows as named columns."""
    hh = np.vstack(hist_rows)
    return {
        "t_s": hh[:, 0],
        "rel_true_m": hh[:, 1:4],
        "rel_est_m": hh[:, 4:7],
        "mass_kg": hh[:, 7],
        "leg": hh[:, 8].astype(int),
        "accel_cmd_m_s2": hh[:, 9],
        "att_err_rad": hh[:, 10],
        "ranged": hh[:, 11].astype(bool),
    }


def _result(
    kind: str,
    status: int,
    st: tka.LoopState,
    legs: _Legs,
    history: dict | None,
    cfg: TerminalConfig,
    axis_est: np.ndarray,
) -> TerminalResult:
    """The :class:`TerminalResult` of a finished loop: the contact state (contact or miss at
    the contact plane), else the reason and the craft's state at the end."""
    acc, out = st.acc, st.out
    t0_s = legs.t0_s
    common = dict(
        dv_m_s=float(acc[tk.A_DV]),
        propellant_kg=float(acc[tk.A_PROP]),
        history=history,
        failed_thruster=cfg.failed_thruster,
        n_alloc_fail=int(acc[tk.A_LPFAIL]),
        n_saturated=int(acc[tk.A_SAT]),
        tgo_leg1_s=legs.t1 - t0_s,
        n_replans=legs.n_replan,
        n_steps=int(acc[tk.A_STEPS]),
        spin_axis_est=axis_est.copy(),
    )
    if status in (tk.CONTACT, tk.MISS) and np.isfinite(out[tk.O_LAT]):
        t_end = float(out[tk.O_T])
        return TerminalResult(
            reached=status == tk.CONTACT,
            reason="" if status == tk.CONTACT else f"{kind} miss",
            contact_offset_m=float(out[tk.O_LAT]),
            closing_speed_m_s=float(out[tk.O_CLOSE]),
            align_err_deg=float(np.degrees(out[tk.O_ALIGN])),
            rel_spin_rad_s=float(out[tk.O_SPIN]),
            duration_s=t_end - t0_s,
            t_end_s=t_end,
            craft_state_end=out[tk.O_R : tk.O_R + 6].copy(),
            **common,
        )
    reason = {
        tk.EXHAUSTED: f"{kind} propellant exhausted",
        tk.MISS: f"{kind} miss",
        tk.RUNNING: f"{kind} timeout",
    }[status]
    t_end = float(acc[tk.A_T])
    return TerminalResult(
        reached=False,
        reason=reason,
        contact_offset_m=np.nan,
        closing_speed_m_s=np.nan,
        align_err_deg=np.nan,
        rel_spin_rad_s=np.nan,
        duration_s=t_end - t0_s,
        t_end_s=t_end,
        craft_state_end=st.y[:6].copy(),
        **common,
    )


def _failed(
    reason: str, t0: float, dv: float, craft: np.ndarray, act: _Actuation, cfg: TerminalConfig
) -> TerminalResult:
    return TerminalResult(
        False, reason, np.nan, np.nan, np.nan, np.nan, dv, 0.0, 0.0, t0, craft.copy(), None,
        cfg.failed_thruster,
    )  # fmt: skip


def _check_common(
    t0_s: float,
    craft: tuple[object, object, object],
    target: tuple[StateFn, object, object],
    mass: CraftMass,
    cfg: TerminalConfig,
    accel_fn: object,
    rng: object,
    attitude0: object,
    cross_cov: object,
) -> dict:
    """The inputs :func:`simulate_terminal` and :func:`simulate_docking` share, validated, as
    :func:`_run`'s keywords; ``craft`` is ``(craft_true, craft_est, craft_cov)``, ``target``
    ``(target_true_fn, target_est, target_cov)``."""
    craft_true, craft_est, craft_cov = craft
    target_true_fn, target_est, target_cov = target
    if not np.isfinite(t0_s):
        raise ValueError(f"t0_s must be finite, got {t0_s}")
    if not isinstance(cfg, TerminalConfig):
        raise TypeError(f"cfg must be a TerminalConfig, got {type(cfg).__name__}")
    if not isinstance(mass, CraftMass):
        raise TypeError(f"mass must be a CraftMass, got {type(mass).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    for name, fn in (("accel_fn", accel_fn), ("target_true_fn", target_true_fn)):
        if not callable(fn):
            raise TypeError(f"{name} must be callable")
    ct = _vec("craft_true", craft_true, (6,))
    ce = _vec("craft_est", craft_est, (6,))
    te = _vec("target_est", target_est, (6,))
    cc = _vec("craft_cov", craft_cov, (6, 6))
    tc = _vec("target_cov", target_cov, (6, 6))
    for name, c in (("craft_cov", cc), ("target_cov", tc)):
        if np.any(np.diag(c) < 0) or not np.allclose(c, c.T, rtol=1e-8, atol=1e-12):
            raise ValueError(f"{name} must be a symmetric covariance with a non-negative diagonal")
    a0 = None if attitude0 is None else _vec("attitude0", attitude0, (7,))
    if a0 is not None and np.linalg.norm(a0[:4]) < 1e-12:
        raise ValueError("attitude0[:4] (quaternion) must be non-zero")
    if np.linalg.norm((te - ce)[:3]) <= 0:
        raise ValueError("target_est and craft_est positions coincide: no line of sight")
    return dict(
        t0_s=float(t0_s),
        craft_true=ct,
        craft_est=ce,
        craft_cov=cc,
        target_true_fn=target_true_fn,
        target_est=te,
        target_cov=tc,
        mass=mass,
        cfg=cfg,
        accel_fn=accel_fn,
        rng=rng,
        attitude0=a0,
        cross_cov=None if cross_cov is None else _vec("cross_cov", cross_cov, (6, 6)),
    )


def simulate_terminal(
    *,
    t0_s: float,
    craft_true: np.ndarray,
    craft_est: np.ndarray,
    craft_cov: np.ndarray,
    target_true_fn: StateFn,
    target_est: np.ndarray,
    target_cov: np.ndarray,
    spin_axis_true: np.ndarray,
    spin_rate_rad_s: float,
    mass: CraftMass,
    cfg: TerminalConfig,
    accel_fn: AccelFn,
    rng: np.random.Generator,
    attitude0: np.ndarray | None = None,
    cross_cov: np.ndarray | None = None,
) -> TerminalResult:
    """Closed-loop terminal approach to a spinning particle; see the module docstring.

    Parameters
    ----------
    t0_s : float [s]
    craft_true, craft_est : (6,) [m, m/s]
    craft_cov, target_cov : (6, 6) [m^2, m^2/s^2]
    target_true_fn : callable ``t -> (6,)``
    target_est : (6,) [m, m/s]
    spin_axis_true : (3,)
        True spin axis of the particle (normalised here).
    spin_rate_rad_s : float [rad/s]
    mass : CraftMass
    cfg : TerminalConfig
    accel_fn : callable ``(t, r_N) -> (3,)`` [m/s^2]
    rng : numpy.random.Generator
    attitude0 : (7,), optional
        q_NB (scalar first) and w_B [rad/s] at ``t0_s``.
    cross_cov : (6, 6), optional
        Cross-covariance of the target and craft estimation errors [m^2, m^2/s^2, m^2/s].

    Returns
    -------
    TerminalResult
        ``reason`` is one of ``""``, ``"terminal propellant exhausted"``, ``"terminal timeout"``,
        ``"terminal miss"``.
    """
    common = _check_common(
        t0_s, (craft_true, craft_est, craft_cov), (target_true_fn, target_est, target_cov), mass,
        cfg, accel_fn, rng, attitude0, cross_cov,
    )  # fmt: skip
    s_true = _unit("spin_axis_true", spin_axis_true)
    if not (np.isfinite(spin_rate_rad_s) and spin_rate_rad_s >= 0):
        raise ValueError(f"spin_rate_rad_s must be finite and >= 0, got {spin_rate_rad_s}")
    s_est = _tilt(s_true, np.radians(cfg.spin_axis_sigma_deg), rng)
    return _run(
        kind="terminal",
        axis_est=s_est,
        axis_true=s_true,
        spin_vec=float(spin_rate_rad_s) * s_true,
        side_free=True,
        centroid=True,
        **common,
        closing=cfg.closing_speed_m_s,
        gate=cfg.gate_distance_m,
        contact=cfg.contact_distance_m,
    )


def warm() -> None:
    """Compile (or load from numba's cache) the kernels with one short seeded run, so that a
    worker's first attempt is not slowed by compilation."""
    from ejecta.mission.terminal_scenario import demo_case

    simulate_terminal(
        **demo_case(0, range_m=20.0, closing_m_s=0.02),
        cfg=TerminalConfig(),
        rng=np.random.default_rng(0),
    )


def simulate_docking(
    *,
    t0_s: float,
    craft_true: np.ndarray,
    craft_est: np.ndarray,
    craft_cov: np.ndarray,
    target_true_fn: StateFn,
    target_est: np.ndarray,
    target_cov: np.ndarray,
    port_axis: np.ndarray,
    mass: CraftMass,
    cfg: TerminalConfig,
    accel_fn: AccelFn,
    rng: np.random.Generator,
    attitude0: np.ndarray | None = None,
    cross_cov: np.ndarray | None = None,
) -> TerminalResult:
    """Closed-loop docking with the mothership's port: the terminal machinery, approach along
    ``port_axis`` (known exactly: a cooperative target) at ``cfg.dock_closing_speed_m_s``.

    ``target_true_fn`` is the port's inertial truth (the mothership's state function). Success
    (``reached``) needs contact with a lateral offset within ``cfg.dock_tol_pos_m``, a closing
    speed in ``[0, cfg.dock_tol_speed_m_s]`` and a misalignment within
    ``cfg.dock_tol_angle_deg``; otherwise ``reason`` is ``"docking out of tolerance"``,
    ``"docking propellant exhausted"``, ``"docking timeout"`` or ``"docking miss"``.
    """
    common = _check_common(
        t0_s, (craft_true, craft_est, craft_cov), (target_true_fn, target_est, target_cov), mass,
        cfg, accel_fn, rng, attitude0, cross_cov,
    )  # fmt: skip
    ax = _unit("port_axis", port_axis)
    res = _run(
        kind="docking",
        axis_est=ax,
        axis_true=ax,
        spin_vec=np.zeros(3),
        side_free=False,
        centroid=False,
        **common,
        closing=cfg.dock_closing_speed_m_s,
        gate=cfg.dock_gate_distance_m,
        contact=cfg.dock_contact_distance_m,
    )
    if res.reached and not (
        res.contact_offset_m <= cfg.dock_tol_pos_m
        and 0.0 <= res.closing_speed_m_s <= cfg.dock_tol_speed_m_s
        and res.align_err_deg <= cfg.dock_tol_angle_deg
    ):
        res.reached = False
        res.reason = "docking out of tolerance"
    return res

"""The phases of one capture attempt, each a function (issue 9, steps 1-6).

Every phase takes plain states and the :class:`~ejecta.mission.providers.Providers` (the other
rooms' models) and returns a small dataclass; :func:`ejecta.mission.attempt.run_attempt` chains
them. Frames: ``N`` body-centred inertial with the Sun along +x_N (the Sun moves ~1 deg/day around
Bennu, negligible within one attempt), z along the spin pole. Times are seconds from the epoch at
which ``N`` and the body-fixed frame coincide.

The concept paper (section on the mission concept) gives the architecture (mothership, deployed
nanospacecraft, LOS navigation, Lambert or neural guidance, capture, return) but no timeline
numbers; the defaults in :mod:`ejecta.mission.config` are this module's choices, stated there.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ejecta.environment.observation import observe
from ejecta.mission.config import (
    FleetConfig,
    GuidanceConfig,
    MothershipConfig,
    ReturnConfig,
    TerminalConfig,
    TrackingConfig,
)
from ejecta.mission.providers import Providers, Trajectory
from ejecta.nav import track as nav_track

#: The fixed list of failure reasons (issue 9); ``""`` means success.
FAILURE_REASONS: tuple[str, ...] = (
    "not detected",
    "filter not converged",
    "no feasible intercept",
    "dv exceeded",
    "particle landed first",
    "capture failed",
    "docking failed",
)

SUN_N = np.array([1.0, 0.0, 0.0])


# ----------------------------------------------------------------------------- orbits
def circular_orbit_state(
    mu: float, radius: float, normal: np.ndarray, phase0: float, t: float | np.ndarray
) -> np.ndarray:
    """State (..., 6) [m, m/s] on a circular two-body orbit of ``radius`` with unit ``normal``.

    The argument of latitude is ``phase0 + n t`` from a reference axis in the orbit plane; the
    two-body circular orbit is exact for a point mass, and at 1.5 km from Bennu the C20 term
    perturbs it by ~(245/1500)^2 * 0.026 ~ 7e-4 of the point-mass acceleration.
    """
    if radius <= 0:
        raise ValueError(f"radius must be > 0 m, got {radius}")
    normal = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    ref = np.array([0.0, 0.0, 1.0]) if abs(normal[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(ref, normal)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(normal, e1)
    n = np.sqrt(mu / radius**3)
    u = phase0 + n * np.asarray(t, dtype=float)
    cu, su = np.cos(u)[..., None], np.sin(u)[..., None]
    r = radius * (cu * e1 + su * e2)
    v = radius * n * (-su * e1 + cu * e2)
    return np.concatenate((r, v), axis=-1)


def mothership_normal(cfg: MothershipConfig) -> np.ndarray:
    """Orbit normal of the parking orbit: terminator (normal along the Sun line) or equatorial
    (along the pole)."""
    return {"terminator": SUN_N, "equatorial": np.array([0.0, 0.0, 1.0])}[cfg.orbit]


def mothership_state(mu: float, cfg: MothershipConfig, t: float | np.ndarray) -> np.ndarray:
    """Mothership state (..., 6) on its parking orbit at ``t`` [s]."""
    return circular_orbit_state(mu, cfg.orbit_radius_m, mothership_normal(cfg), 0.0, t)


@dataclass
class Daughter:
    """One nanospacecraft of the fleet: where it waits and when it is free again."""

    index: int
    home: str  # "docked" or "low_orbit"
    normal: np.ndarray
    phase0: float
    radius: float
    free_at: float = -np.inf
    propellant_used_kg: float = 0.0
    sorties: int = 0

    def state(self, mu: float, ms_cfg: MothershipConfig, t: float) -> np.ndarray:
        """Inertial state at ``t`` [s] while waiting."""
        if self.home == "docked":
            return mothership_state(mu, ms_cfg, t)
        return circular_orbit_state(mu, self.radius, self.normal, self.phase0, t)


def make_fleet(cfg: FleetConfig) -> list[Daughter]:
    """The K daughters: docked on the mothership, or on circular low orbits whose nodes and phases
    are spread evenly (Walker-like) so some daughter is always near any launch site."""
    fleet = []
    inc = np.radians(cfg.orbit_inclination_deg)
    for k in range(cfg.size):
        raan = np.pi * k / cfg.size
        normal = np.array([np.sin(inc) * np.sin(raan), -np.sin(inc) * np.cos(raan), np.cos(inc)])
        fleet.append(
            Daughter(k, cfg.deployment, normal, 2 * np.pi * k / cfg.size, cfg.orbit_radius_m)
        )
    return fleet


# ----------------------------------------------------------------------------- 1. detect
@dataclass
class Detection:
    """Outcome of the mothership's search: when and from how far the particle was first seen."""

    detected: bool
    t_detect: float = np.nan
    range_m: float = np.nan


def detect(prov: Providers, traj: Trajectory, diameter: float, cfg: MothershipConfig) -> Detection:
    """Phase 1: the mothership's camera images every ``camera_cadence_s`` from launch.

    With the environment room's ``observe`` (nadir camera, field of view, brightness limit with
    the Lambert-sphere phase function, eclipse, occultation) the detection is confirmed at the
    frame where the particle has been seen ``min_track_frames`` times."""
    t0 = traj.times[0]
    t_stop = min(traj.t_end, t0 + cfg.detect_window_s)
    times = np.arange(t0 + cfg.camera_cadence_s, t_stop + 1e-9, cfg.camera_cadence_s)
    if times.size == 0:
        return Detection(False)
    r_p = traj.state_at(times)[:, :3]
    r_m = mothership_state(prov.mu, cfg, times)[:, :3]
    res = observe(
        r_p[None],
        times,
        np.ones((1, times.size), dtype=bool),
        np.array([diameter]),
        prov.body,
        prov._obs_config,
        prov._sun_config,
    )
    hits = np.asarray(res["detected"][0], dtype=bool)
    # confirmed once the camera has seen it in min_track_frames frames
    count = np.cumsum(hits)
    vis = count >= cfg.min_track_frames
    if not vis.any():
        return Detection(False)
    k = int(np.argmax(vis))
    return Detection(True, float(times[k]), float(np.linalg.norm(r_p[k] - r_m[k])))


# ----------------------------------------------------------------------------- 2. schedule
@dataclass
class Assignment:
    """Which daughter goes (``-1``: none can) and the scheduler's coarse Delta-v estimate."""

    daughter: int
    dv_estimate_m_s: float = np.nan
    reason: str = ""


def lambert_both(
    prov: Providers,
    craft: np.ndarray,
    r1: np.ndarray,
    tgt: np.ndarray,
    tof: np.ndarray,
    planner: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both zero-rev branches (prograde and retrograde about z_N); per row the one with the
    smaller departure + arrival Delta-v. Needed because daughters fly polar orbits, where
    'prograde' about the spin pole is no preference at all."""
    a1, a2, sa = prov.lambert(r1, tgt[:, :3], tof, prograde=True, planner=planner)
    b1, b2, sb = prov.lambert(r1, tgt[:, :3], tof, prograde=False, planner=planner)
    ca = np.linalg.norm(a1 - craft[3:], axis=1) + np.linalg.norm(tgt[:, 3:] - a2, axis=1)
    cb = np.linalg.norm(b1 - craft[3:], axis=1) + np.linalg.norm(tgt[:, 3:] - b2, axis=1)
    ca = np.where(sa == 0, ca, np.inf)
    cb = np.where(sb == 0, cb, np.inf)
    use_b = cb < ca
    return (
        np.where(use_b[:, None], b1, a1),
        np.where(use_b[:, None], b2, a2),
        np.where(use_b, sb, sa),
    )


def correction(
    prov: Providers,
    r: np.ndarray,
    v: np.ndarray,
    aim: np.ndarray,
    tof: float,
    planner: bool = True,
) -> np.ndarray | None:
    """Re-targeting Lambert arc from ``(r, v)`` to ``aim`` in ``tof`` [s]: the branch closest to
    the current velocity (a mid-course correction), or ``None`` if neither branch solves."""
    best = None
    for pro in (True, False):
        v1, _v2, st = prov.lambert(
            r[None, :], aim[None, :], np.array([tof]), prograde=pro, planner=planner
        )
        if st[0] == 0 and np.isfinite(v1).all():
            if best is None or np.linalg.norm(v1[0] - v) < np.linalg.norm(best - v):
                best = v1[0].copy()
    return best


def best_transfer(
    prov: Providers,
    craft: np.ndarray,
    t_dep: float,
    target: Trajectory,
    guid: GuidanceConfig,
    t_latest: float,
    max_checks: int = 6,
) -> dict:
    """Cheapest zero-rev Lambert arc from ``craft`` (6,) at ``t_dep`` to ``target`` on a grid of
    arrival times up to ``t_latest``; returns a dict with ``status`` ('ok', 'late', 'infeasible',
    'dv') and the arc. Constraints: Lambert status; the arc (sampled, two-body) stays
    ``min_altitude_m`` above the local surface of the shape (checked for the ``max_checks``
    cheapest arcs); total (departure + velocity match) within the budget."""
    t_hi = min(t_dep + guid.tof_max_s, t_latest)
    if t_hi <= t_dep + guid.tof_min_s:
        return {"status": "late"}
    t_arr = np.linspace(t_dep + guid.tof_min_s, t_hi, guid.n_tof)
    tgt = target.state_at(t_arr)
    r1 = np.broadcast_to(craft[:3], (t_arr.size, 3))
    v1, v2, status = lambert_both(prov, craft, r1, tgt, t_arr - t_dep)
    dv_dep = np.linalg.norm(v1 - craft[3:], axis=1)
    dv_arr = np.linalg.norm(tgt[:, 3:] - v2, axis=1)
    tof = t_arr - t_dep
    rmin = prov.arc_min_radius(r1, v1, tgt[:, :3], tof)
    # cheap pre-filter (arcs through the inner half of the body), then the exact clearance test
    # above the local surface for the cheapest candidates
    ok = (status == 0) & (rmin >= 0.5 * prov.radius_ref) & np.isfinite(dv_dep) & np.isfinite(dv_arr)
    # propellant-equivalent Delta-v: burns are flown along the layout's most efficient axis
    fac = prov.dv_factor()
    dv_dep = dv_dep * fac
    dv_arr = dv_arr * fac
    cost = np.where(ok, dv_dep + dv_arr, np.inf)
    chosen = -1
    for k in np.argsort(cost)[:max_checks]:
        if not np.isfinite(cost[k]):
            break
        if prov.arc_clearance(craft[:3], v1[k], t_dep, float(tof[k])) >= guid.min_altitude_m:
            chosen = int(k)
            break
    if chosen < 0:
        return {"status": "infeasible"}
    k = chosen
    return {
        "status": "ok" if cost[k] <= guid.dv_budget_m_s else "dv",
        "t_arr": float(t_arr[k]),
        "v1": v1[k].copy(),
        "v2": v2[k].copy(),
        "dv_dep": float(dv_dep[k]),
        "dv_arr": float(dv_arr[k]),
        "cost": float(cost[k]),
        "r_min": float(rmin[k]),
    }


def schedule(
    prov: Providers,
    fleet: list[Daughter],
    t_now: float,
    coarse: Trajectory,
    ms_cfg: MothershipConfig,
    guid: GuidanceConfig,
    policy: str = "nearest",
) -> Assignment:
    """Phase 2: assign a free daughter that can reach the particle.

    ``coarse`` is the mothership's prediction of the particle's path from its detection. A daughter
    is a candidate if free at ``t_now`` and :func:`best_transfer` finds an arc within budget
    arriving before the predicted end of flight. Policies: ``nearest`` (least Delta-v),
    ``first_free`` / ``largest_first`` (lowest index among candidates; ``largest_first`` orders
    events, see :mod:`ejecta.mission.days`).
    """
    free = [d for d in fleet if d.free_at <= t_now]
    if not free:
        return Assignment(-1, reason="no free daughter")
    t_latest = coarse.t_end - guid.arrival_margin_s
    best: tuple[float, int] | None = None
    statuses = []
    for d in free:
        tr = best_transfer(prov, d.state(prov.mu, ms_cfg, t_now), t_now, coarse, guid, t_latest)
        statuses.append(tr["status"])
        if tr["status"] != "ok":
            continue
        if policy == "first_free":
            return Assignment(d.index, tr["cost"])
        if best is None or tr["cost"] < best[0]:
            best = (tr["cost"], d.index)
    if best is None:
        if all(s == "late" for s in statuses):
            return Assignment(-1, reason="late")
        if "dv" in statuses:
            return Assignment(-1, reason="dv")
        return Assignment(-1, reason="infeasible")
    return Assignment(best[1], best[0])


# ----------------------------------------------------------------------------- 3. track
@dataclass
class Tracking:
    """Result of LOS tracking: convergence time and the estimation error history."""

    converged: bool
    t_converged: float = np.nan
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    err: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # estimate - truth
    sigma_pos_m: float = np.nan
    sigma_vel_m_s: float = np.nan

    def error_at(self, t: float) -> np.ndarray:
        """Estimate-minus-truth (6,) at the last filter step at or before ``t``."""
        if self.times.size == 0:
            return np.zeros(6)
        k = max(0, int(np.searchsorted(self.times, t, side="right")) - 1)
        return self.err[k]


def track(
    prov: Providers,
    truth: Trajectory,
    observer: Trajectory,
    t_start: float,
    cfg: TrackingConfig,
    rng: np.random.Generator,
) -> Tracking:
    """Phase 3: the daughter's camera gives a line of sight every ``cadence_s``; the nav room's
    filter (``ejecta.nav.track``, the 12-state iterated EKF by default) runs until its particle
    1-sigma RSS position stays below ``converge_pos_m`` (its convergence test).

    The daughter is on its waiting orbit while it tracks. Estimates at later epochs (mid-course
    re-plans) reuse this run's error history up to ``t_start + max_time_s``: the geometry after
    departure is approximated by the waiting orbit's (a simplification; the filter is not re-run
    along the transfer). Priors: the daughter knows itself to ``craft_sigma_*``, the particle to
    ``init_sigma_*`` (from the mothership's detection)."""
    t_stop = min(truth.t_end, t_start + cfg.max_time_s)
    times = np.arange(t_start, t_stop + 1e-9, cfg.cadence_s)
    if times.size < 3:
        return Tracking(False)
    xs = observer.state_at(times)
    xp = truth.state_at(times)
    sig = np.array(
        [cfg.craft_sigma_pos_m] * 3
        + [cfg.craft_sigma_vel_m_s] * 3
        + [cfg.init_sigma_pos_m] * 3
        + [cfg.init_sigma_vel_m_s] * 3
    )
    P0 = np.diag(sig**2)
    x0 = np.concatenate((xs[0], xp[0])) + sig * rng.standard_normal(12)
    res = nav_track(
        xs,
        xp,
        times,
        mu=prov.mu,
        noise_rad=cfg.sigma_los_rad,
        filter=cfg.filter,
        seed=int(rng.integers(0, 2**62)),
        x0=x0,
        P0=P0,
        occultation_radius_m=prov.radius_ref,
        converge_sigma_m=cfg.converge_pos_m,
        landed=bool(truth.outcome == 1 and truth.t_end <= t_stop + 1e-9),
    )
    err = np.asarray(res.errors)[:, 6:12]
    ok = np.isfinite(err).all(axis=1)
    if not res.converged or res.convergence_time is None:
        return Tracking(False, times=times[ok], err=err[ok])
    tc = float(res.convergence_time)
    return Tracking(
        True,
        tc,
        times[ok],
        err[ok],
        float(np.sqrt(np.trace(res.P_particle[:3, :3]))),
        float(np.sqrt(np.trace(res.P_particle[3:, 3:]))),
    )


# ----------------------------------------------------------------------------- 4. intercept
@dataclass
class Intercept:
    """Planned and flown intercept: status, times, Delta-v and the craft's arrival state."""

    status: str  # ok | late | infeasible | dv | crashed
    t_depart: float = np.nan
    t_arrive: float = np.nan
    dv_depart: float = 0.0
    dv_midcourse: float = 0.0
    n_replans: int = 0
    r_min: float = np.nan
    arrival: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    path: list[Trajectory] = field(default_factory=list)


def _predict(
    prov: Providers, est: np.ndarray, t: float, span: float, dt: float
) -> Trajectory | None:
    """The particle's predicted path from an estimate; ``None`` when the estimate lies inside
    the body (a particle skimming the surface, estimated to metres): nothing to aim at."""
    try:
        return prov.propagate(est[:3], est[3:], t, span, dt)
    except ValueError as err:
        if "inside the body" in str(err):
            return None
        raise


def plan_intercept(
    prov: Providers,
    craft: np.ndarray,
    t_dep: float,
    truth: Trajectory,
    trk: Tracking,
    guid: GuidanceConfig,
    dt_sample: float = 30.0,
) -> Intercept:
    """Phase 4: plan on the filter's estimate, fly in the truth model, re-plan at intervals.

    The estimate at ``t_dep`` is propagated to predict the particle's path; :func:`best_transfer`
    picks the cheapest arc that arrives ``arrival_margin_s`` before the predicted end of flight.
    The craft then coasts in the full gravity model; every ``replan_interval_s`` a new Lambert arc
    to the re-predicted arrival point (fresher estimate) replaces the velocity: the difference is
    mid-course Delta-v. This captures both the estimation error and the point-mass Lambert vs real
    gravity mismatch.
    """
    est0 = truth.state_at(t_dep) + trk.error_at(t_dep)
    pred = _predict(prov, est0, t_dep, max(truth.t_end - t_dep, 1.0) * 1.5, dt_sample)
    if pred is None:
        return Intercept("late", t_depart=t_dep)
    tr = best_transfer(prov, craft, t_dep, pred, guid, pred.t_end - guid.arrival_margin_s)
    if tr["status"] != "ok":
        return Intercept(tr["status"], t_depart=t_dep)
    t_arr = tr["t_arr"]
    out = Intercept("ok", t_dep, t_arr, dv_depart=tr["dv_dep"], r_min=tr["r_min"])
    r, v, t = craft[:3].copy(), tr["v1"].copy(), t_dep
    while True:
        t_next = min(t + guid.replan_interval_s, t_arr)
        seg = prov.propagate(r, v, t, t_next - t, dt_sample)
        out.path.append(seg)
        if seg.outcome != 0 or seg.t_end < t_next - 1e-6:
            out.status = "crashed"
            return out
        r, v, t = seg.states[-1, :3].copy(), seg.states[-1, 3:].copy(), t_next
        if t_arr - t <= 0.25 * guid.replan_interval_s:
            break
        est = truth.state_at(t) + trk.error_at(t)
        pred = _predict(prov, est, t, t_arr - t + dt_sample, dt_sample)
        if pred is None:
            continue
        aim = pred.state_at(t_arr)[:3]
        v1n = correction(prov, r, v, aim, t_arr - t)
        if v1n is not None:
            out.dv_midcourse += float(np.linalg.norm(v1n - v)) * prov.dv_factor()
            v = v1n
            out.n_replans += 1
    if t < t_arr:
        seg = prov.propagate(r, v, t, t_arr - t, dt_sample)
        out.path.append(seg)
        if seg.outcome != 0:
            out.status = "crashed"
            return out
        r, v = seg.states[-1, :3], seg.states[-1, 3:]
    out.arrival = np.concatenate((r, v))
    return out


# ----------------------------------------------------------------------------- 5. terminal
@dataclass
class Terminal:
    """Terminal matching: Delta-v, propellant and the relative state at contact."""

    dv: float
    propellant_kg: float
    impulse_n_s: float
    offset_m: float
    rel_speed_m_s: float
    align_err_rad: float
    t_contact: float
    failed_thruster: int
    feasible: bool


def _frame_from_axis(axis: np.ndarray) -> np.ndarray:
    """DCM whose third row is ``axis``: the craft's approach axis along the rock's spin axis."""
    z = axis / np.linalg.norm(axis)
    ref = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(ref, z)
    x /= np.linalg.norm(x)
    return np.vstack((x, np.cross(z, x), z))


def terminal(
    prov: Providers,
    arrival: np.ndarray,
    particle: np.ndarray,
    t_arrive: float,
    spin_axis: np.ndarray,
    spin_rate: float,
    diameter: float,
    cfg: TerminalConfig,
    mass_kg: float,
    rng: np.random.Generator,
    t_close: float = 120.0,
) -> Terminal:
    """Phase 5 (terminal): null the miss and the relative velocity, align with the spin axis.

    The commanded Delta-v is the relative velocity plus a start/stop pair that closes the miss
    distance in ``t_close`` [s]. It is delivered in the craft's body axes (z along the spin axis)
    by the thruster layout and allocator, with an optional failed thruster: the matching burn
    along the layout's most efficient axis (free attitude), the stop burn in the spin-aligned
    axes; a burn the remaining thrusters cannot make adds to the relative velocity at contact.
    Close-range sensing leaves
    ``sigma_pos_m`` / ``sigma_vel_m_s`` errors. The contact state handed to the capture model is
    the lateral offset, the closing speed along the grappler axis (commanded approach speed +
    axial velocity error + the rim speed ``spin * d/2 * sin(err)`` that an alignment error
    ``err`` turns towards the axis: rigid-body kinematics) and the spin rate.
    """
    failed = cfg.failed_thruster
    if failed < 0 and cfg.failure_probability > 0 and rng.random() < cfg.failure_probability:
        failed = int(rng.integers(0, prov.n_thrusters()))
    miss = particle[:3] - arrival[:3]
    dv_rel = particle[3:] - arrival[3:]
    dcm = _frame_from_axis(spin_axis)
    pair = miss / t_close
    # the matching burn has a free attitude: the craft turns its most efficient axis along it;
    # the stop burn is flown already aligned with the rock's spin axis (craft z)
    best_dir, _eta = prov.best_attitude(failed)
    res1 = prov.thrust(best_dir * float(np.linalg.norm(dv_rel + pair)), mass_kg, failed)
    res2 = prov.thrust(dcm @ (-pair), mass_kg, failed)
    # a burn the remaining thrusters cannot make is missing at contact
    shortfall = dcm @ (-pair) - res2["dv_achieved"]
    if not res1["feasible"]:
        shortfall = shortfall + dcm @ (dv_rel + pair)
    err = np.radians(cfg.align_sigma_deg) * abs(rng.standard_normal())
    lateral = rng.standard_normal(2) * cfg.sigma_pos_m
    vel_err = rng.standard_normal(3) * cfg.sigma_vel_m_s + shortfall
    # closing speed along the grappler axis: the commanded approach plus the axial error, plus
    # the rim speed that a misaligned spin axis sweeps into the approach direction
    closing = cfg.approach_speed_m_s + vel_err[2] + spin_rate * 0.5 * diameter * np.sin(err)
    rel_speed = float(max(closing, 0.0))
    return Terminal(
        dv=res1["dv_cost_m_s"] + res2["dv_cost_m_s"],
        propellant_kg=res1["propellant_kg"] + res2["propellant_kg"],
        impulse_n_s=res1["impulse_n_s"] + res2["impulse_n_s"],
        offset_m=float(np.linalg.norm(lateral)),
        rel_speed_m_s=rel_speed,
        align_err_rad=float(err),
        t_contact=t_arrive + t_close,
        failed_thruster=failed,
        feasible=bool(res1["feasible"] and res2["feasible"]),
    )


# ----------------------------------------------------------------------------- 6. capture
def capture(
    prov: Providers, term: Terminal, spin_rate: float, diameter: float, rng: np.random.Generator
) -> bool:
    """Phase 5 (capture): the grappler's envelope decides from the relative state at contact
    (lateral offset, closing speed, spin, diameter), or one full MuJoCo simulation."""
    if not term.feasible:
        return False
    return prov.capture(term.offset_m, term.rel_speed_m_s, spin_rate, diameter, rng)


# ----------------------------------------------------------------------------- 7. return
@dataclass
class Return:
    """Return transfer to the mothership and docking."""

    status: str  # ok | infeasible | dv | crashed
    dv: float = 0.0
    t_depart: float = np.nan
    t_docked: float = np.nan
    miss_m: float = np.nan
    docked: bool = False
    path: list[Trajectory] = field(default_factory=list)


def return_and_dock(
    prov: Providers,
    craft: np.ndarray,
    t0: float,
    ms_cfg: MothershipConfig,
    cfg: ReturnConfig,
    guid: GuidanceConfig,
    dv_left: float,
    rng: np.random.Generator,
    dt_sample: float = 30.0,
) -> Return:
    """Phase 6: Lambert transfer back to the mothership, one mid-course correction half-way (the
    truth gravity differs from Lambert's point mass), velocity match at arrival, then docking:
    the final-approach error (1-sigma ``docking_sigma_m`` per axis) must be within
    ``docking_tolerance_m``."""
    t_arr = t0 + np.linspace(cfg.tof_min_s, cfg.tof_max_s, cfg.n_tof)
    ms = mothership_state(prov.mu, ms_cfg, t_arr)
    r1 = np.broadcast_to(craft[:3], (t_arr.size, 3))
    v1, v2, status = lambert_both(prov, craft, r1, ms, t_arr - t0, planner=False)
    rmin = prov.arc_min_radius(r1, v1, ms[:, :3], t_arr - t0)
    ok = (status == 0) & (rmin >= 0.5 * prov.radius_ref)
    fac = prov.dv_factor()  # propellant-equivalent Delta-v (see best_transfer)
    cost = fac * np.where(
        ok, np.linalg.norm(v1 - craft[3:], axis=1) + np.linalg.norm(ms[:, 3:] - v2, axis=1), np.inf
    )
    # the capture point may itself be low (a descending particle): the arc must then not dip
    # below where it starts
    start_alt = float(
        np.linalg.norm(craft[:3]) - prov.surface_radius(craft[None, :3], np.array([t0]))[0]
    )
    need = min(guid.min_altitude_m, start_alt - 0.5)
    k = -1
    for j in np.argsort(cost)[:6]:
        if not np.isfinite(cost[j]):
            break
        if prov.arc_clearance(craft[:3], v1[j], t0, float(t_arr[j] - t0)) >= need:
            k = int(j)
            break
    if k < 0:
        return Return("infeasible", t_depart=t0)
    if cost[k] > dv_left:
        return Return("dv", dv=float(cost[k]), t_depart=t0)
    out = Return("ok", t_depart=t0)
    out.dv = fac * float(np.linalg.norm(v1[k] - craft[3:]))
    t_mid = 0.5 * (t0 + t_arr[k])
    seg = prov.propagate(craft[:3], v1[k], t0, t_mid - t0, dt_sample)
    out.path.append(seg)
    if seg.outcome != 0:
        out.status = "crashed"
        return out
    r, v = seg.states[-1, :3], seg.states[-1, 3:]
    v1b = correction(prov, r, v, ms[k, :3], t_arr[k] - t_mid, planner=False)
    if v1b is not None:
        out.dv += fac * float(np.linalg.norm(v1b - v))
        v = v1b
    seg = prov.propagate(r, v, t_mid, t_arr[k] - t_mid, dt_sample)
    out.path.append(seg)
    if seg.outcome != 0:
        out.status = "crashed"
        return out
    end = seg.states[-1]
    ms_k = ms[k]
    # the arrival miss left by the truth model is nulled by the final approach (costing dv)
    out.dv += fac * (
        float(np.linalg.norm(ms_k[3:] - end[3:]))
        + 2 * float(np.linalg.norm(ms_k[:3] - end[:3])) / 300.0
    )
    out.miss_m = float(np.linalg.norm(rng.standard_normal(3) * cfg.docking_sigma_m))
    out.t_docked = float(t_arr[k] + 300.0)
    out.docked = out.miss_m <= cfg.docking_tolerance_m
    if out.dv > dv_left:
        out.status = "dv"
    return out

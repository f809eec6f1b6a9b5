"""The phases of one capture attempt, each a function (issues 9 and 15).

Every phase takes plain states and the :class:`~ejecta.mission.context.MissionContext` (the other
rooms' models, public typed fields) and returns a small dataclass;
:func:`ejecta.mission.attempt.run_attempt` chains them.

Frames: ``N`` body-centred inertial, z along the spin pole, coinciding with the body-fixed frame
at t = 0. The Sun is the ephemeris Sun (:mod:`ejecta.ephemeris`, through the environment room) and
there is one mothership, :attr:`MissionContext.mothership`: the camera that detects, the dock of
docked daughters and the target of the return and of docking.

Knowledge, not truth
--------------------
Truth (``Trajectory`` objects of the particle and of the craft, propagated in the campaign's
gravity field) moves the world, generates the measurements and judges outcomes. Every decision
uses an estimate with its covariance:

- **detection**: the mothership's estimate of the particle at ``t_detect`` is truth plus an error
  drawn from ``N(0, P_det)``, ``P_det = diag(init_sigma_pos_m^2, init_sigma_vel_m_s^2)`` per axis
  (stated model of its short line-of-sight arc; an assumption, ``tracking.init_sigma_*``). It
  drives the schedule and is the particle prior of the daughter's filter.
- **the daughter's own state**: before tracking, truth plus ``N(0, diag(craft_sigma_pos_m^2,
  craft_sigma_vel_m_s^2))`` per axis (stated model: mothership-relative ranging and line of sight;
  assumed 1 m / 1 mm/s), then the 12-state line-of-sight filter (``ejecta.nav.track``) estimates
  craft and particle together, from detection to the terminal hand-over, re-run segment by
  segment along the flown transfer with the commanded burns applied to its estimate.
- **plans**: the particle's estimate is propagated in the known field (the prediction) and its
  covariance with the finite-difference state-transition matrix; Lambert arcs leave from the
  craft's estimated state; a burn is ``v_required - v_estimated``, applied to the true velocity.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ejecta import dynamics
from ejecta.config import apply_overrides
from ejecta.environment.observation import observe
from ejecta.grappler.designs import default_design_for, get_design
from ejecta.lambert import STATUS_OK
from ejecta.mission.config import (
    FleetConfig,
    GuidanceConfig,
    MothershipConfig,
    ReturnConfig,
    TerminalConfig,
    TrackingConfig,
)
from ejecta.mission.context import MissionContext, Trajectory
from ejecta.mission.status import FAILURE_REASONS, PhaseStatus  # noqa: F401 (re-exported)
from ejecta.nav import TrackResult
from ejecta.nav import track as nav_track

#: Standard gravity [m/s^2] of the rocket equation.
G0 = 9.80665


# ----------------------------------------------------------------------------- orbits
def circular_orbit_state(
    mu: float, radius: float, normal: np.ndarray, phase0: float, t: float | np.ndarray
) -> np.ndarray:
    """State (..., 6) [m, m/s] on a circular two-body orbit of ``radius`` with unit ``normal``.

    The argument of latitude is ``phase0 + n t`` from a reference axis in the orbit plane; the
    two-body circular orbit is exact for a point mass, and at 0.8-1.5 km from Bennu the C20 term
    perturbs it by ~(245/800)^2 * 0.026 ~ 2e-3 of the point-mass acceleration.
    """
    if radius <= 0:
        raise ValueError(f"radius must be > 0 m, got {radius}")
    e1, e2 = orbit_plane_axes(normal)
    return circular_state(radius, np.sqrt(mu / radius**3), e1, e2, phase0, t)


def orbit_plane_axes(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit axes ``(e1, e2)`` of the plane with normal ``normal`` (normalised here): ``e1`` from
    the inertial +z (or +x for a near-polar normal) crossed with the normal, ``e2 = n x e1``."""
    normal = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    ref = np.array([0.0, 0.0, 1.0]) if abs(normal[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    e1 = np.cross(ref, normal)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(normal, e1)


def circular_state(
    radius: float,
    n: float,
    e1: np.ndarray,
    e2: np.ndarray,
    phase0: float,
    t: float | np.ndarray,
) -> np.ndarray:
    """State (..., 6) [m, m/s] at ``t`` [s] on the circle of ``radius`` [m] spanned by
    ``e1`` / ``e2`` (:func:`orbit_plane_axes`), mean motion ``n`` [rad/s], phase ``phase0``."""
    u = phase0 + n * np.asarray(t, dtype=float)
    cu, su = np.cos(u)[..., None], np.sin(u)[..., None]
    r = radius * (cu * e1 + su * e2)
    v = radius * n * (-su * e1 + cu * e2)
    return np.concatenate((r, v), axis=-1)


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
    grappler: str = ""  # the family member carried; "" = the whole family
    dry_mass_kg: float = 1.0

    def covers(self, diameter_m: float) -> bool:
        """Whether this daughter's grappler is the one sent for a rock of ``diameter_m`` [m]
        (:func:`ejecta.grappler.designs.default_design_for`); always, with the whole family."""
        if not self.grappler:
            return True
        try:
            return default_design_for(diameter_m).name == self.grappler
        except ValueError:
            return False

    def state(self, ctx: MissionContext, t: float | np.ndarray) -> np.ndarray:
        """Inertial state (..., 6) at ``t`` [s] while waiting: the mothership's (docked) or
        its circular low orbit's."""
        if self.home == "docked":
            return ctx.mothership.state(t)
        return circular_orbit_state(ctx.mu, self.radius, self.normal, self.phase0, t)


def make_fleet(cfg: FleetConfig) -> list[Daughter]:
    """The K daughters: docked on the mothership, or on circular low orbits whose nodes are spread
    evenly over ``raan_spread_deg`` and whose phases step by ``phase_step_deg`` (Walker-like, so
    some daughter is always near any launch site). Daughter ``k`` carries grappler member
    ``grapplers[k % n]`` and weighs ``dry_mass_kg`` plus that member's mass (the whole family
    inside ``dry_mass_kg`` when ``grapplers`` is empty)."""
    fleet = []
    inc = np.radians(cfg.orbit_inclination_deg)
    spread = np.radians(cfg.raan_spread_deg)
    step = 2 * np.pi / cfg.size if cfg.phase_step_deg is None else np.radians(cfg.phase_step_deg)
    for k in range(cfg.size):
        raan = spread * k / cfg.size
        normal = np.array([np.sin(inc) * np.sin(raan), -np.sin(inc) * np.cos(raan), np.cos(inc)])
        member = cfg.grapplers[k % len(cfg.grapplers)] if cfg.grapplers else ""
        dry = cfg.dry_mass_kg + (get_design(member).mass_kg() if member else 0.0)
        fleet.append(
            Daughter(
                k,
                cfg.deployment,
                normal,
                step * k,
                cfg.orbit_radius_m,
                grappler=member,
                dry_mass_kg=dry,
            )
        )
    return fleet


def fleet_wet_mass_kg(cfg: FleetConfig) -> float:
    """Total wet mass of the daughters [kg]: each one's dry mass (bus + grappler) plus its
    propellant load."""
    return float(sum(d.dry_mass_kg + cfg.propellant_kg for d in make_fleet(cfg)))


def dv_capacity_m_s(dry_mass_kg: float, propellant_kg: float, isp_s: float) -> float:
    """Ideal Delta-v [m/s] of a propellant load (Tsiolkovsky): Isp g0 ln(m_wet / m_dry)."""
    if dry_mass_kg <= 0 or propellant_kg < 0 or isp_s <= 0:
        raise ValueError(
            f"need dry_mass_kg > 0, propellant_kg >= 0, isp_s > 0; got {dry_mass_kg}, "
            f"{propellant_kg}, {isp_s}"
        )
    return float(isp_s * G0 * np.log((dry_mass_kg + propellant_kg) / dry_mass_kg))


# ----------------------------------------------------------------------------- mass
@dataclass
class CraftMassLedger:
    """The craft's mass history: dry + propellant + sample [kg]; every burn through Tsiolkovsky
    (:func:`ejecta.thrusters.delta_v_plan`, which includes the layout's efficiency)."""

    dry_kg: float
    propellant_kg: float
    sample_kg: float = 0.0
    spent: dict[str, float] = field(default_factory=dict)
    dv: dict[str, float] = field(default_factory=dict)
    impulse_n_s: float = 0.0

    @property
    def total_kg(self) -> float:
        """Current mass [kg]."""
        return self.dry_kg + self.propellant_kg + self.sample_kg

    def burn(self, ctx: MissionContext, dv_N: np.ndarray, phase: str, failed: int = -1) -> bool:
        """Fly one impulsive burn ``dv_N`` [m/s] along the layout's most efficient body axis
        (free attitude) and book its propellant under ``phase``: the allocation of
        :func:`ejecta.thrusters.delta_v_plan` along that axis (efficiency ``eta``, cached per
        failed thruster by :meth:`MissionContext.best_attitude`), then the rocket equation
        ``m_p = m (1 - exp(-|dv| / (eta Isp g0)))`` with the current mass. Returns False when
        the remaining thrusters cannot make it or the propellant is short (nothing is booked;
        the burn is not flown)."""
        dv = float(np.linalg.norm(dv_N))
        self.spent.setdefault(phase, 0.0)
        self.dv.setdefault(phase, 0.0)
        if dv == 0.0:
            return True
        _dir, eta = ctx.best_attitude(failed)
        if eta <= 0.0:
            return False
        isp = ctx.scenario.terminal.isp_s
        kg = tsiolkovsky_kg(self.total_kg, dv / eta, isp)
        if kg > self.propellant_kg:
            return False
        self.book(phase, kg, dv / eta, kg * isp * G0)
        return True

    def book(self, phase: str, kg: float, dv_cost: float, impulse: float = 0.0) -> None:
        """Book propellant [kg] and propellant-equivalent Delta-v [m/s] under ``phase``."""
        self.propellant_kg -= kg
        self.spent[phase] = self.spent.get(phase, 0.0) + kg
        self.dv[phase] = self.dv.get(phase, 0.0) + dv_cost
        self.impulse_n_s += impulse


def tsiolkovsky_kg(mass_kg: float, dv_m_s: float, isp_s: float) -> float:
    """Propellant [kg] for ``dv_m_s`` from ``mass_kg``: m (1 - exp(-dv / (Isp g0)))."""
    return float(mass_kg * (1.0 - np.exp(-dv_m_s / (isp_s * G0))))


# ----------------------------------------------------------------------------- 1. detect
@dataclass
class Detection:
    """Outcome of the mothership's search: when and from where the particle was first seen."""

    detected: bool
    t_detect: float = np.nan
    range_m: float = np.nan
    observer_pos: np.ndarray = field(default_factory=lambda: np.full(3, np.nan))


def detect(
    ctx: MissionContext, traj: Trajectory, diameter: float, cfg: MothershipConfig
) -> Detection:
    """Phase 1: the mothership's camera images every ``camera_cadence_s`` from launch.

    The environment room's ``observe`` (nadir camera, field of view, brightness limit with the
    Lambert-sphere phase function, eclipse, occultation) on the mothership model of
    ``ctx.observation`` (the same orbit as :attr:`MissionContext.mothership`); the detection is
    confirmed at the frame where the particle has been seen ``min_track_frames`` times."""
    t0 = traj.times[0]
    t_stop = min(traj.t_end, t0 + cfg.detect_window_s)
    times = np.arange(t0 + cfg.camera_cadence_s, t_stop + 1e-9, cfg.camera_cadence_s)
    if times.size == 0:
        return Detection(False)
    r_p = traj.state_at(times)[:, :3]
    res = observe(
        r_p[None],
        times,
        np.ones((1, times.size), dtype=bool),
        np.array([diameter]),
        ctx.body,
        ctx.observation,
        ctx.sun,
    )
    hits = np.asarray(res["detected"][0], dtype=bool)
    vis = np.cumsum(hits) >= cfg.min_track_frames
    if not vis.any():
        return Detection(False)
    k = int(np.argmax(vis))
    r_m = ctx.mothership.position(times[k])
    return Detection(True, float(times[k]), float(np.linalg.norm(r_p[k] - r_m)), r_m)


def estimate_diameter(diameter_m: float, sigma_ln: float, rng: np.random.Generator) -> float:
    """The mothership's photometric diameter estimate [m]: ``D exp(sigma_ln N(0, 1))`` (stated
    model: brightness gives D sqrt(albedo x phase function), whose particle-to-particle spread
    is the assumed ``sigma_ln``). Every size decision (dispatch policy, grappler member) uses
    it, never the true diameter."""
    return float(diameter_m * np.exp(sigma_ln * rng.standard_normal()))


def mothership_estimate(
    truth: Trajectory, t: float, cfg: TrackingConfig, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The mothership's estimate (6,) of the particle at ``t`` and its covariance (6, 6): truth
    plus a draw from ``P_det`` (module docstring; stated model, ``init_sigma_*``)."""
    sig = np.array([cfg.init_sigma_pos_m] * 3 + [cfg.init_sigma_vel_m_s] * 3)
    return truth.state_at(t) + sig * rng.standard_normal(6), np.diag(sig**2)


def craft_fix(
    truth_state: np.ndarray, cfg: TrackingConfig, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """The daughter's own navigation fix (6,), (6, 6): truth plus a draw from
    ``diag(craft_sigma_pos_m^2, craft_sigma_vel_m_s^2)`` (stated model, module docstring)."""
    sig = np.array([cfg.craft_sigma_pos_m] * 3 + [cfg.craft_sigma_vel_m_s] * 3)
    return np.asarray(truth_state, float) + sig * rng.standard_normal(6), np.diag(sig**2)


# ----------------------------------------------------------------------------- prediction
def predict(
    ctx: MissionContext, est: np.ndarray, t: float, span: float, dt: float
) -> Trajectory | None:
    """The particle's predicted path from an estimate (6,) at ``t`` [s], in the known field.

    A particle in flight is above the surface: an estimate that lies inside the body is moved
    radially to 1 m above the local surface (the constraint the estimator knows) before it is
    propagated; ``None`` if even that fails."""
    r = np.asarray(est[:3], float)
    for attempt in range(2):
        try:
            return ctx.propagate(r, est[3:], t, max(span, dt), dt)
        except dynamics.StartInsideBodyError:
            if attempt:
                return None
            rad = float(ctx.surface_radius(r[None], np.array([t]))[0]) + 1.0
            r = r / np.linalg.norm(r) * max(rad, float(np.linalg.norm(r)))
    return None  # pragma: no cover


def propagate_covariance(
    ctx: MissionContext, est: np.ndarray, P: np.ndarray, t0: float, t1: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """Mean (6,) and covariance (6, 6) of an estimate propagated from ``t0`` to ``t1`` [s] in the
    known field: ``P1 = Phi P Phi^T`` with the state-transition matrix by central differences
    (steps 0.5 m, 0.05 mm/s; one batched propagation of 13 states). ``None`` if the estimate
    does not reach ``t1`` (predicted impact)."""
    if t1 <= t0:
        return np.asarray(est, float).copy(), np.asarray(P, float).copy()
    h = np.array([0.5] * 3 + [5e-5] * 3)
    pert = np.vstack((est, est + np.diag(h), est - np.diag(h)))
    # keep the perturbed starts above the surface: shift the position steps outwards
    try:
        grid, states, valid, _out = ctx.propagate_many(
            pert[:, :3], pert[:, 3:], t0, t1 - t0, t1 - t0
        )
    except ValueError:
        return None
    if not valid[:, -1].all():
        return None
    end = states[:, -1, :]
    phi = (end[1:7] - end[7:13]).T / (2.0 * h)[None, :]
    return end[0], phi @ P @ phi.T


# ----------------------------------------------------------------------------- 2. schedule
@dataclass
class Assignment:
    """Which daughter goes (``-1``: none can) and the scheduler's coarse Delta-v estimate."""

    daughter: int
    dv_estimate_m_s: float = np.nan
    reason: str = ""


def lambert_both(
    ctx: MissionContext,
    craft: np.ndarray,
    r1: np.ndarray,
    tgt: np.ndarray,
    tof: np.ndarray,
    planner: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Both zero-rev branches (prograde and retrograde about z_N); per row the one with the
    smaller departure + arrival Delta-v, and whether it is the prograde one. Needed because
    daughters fly polar orbits, where 'prograde' about the spin pole is no preference."""
    a1, a2, sa = ctx.lambert(r1, tgt[:, :3], tof, prograde=True, planner=planner)
    b1, b2, sb = ctx.lambert(r1, tgt[:, :3], tof, prograde=False, planner=planner)
    ca = np.linalg.norm(a1 - craft[3:], axis=1) + np.linalg.norm(tgt[:, 3:] - a2, axis=1)
    cb = np.linalg.norm(b1 - craft[3:], axis=1) + np.linalg.norm(tgt[:, 3:] - b2, axis=1)
    ca = np.where(sa == 0, ca, np.inf)
    cb = np.where(sb == 0, cb, np.inf)
    use_b = cb < ca
    return (
        np.where(use_b[:, None], b1, a1),
        np.where(use_b[:, None], b2, a2),
        np.where(use_b, sb, sa),
        ~use_b,
    )


def best_transfer(
    ctx: MissionContext,
    craft: np.ndarray,
    t_dep: float,
    target: Trajectory,
    guid: GuidanceConfig,
    t_latest: float,
    max_checks: int = 6,
    planner: bool = True,
) -> dict:
    """Cheapest zero-rev Lambert arc from ``craft`` (6,, an estimate) at ``t_dep`` to ``target``
    (a prediction) on a grid of arrival times up to ``t_latest``; returns a dict with ``status``
    ('ok', 'late', 'infeasible', 'dv') and the arc. Constraints: Lambert status; the arc
    (sampled, two-body) stays ``min_altitude_m`` above the local surface of the shape (checked
    for the ``max_checks`` cheapest arcs); total (departure + velocity match) within the
    budget."""
    t_hi = min(t_dep + guid.tof_max_s, t_latest)
    if t_hi <= t_dep + guid.tof_min_s:
        return {"status": PhaseStatus.LATE}
    t_arr = np.linspace(t_dep + guid.tof_min_s, t_hi, guid.n_tof)
    tgt = target.state_at(t_arr)
    r1 = np.broadcast_to(craft[:3], (t_arr.size, 3))
    v1, v2, status, pro = lambert_both(ctx, craft, r1, tgt, t_arr - t_dep, planner)
    dv_dep = np.linalg.norm(v1 - craft[3:], axis=1)
    dv_arr = np.linalg.norm(tgt[:, 3:] - v2, axis=1)
    tof = t_arr - t_dep
    rmin = ctx.arc_min_radius(r1, v1, tgt[:, :3], tof)
    ok = (status == STATUS_OK) & (rmin >= 0.5 * ctx.radius_ref)
    ok &= np.isfinite(dv_dep) & np.isfinite(dv_arr)
    # propellant-equivalent Delta-v: burns are flown along the layout's most efficient axis
    fac = ctx.dv_factor()
    dv_dep = dv_dep * fac
    dv_arr = dv_arr * fac
    cost = np.where(ok, dv_dep + dv_arr, np.inf)
    chosen = -1
    for k in np.argsort(cost)[:max_checks]:
        if not np.isfinite(cost[k]):
            break
        if ctx.arc_clearance(craft[:3], v1[k], t_dep, float(tof[k])) >= guid.min_altitude_m:
            chosen = int(k)
            break
    if chosen < 0:
        return {"status": PhaseStatus.INFEASIBLE}
    k = chosen
    return {
        "status": PhaseStatus.OK if cost[k] <= guid.dv_budget_m_s else PhaseStatus.DV,
        "t_arr": float(t_arr[k]),
        "v1": v1[k].copy(),
        "v2": v2[k].copy(),
        "prograde": bool(pro[k]),
        "dv_dep": float(dv_dep[k]),
        "dv_arr": float(dv_arr[k]),
        "cost": float(cost[k]),
        "r_min": float(rmin[k]),
    }


def schedule(
    ctx: MissionContext,
    fleet: list[Daughter],
    t_now: float,
    prediction: Trajectory,
    guid: GuidanceConfig,
    policy: str = "nearest",
    diameter_est_m: float = np.nan,
) -> Assignment:
    """Phase 2: assign a free daughter that can reach the particle.

    ``prediction`` is the particle's path predicted from the mothership's detection estimate
    (never the truth). A daughter is a candidate if free at ``t_now`` and :func:`best_transfer`
    from its (nominal, catalogued) waiting state finds an arc within budget arriving before the
    predicted end of flight and its grappler covers the *estimated* diameter
    ``diameter_est_m`` (every daughter does when it carries the whole family). Policies:
    ``nearest`` (least Delta-v), ``first_free`` (lowest index among candidates).
    """
    free = [d for d in fleet if d.free_at <= t_now]
    if not free:
        return Assignment(-1, reason="no free daughter")
    if any(d.grappler for d in fleet):
        free = [d for d in free if d.covers(diameter_est_m)]
        if not free:
            return Assignment(-1, reason="no free daughter with a grappler for its size")
    t_latest = prediction.t_end - guid.arrival_margin_s
    best: tuple[float, int] | None = None
    statuses = []
    for d in free:
        tr = best_transfer(ctx, d.state(ctx, t_now), t_now, prediction, guid, t_latest)
        statuses.append(tr["status"])
        if tr["status"] != PhaseStatus.OK:
            continue
        if policy == "first_free":
            return Assignment(d.index, tr["cost"])
        if best is None or tr["cost"] < best[0]:
            best = (tr["cost"], d.index)
    if best is None:
        if all(s == PhaseStatus.LATE for s in statuses):
            return Assignment(-1, reason=PhaseStatus.LATE)
        if PhaseStatus.DV in statuses:
            return Assignment(-1, reason=PhaseStatus.DV)
        return Assignment(-1, reason=PhaseStatus.INFEASIBLE)
    return Assignment(best[1], best[0])


# ----------------------------------------------------------------------------- 3. track
@dataclass
class NavState:
    """The on-board 12-state estimate ``[r_s, v_s, r_p, v_p]`` and covariance at ``t``."""

    t: float
    x: np.ndarray
    P: np.ndarray

    @property
    def craft(self) -> np.ndarray:
        """Craft estimate (6,)."""
        return self.x[:6]

    @property
    def particle(self) -> np.ndarray:
        """Particle estimate (6,)."""
        return self.x[6:]


@dataclass
class Tracking:
    """Result of LOS tracking from the waiting orbit: convergence and the filter history."""

    converged: bool
    t_converged: float = np.nan
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x: np.ndarray = field(default_factory=lambda: np.zeros((0, 12)))
    P: np.ndarray = field(default_factory=lambda: np.zeros((0, 12, 12)))
    sigma_pos_m: float = np.nan
    sigma_vel_m_s: float = np.nan

    def state_at(self, t: float) -> NavState:
        """The filter's estimate at the last epoch at or before ``t``."""
        k = max(0, int(np.searchsorted(self.times, t, side="right")) - 1)
        return NavState(float(self.times[k]), self.x[k].copy(), self.P[k].copy())


def _nav_run(
    ctx: MissionContext,
    craft_truth: np.ndarray,
    particle_truth: np.ndarray,
    times: np.ndarray,
    x0: np.ndarray,
    P0: np.ndarray,
    cfg: TrackingConfig,
    rng: np.random.Generator,
    converge: float,
    landed: bool = False,
) -> TrackResult:
    return nav_track(
        craft_truth,
        particle_truth,
        times,
        mu=ctx.mu,
        noise_rad=cfg.sigma_los_rad,
        filter=cfg.filter,
        seed=int(rng.integers(0, 2**62)),
        x0=x0,
        P0=P0,
        occultation_radius_m=ctx.radius_ref,
        converge_sigma_m=converge,
        landed=landed,
        gravity=ctx.filter_gravity,
        spin=None
        if ctx.filter_gravity is None
        else (float(ctx.body.spin_rate), float(getattr(ctx.body, "spin_accel", 0.0))),
    )


def track(
    ctx: MissionContext,
    truth: Trajectory,
    observer: Trajectory,
    t_start: float,
    cfg: TrackingConfig,
    rng: np.random.Generator,
    prior: tuple[np.ndarray, np.ndarray],
    craft_prior: tuple[np.ndarray, np.ndarray],
) -> Tracking:
    """Phase 3: the daughter's camera gives a line of sight every ``cadence_s``; the nav room's
    filter (``ejecta.nav.track``, the 12-state iterated EKF by default) runs until its particle
    1-sigma RSS position stays below ``converge_pos_m`` (its convergence test).

    The daughter is on its waiting orbit while it tracks. Priors: the daughter's own fix
    ``craft_prior`` (:func:`craft_fix`) and the mothership's detection estimate ``prior`` of the
    particle (:func:`mothership_estimate`)."""
    t_stop = min(truth.t_end, t_start + cfg.max_time_s)
    times = np.arange(t_start, t_stop + 1e-9, cfg.cadence_s)
    if times.size < 3:
        return Tracking(False)
    x0 = np.concatenate((craft_prior[0], prior[0]))
    P0 = np.zeros((12, 12))
    P0[:6, :6] = craft_prior[1]
    P0[6:, 6:] = prior[1]
    res = _nav_run(
        ctx,
        observer.state_at(times),
        truth.state_at(times),
        times,
        x0,
        P0,
        cfg,
        rng,
        cfg.converge_pos_m,
        landed=bool(truth.outcome == dynamics.Outcome.IMPACT and truth.t_end <= t_stop + 1e-9),
    )
    fx = np.asarray(res.filter.x)
    fP = np.asarray(res.filter.P)
    ok = np.isfinite(fx).all(axis=1)
    if not res.converged or res.convergence_time is None:
        return Tracking(False, times=times[ok], x=fx[ok], P=fP[ok])
    tc = float(res.convergence_time)
    k = int(np.searchsorted(times, tc))
    return Tracking(
        True,
        tc,
        times[ok],
        fx[ok],
        fP[ok],
        float(np.sqrt(np.trace(fP[k, 6:9, 6:9]))),
        float(np.sqrt(np.trace(fP[k, 9:12, 9:12]))),
    )


class NavigationLost(RuntimeError):
    """The daughter's filter lost the track during a sortie (:func:`navigate`); the attempt
    ends with "filter not converged"."""


def navigate(
    ctx: MissionContext,
    nav: NavState,
    craft_seg: Trajectory,
    truth: Trajectory,
    t1: float,
    cfg: TrackingConfig,
    rng: np.random.Generator,
) -> NavState:
    """Carry the on-board filter from ``nav.t`` to ``t1`` along the flown (true) craft segment,
    line-of-sight frames every ``cadence_s`` at most; the particle's truth past its end of
    flight is not observed (the estimate is propagated by the filter, then by
    :func:`propagate_covariance`)."""
    t0 = nav.t
    t_obs = min(t1, truth.t_end, craft_seg.t_end)
    if t_obs - t0 < 1.0:
        return nav
    n = int(np.ceil((t_obs - t0) / cfg.cadence_s)) + 1
    times = np.linspace(t0, t_obs, max(n, 2))
    res = _nav_run(
        ctx,
        craft_seg.state_at(times),
        truth.state_at(times),
        times,
        nav.x,
        nav.P,
        cfg,
        rng,
        cfg.converge_pos_m,
    )
    if res.filter.lost:
        # the on-board filter declared itself lost (its own health check): no decision may use
        # its estimate, and its covariance is no prior for the next leg
        raise NavigationLost(f"{res.filter.status} at t = {res.filter.t_lost:.0f} s")
    x = np.asarray(res.filter.x)[-1]
    P = np.asarray(res.filter.P)[-1]
    if not np.isfinite(x).all():
        return nav
    return NavState(float(times[-1]), x.copy(), P.copy())


# ----------------------------------------------------------------------------- 4. intercept
@dataclass
class Intercept:
    """Planned and flown intercept: status, times, burns and the hand-over to the terminal."""

    status: str  # a PhaseStatus: ok | late | landed | infeasible | dv | crashed | propellant
    t_depart: float = np.nan
    t_arrive: float = np.nan
    t_handover: float = np.nan
    dv_depart: float = 0.0
    dv_midcourse: float = 0.0
    n_replans: int = 0
    r_min: float = np.nan
    planned: dict = field(default_factory=dict)
    craft_true: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    nav: NavState | None = None
    path: list[Trajectory] = field(default_factory=list)


def plan_intercept(
    ctx: MissionContext,
    nav: NavState,
    craft_true: np.ndarray,
    truth: Trajectory,
    guid: GuidanceConfig,
    trk_cfg: TrackingConfig,
    mass: CraftMassLedger,
    rng: np.random.Generator,
    handover_s: float,
    failed: int = -1,
    dt_sample: float = 30.0,
) -> Intercept:
    """Phase 4: plan on the estimates, fly in the truth model, re-plan with guidance's planner.

    The particle's estimate at departure is propagated to predict its path; :func:`best_transfer`
    from the craft's estimate picks the cheapest arc arriving ``arrival_margin_s`` before the
    predicted end of flight. The re-plan loop is :func:`ejecta.guidance.closed_loop`'s
    (:func:`~ejecta.guidance.closed_loop.replan_epochs`, the planner of
    :meth:`MissionContext.plan`): at each epoch the filter is carried along the flown arc
    (:func:`navigate`), the particle's fresher estimate re-predicts the aim point at the fixed
    arrival time, and the burn ``v_required - v_estimated`` is applied to the truth. The craft
    coasts in the full gravity model. The terminal phase takes over ``handover_s`` before the
    planned arrival.
    """
    from ejecta.guidance.closed_loop import replan_epochs

    t_dep = nav.t
    # no arrival later than tof_max_s: predict that far (plus the margin), never past it
    span = guid.tof_max_s + guid.arrival_margin_s + 2 * dt_sample
    pred = predict(ctx, nav.particle, t_dep, span, dt_sample)
    if pred is None:
        return Intercept(PhaseStatus.LATE, t_depart=t_dep)
    tr = best_transfer(
        ctx, nav.craft, t_dep, pred, guid, pred.t_end - guid.arrival_margin_s, planner=True
    )
    if tr["status"] != PhaseStatus.OK:
        return Intercept(tr["status"], t_depart=t_dep)
    t_arr = tr["t_arr"]
    t_hand = max(t_dep + 1.0, t_arr - handover_s)
    out = Intercept(PhaseStatus.OK, t_dep, t_arr, t_hand, r_min=tr["r_min"], planned=tr)
    epochs = replan_epochs(t_dep, t_hand, guid.replan_interval_s, guid.min_replan_tof_s)
    if epochs.size == 0:
        epochs = np.array([t_dep])
    r, v, t = craft_true[:3].copy(), craft_true[3:].copy(), t_dep
    prograde = tr["prograde"]
    for j, tk in enumerate(np.append(epochs, t_hand)):
        if truth.t_end < tk:  # the world: the particle's flight ended before this epoch
            out.status = PhaseStatus.LANDED
            return out
        if tk > t:
            seg = ctx.propagate(r, v, t, tk - t, min(dt_sample, tk - t))
            out.path.append(seg)
            if seg.outcome == dynamics.Outcome.IMPACT or seg.t_end < tk - 1e-6:
                out.status = PhaseStatus.CRASHED
                return out
            nav = navigate(ctx, nav, seg, truth, tk, trk_cfg, rng)
            # the filter stopped at the particle's end of flight: coast the estimate on
            if nav.t < tk:
                m = propagate_covariance(ctx, nav.craft, nav.P[:6, :6], nav.t, tk)
                if m is not None:
                    x = nav.x.copy()
                    x[:6] = m[0]
                    nav = NavState(tk, x, nav.P)
            r, v, t = seg.states[-1, :3].copy(), seg.states[-1, 3:].copy(), tk
        if j == len(epochs):  # the hand-over epoch: no burn
            break
        if j == 0:
            v_req = tr["v1"]
        else:
            p = predict(ctx, nav.particle, t, t_arr - t + dt_sample, dt_sample)
            if p is None:
                continue
            v_req = ctx.plan(nav.craft[:3], p.state_at(t_arr)[:3], t_arr - t, prograde)
            if v_req is None:
                continue
        burn = np.asarray(v_req) - nav.craft[3:]
        phase = "intercept" if j == 0 else "midcourse"
        if not mass.burn(ctx, burn, phase, failed):
            out.status = PhaseStatus.PROPELLANT
            return out
        v = v + burn
        x = nav.x.copy()
        x[3:6] += burn
        nav = NavState(nav.t, x, nav.P)
        if j == 0:
            out.dv_depart = mass.dv["intercept"]
        else:
            out.n_replans += 1
    out.dv_midcourse = mass.dv.get("midcourse", 0.0)
    out.craft_true = np.concatenate((r, v))
    out.nav = nav
    return out


# ----------------------------------------------------------------------------- 5. terminal
@dataclass
class Terminal:
    """Terminal phase: the contact state handed to capture, its Delta-v and propellant."""

    reached: bool
    reason: str
    dv: float
    propellant_kg: float
    impulse_n_s: float
    offset_m: float
    rel_speed_m_s: float
    align_err_deg: float
    rel_spin_rad_s: float
    t_contact: float
    failed_thruster: int
    craft_state_end: np.ndarray
    model: str


def accel_function(ctx: MissionContext) -> Callable[[float, np.ndarray], np.ndarray]:
    """``accel_fn(t, r_N) -> (3,)``: the campaign's gravity in the inertial frame
    (:func:`ejecta.dynamics.eom`), for the terminal simulation."""
    f = dynamics.eom(ctx.body, ctx.gravity, frame="inertial")
    zero = np.zeros(3)

    def accel(t: float, r_N: np.ndarray) -> np.ndarray:
        return np.asarray(f(float(t), np.concatenate((np.asarray(r_N, float), zero))))[3:]

    return accel


def terminal_approach(
    ctx: MissionContext,
    t0: float,
    craft_true: np.ndarray,
    nav: NavState,
    truth: Trajectory,
    spin_axis: np.ndarray,
    spin_rate: float,
    cfg: TerminalConfig,
    mass: CraftMassLedger,
    failed: int,
    rng: np.random.Generator,
) -> Terminal | None:
    """Phase 5 (terminal): :func:`ejecta.mission.terminal.simulate_terminal` from the hand-over
    ``t0`` to contact, the on-board estimates (``nav``, the particle's propagated with its
    covariance to ``t0``) as its priors, the particle's truth only moving the world. ``None``
    when the particle's estimate predicts its end of flight before ``t0``."""
    from ejecta.mission import terminal as term_mod

    p_est = propagate_covariance(ctx, nav.particle, nav.P[6:, 6:], nav.t, t0)
    if p_est is None:
        return None
    res = term_mod.simulate_terminal(
        t0_s=t0,
        craft_true=craft_true,
        craft_est=nav.craft,
        craft_cov=nav.P[:6, :6],
        target_true_fn=truth.state_at,
        target_est=p_est[0],
        target_cov=p_est[1],
        spin_axis_true=spin_axis,
        spin_rate_rad_s=spin_rate,
        mass=term_mod.CraftMass(mass.dry_kg, mass.propellant_kg, mass.sample_kg),
        cfg=apply_overrides(cfg, {"failed_thruster": failed}, "failed thruster"),
        accel_fn=accel_function(ctx),
        rng=rng,
    )
    mass.book("terminal", res.propellant_kg, res.dv_m_s)
    return Terminal(
        reached=res.reached,
        reason=res.reason,
        dv=res.dv_m_s,
        propellant_kg=res.propellant_kg,
        impulse_n_s=0.0,
        offset_m=res.contact_offset_m,
        rel_speed_m_s=res.closing_speed_m_s,
        align_err_deg=res.align_err_deg,
        rel_spin_rad_s=res.rel_spin_rad_s,
        t_contact=res.t_end_s,
        failed_thruster=failed,
        craft_state_end=np.asarray(res.craft_state_end, float),
        model="simulated",
    )


# ----------------------------------------------------------------------------- 6. capture
def capture(
    ctx: MissionContext,
    term: Terminal,
    spin_rate: float,
    diameter: float,
    rng: np.random.Generator,
    grappler: str = "",
) -> tuple[bool, str, float]:
    """Phase 5 (capture): from the simulated contact state (lateral offset, closing speed,
    misalignment, relative spin, diameter). With the grappler's measured envelope the capture
    probability p decides by a Bernoulli draw; a contact state outside its measured range is a
    failure ("outside capture envelope"), never clamped. With ``capture.model = "mujoco"`` one
    full simulation runs. A daughter carrying one member (``grappler``) sent to a rock that member
    is not measured for (the size estimate was wrong) fails: "grappler size mismatch". Returns
    (captured, detail, p)."""
    if grappler:
        try:
            right = default_design_for(diameter).name
        except ValueError:
            right = "none"
        if right != grappler:
            return False, f"grappler size mismatch ({grappler} sent, {right} needed)", 0.0
    if ctx.envelope is not None:
        p = ctx.capture_probability(
            term.offset_m, term.rel_speed_m_s, term.rel_spin_rad_s, diameter, term.align_err_deg
        )
        if not np.isfinite(p):
            return False, "outside capture envelope", np.nan
        ok = bool(rng.random() < p)
        return ok, "" if ok else f"grappler did not hold the rock (envelope p={p:.2f})", p
    ok = ctx.capture_mujoco(
        term.offset_m, term.rel_speed_m_s, term.rel_spin_rad_s, diameter, rng, term.align_err_deg
    )
    return ok, "" if ok else "grappler did not hold the rock (mujoco)", np.nan


# ----------------------------------------------------------------------------- 7. return
@dataclass
class Return:
    """Return transfer to the mothership, up to the docking hand-over."""

    status: str  # a PhaseStatus: ok | infeasible | dv | crashed | propellant
    dv: float = 0.0
    t_depart: float = np.nan
    t_arrive: float = np.nan
    t_handover: float = np.nan
    craft_true: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    craft_est: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    craft_cov: np.ndarray = field(default_factory=lambda: np.eye(6))
    path: list[Trajectory] = field(default_factory=list)


def return_transfer(
    ctx: MissionContext,
    craft_true: np.ndarray,
    t0: float,
    cfg: ReturnConfig,
    guid: GuidanceConfig,
    trk_cfg: TrackingConfig,
    mass: CraftMassLedger,
    rng: np.random.Generator,
    handover_s: float,
    failed: int = -1,
    dt_sample: float = 30.0,
    via_waypoint: bool = True,
) -> Return:
    """Phase 6: Lambert transfer from the craft's navigation fix (:func:`craft_fix`) to the one
    mothership (its state :meth:`MothershipModel.state`, broadcast to the fleet), flown in the
    truth field, one mid-course correction half-way from a fresh fix; hands over to docking
    ``handover_s`` before arrival.

    When every direct zero-rev arc passes through the body or below ``min_altitude_m`` (the
    mothership on the far side of a low capture point), the craft first climbs to a waypoint
    at the mothership's orbit radius above its own position (cheapest clear arc), then plans
    the direct transfer again from there (``via_waypoint``)."""
    est, P = craft_fix(craft_true, trk_cfg, rng)
    t_arr = t0 + np.linspace(cfg.tof_min_s, cfg.tof_max_s, cfg.n_tof)
    ms = ctx.mothership.state(t_arr)
    r1 = np.broadcast_to(est[:3], (t_arr.size, 3))
    v1, v2, status, pro = lambert_both(ctx, est, r1, ms, t_arr - t0, planner=False)
    rmin = ctx.arc_min_radius(r1, v1, ms[:, :3], t_arr - t0)
    ok = (status == STATUS_OK) & (rmin >= 0.5 * ctx.radius_ref)
    fac = ctx.dv_factor()
    cost = fac * np.where(
        ok, np.linalg.norm(v1 - est[3:], axis=1) + np.linalg.norm(ms[:, 3:] - v2, axis=1), np.inf
    )
    start_alt = float(
        np.linalg.norm(est[:3]) - ctx.surface_radius(est[None, :3], np.array([t0]))[0]
    )
    need = min(guid.min_altitude_m, start_alt - 0.5)
    k = -1
    for j in np.argsort(cost)[:6]:
        if not np.isfinite(cost[j]):
            break
        if ctx.arc_clearance(est[:3], v1[j], t0, float(t_arr[j] - t0)) >= need:
            k = int(j)
            break
    if k < 0 and via_waypoint:
        return _return_via_waypoint(
            ctx, craft_true, est, t0, need, cfg=cfg, guid=guid, trk_cfg=trk_cfg, mass=mass,
            rng=rng, handover_s=handover_s, failed=failed, dt_sample=dt_sample,
        )  # fmt: skip
    if k < 0:
        return Return(PhaseStatus.INFEASIBLE, t_depart=t0)
    if cost[k] > guid.dv_budget_m_s:
        return Return(PhaseStatus.DV, dv=float(cost[k]), t_depart=t0)
    ta = float(t_arr[k])
    t_hand = max(t0 + 1.0, ta - handover_s)
    out = Return(PhaseStatus.OK, t_depart=t0, t_arrive=ta, t_handover=t_hand)
    dv0 = mass.dv.get("return", 0.0)
    burn = v1[k] - est[3:]
    if not mass.burn(ctx, burn, "return", failed):
        return Return(PhaseStatus.PROPELLANT, t_depart=t0)
    r, v = craft_true[:3].copy(), craft_true[3:] + burn
    t_mid = 0.5 * (t0 + t_hand)
    seg = ctx.propagate(r, v, t0, t_mid - t0, dt_sample)
    out.path.append(seg)
    if seg.outcome == dynamics.Outcome.IMPACT or seg.t_end < t_mid - 1e-6:
        out.status = PhaseStatus.CRASHED
        return out
    r, v = seg.states[-1, :3], seg.states[-1, 3:]
    est, P = craft_fix(seg.states[-1], trk_cfg, rng)
    v1b = ctx.plan(est[:3], ms[k, :3], ta - t_mid, bool(pro[k]), planner=False)
    if v1b is not None:
        burn = v1b - est[3:]
        if not mass.burn(ctx, burn, "return", failed):
            out.status = PhaseStatus.PROPELLANT
            return out
        v = v + burn
    seg = ctx.propagate(r, v, t_mid, t_hand - t_mid, dt_sample)
    out.path.append(seg)
    if seg.outcome == dynamics.Outcome.IMPACT or seg.t_end < t_hand - 1e-6:
        out.status = PhaseStatus.CRASHED
        return out
    out.craft_true = seg.states[-1].copy()
    out.craft_est, out.craft_cov = craft_fix(out.craft_true, trk_cfg, rng)
    out.dv = mass.dv.get("return", 0.0) - dv0
    return out


def _return_via_waypoint(
    ctx: MissionContext,
    craft_true: np.ndarray,
    est: np.ndarray,
    t0: float,
    need: float,
    *,
    cfg: ReturnConfig,
    guid: GuidanceConfig,
    trk_cfg: TrackingConfig,
    mass: CraftMassLedger,
    rng: np.random.Generator,
    handover_s: float,
    failed: int,
    dt_sample: float,
) -> Return:
    """First leg of a two-leg return: climb to ``R_ms * r_hat`` (the mothership's orbit radius
    above the craft's estimated position) on the cheapest arc whose clearance is at least
    ``need`` [m], then the direct transfer from there (:func:`return_transfer` with
    ``via_waypoint=False``); the keywords as in :func:`return_transfer`."""
    R = ctx.scenario.mothership.orbit_radius_m
    wp = est[:3] / np.linalg.norm(est[:3]) * R
    tof = np.linspace(cfg.tof_min_s, 0.5 * cfg.tof_max_s, cfg.n_tof)
    r1 = np.broadcast_to(est[:3], (tof.size, 3))
    tgt = np.broadcast_to(np.r_[wp, 0.0, 0.0, 0.0], (tof.size, 6))
    v1, _v2, status, _pro = lambert_both(ctx, est, r1, tgt, tof, planner=False)
    cost = np.where(status == STATUS_OK, np.linalg.norm(v1 - est[3:], axis=1), np.inf)
    k = -1
    for j in np.argsort(cost)[:8]:
        if not np.isfinite(cost[j]):
            break
        if ctx.arc_clearance(est[:3], v1[j], t0, float(tof[j])) >= need:
            k = int(j)
            break
    if k < 0:
        return Return(PhaseStatus.INFEASIBLE, t_depart=t0)
    if ctx.dv_factor() * cost[k] > guid.dv_budget_m_s:
        return Return(PhaseStatus.DV, dv=float(ctx.dv_factor() * cost[k]), t_depart=t0)
    dv0 = mass.dv.get("return", 0.0)
    burn = v1[k] - est[3:]
    if not mass.burn(ctx, burn, "return", failed):
        return Return(PhaseStatus.PROPELLANT, t_depart=t0)
    t1 = t0 + float(tof[k])
    seg = ctx.propagate(craft_true[:3], craft_true[3:] + burn, t0, t1 - t0, dt_sample)
    if seg.outcome == dynamics.Outcome.IMPACT or seg.t_end < t1 - 1e-6:
        return Return(PhaseStatus.CRASHED, t_depart=t0, path=[seg])
    out = return_transfer(
        ctx, seg.states[-1], t1, cfg, guid, trk_cfg, mass, rng, handover_s, failed, dt_sample,
        via_waypoint=False,
    )  # fmt: skip
    out.t_depart = t0
    out.path.insert(0, seg)
    out.dv = mass.dv.get("return", 0.0) - dv0
    return out


@dataclass
class Docking:
    """Docking at the mothership and the sample transfer."""

    docked: bool
    reason: str
    miss_m: float
    dv: float
    propellant_kg: float
    t_docked: float
    t_transferred: float
    transferred: bool
    model: str


def docking_port_axis(ms_state: np.ndarray) -> np.ndarray:
    """Outward axis of the mothership's docking port: nadir (towards the body), the side the
    daughters come back from (a stated design choice)."""
    r = np.asarray(ms_state[:3], float)
    return -r / np.linalg.norm(r)


def dock(
    ctx: MissionContext,
    ret: Return,
    cfg: TerminalConfig,
    ret_cfg: ReturnConfig,
    mass: CraftMassLedger,
    failed: int,
    rng: np.random.Generator,
) -> tuple[Docking, float]:
    """Phase 6 (docking): :func:`ejecta.mission.terminal.simulate_docking` against the port of
    the one mothership (its state function is the target truth; its own estimate is known to
    1 mm / 0.01 mm/s, a cooperative target broadcasting its ephemeris), within the terminal
    config's ``dock_tol_*``. Sample transfer: ``transfer_time_s`` after docking; it succeeds
    when the craft is latched within tolerance with the sample aboard (the check). Returns the
    docking and its closing speed at contact [m/s]."""
    from ejecta.mission import terminal as term_mod

    ms0 = ctx.mothership.state(ret.t_handover)
    res = term_mod.simulate_docking(
        t0_s=ret.t_handover,
        craft_true=ret.craft_true,
        craft_est=ret.craft_est,
        craft_cov=ret.craft_cov,
        target_true_fn=ctx.mothership.state,
        target_est=ms0,
        target_cov=np.diag([1e-6] * 3 + [1e-10] * 3),
        port_axis=docking_port_axis(ms0),
        mass=term_mod.CraftMass(mass.dry_kg, mass.propellant_kg, mass.sample_kg),
        cfg=apply_overrides(cfg, {"failed_thruster": failed}, "failed thruster"),
        accel_fn=accel_function(ctx),
        rng=rng,
    )
    mass.book("docking", res.propellant_kg, res.dv_m_s)
    d = Docking(
        docked=res.reached,
        reason=res.reason,
        miss_m=res.contact_offset_m,
        dv=res.dv_m_s,
        propellant_kg=res.propellant_kg,
        t_docked=res.t_end_s,
        t_transferred=res.t_end_s + ret_cfg.transfer_time_s,
        transferred=bool(res.reached and mass.sample_kg > 0),
        model="simulated",
    )
    return d, float(res.closing_speed_m_s)

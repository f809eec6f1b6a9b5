"""One capture attempt end to end: the timeline of :mod:`ejecta.mission.phases` chained.

:func:`run_attempt` is a pure function of ``(scenario, index)``: its random stream is
``ejecta.seeding.case_rng(seed, index)``, so the row it returns does not depend on which worker
runs it or when (wall-clock columns ``wall_*`` aside).

What physics runs, per phase (also printed by the report):

1. **particle**: the environment room's launch draw, propagated in the campaign's gravity field.
2. **detect**: ``ejecta.environment.observe`` from the one mothership (ephemeris Sun).
3. **schedule**: the mothership's detection estimate, propagated in the known field; Lambert arcs
   from the daughters' catalogued waiting states.
4. **track**: ``ejecta.nav.track`` (12-state iterated EKF, line of sight) from the waiting orbit,
   the mothership's estimate as prior.
5. **intercept**: separation (docked daughters), Lambert departure from the craft's estimate,
   guidance's re-plan loop (exact Lambert or surrogate) with the filter carried along the flown
   arc; every burn through ``ejecta.thrusters.delta_v_plan`` (Tsiolkovsky, mass history).
6. **terminal**: ``ejecta.mission.terminal.simulate_terminal`` (6-DOF ZEM/ZEV, close-range camera
   and rangefinder, thruster layout, PWM) from ``terminal.handover_s`` before arrival to contact.
7. **capture**: the grappler's measured envelope at the simulated contact state (out of range =
   failure), or one MuJoCo run.
8. **return / dock**: Lambert to the mothership in the truth field with a mid-course fix,
   ``simulate_docking`` against the port; the sample's mass aboard from capture on; sample
   transfer time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ejecta.dynamics import Outcome
from ejecta.mission import phases as ph
from ejecta.mission.config import MissionScenario
from ejecta.mission.context import MissionContext, Trajectory, get_context
from ejecta.mission.status import FailureReason, PhaseStatus
from ejecta.seeding import case_rng

#: Columns every attempt row has (and their order in the Parquet table).
COLUMNS: tuple[str, ...] = (
    "attempt",
    "success",
    "failure_reason",
    "failure_detail",
    "preset",
    "particle_diameter_m",
    "particle_mass_kg",
    "particle_speed_m_s",
    "particle_spin_rad_s",
    "particle_fate",
    "flight_time_s",
    "t_launch_s",
    "t_detect_s",
    "detect_range_m",
    "daughter",
    "grappler",
    "diameter_est_m",
    "t_converged_s",
    "t_depart_s",
    "t_arrive_s",
    "t_contact_s",
    "t_docked_s",
    "t_transferred_s",
    "est_err_particle_m",
    "est_err_craft_m",
    "est_sigma_particle_m",
    "arrival_miss_m",
    "dv_separation_m_s",
    "dv_intercept_m_s",
    "dv_midcourse_m_s",
    "dv_terminal_m_s",
    "dv_return_m_s",
    "dv_docking_m_s",
    "dv_total_m_s",
    "propellant_separation_kg",
    "propellant_intercept_kg",
    "propellant_terminal_kg",
    "propellant_return_kg",
    "propellant_docking_kg",
    "propellant_kg",
    "propellant_left_kg",
    "impulse_n_s",
    "failed_thruster",
    "n_replans",
    "terminal_model",
    "contact_offset_m",
    "contact_closing_speed_m_s",
    "align_err_deg",
    "contact_rel_spin_rad_s",
    "capture_p",
    "dock_miss_m",
    "dock_closing_speed_m_s",
    "sample_mass_kg",
    "n_lambert_surrogate",
    "n_lambert_exact",
    "wall_particle_s",
    "wall_detect_s",
    "wall_schedule_s",
    "wall_track_s",
    "wall_intercept_s",
    "wall_terminal_s",
    "wall_return_s",
    "wall_total_s",
)
#: The phases timed in the ``wall_*`` columns.
WALL_PHASES: tuple[str, ...] = (
    "particle",
    "detect",
    "schedule",
    "track",
    "intercept",
    "terminal",
    "return",
)
#: One line per phase on what physics runs (printed by the report).
PHASE_PHYSICS: tuple[tuple[str, str], ...] = (
    (
        "particle",
        "ejecta.environment.sample_launches draw; truth propagated by "
        "ejecta.dynamics.propagate_batch in the campaign gravity field (fast grid / polyhedron)",
    ),
    (
        "detect",
        "ejecta.environment.observe from the one mothership (environment Mothership, "
        "ephemeris Sun): field of view, Lambert-sphere brightness, eclipse, occultation",
    ),
    (
        "schedule",
        "mothership's detection estimate (truth + N(0, P_det), stated) propagated in "
        "the known field; zero-rev Lambert arcs from the daughters' catalogued states",
    ),
    (
        "track",
        "ejecta.nav.track, 12-state iterated EKF on line-of-sight frames; priors: the "
        "mothership's estimate and the daughter's own fix (1 m / 1 mm/s, assumed)",
    ),
    (
        "intercept",
        "separation (docked), Lambert departure from the craft's estimate, "
        "guidance.closed_loop re-plan loop (exact Lambert or surrogate) on the filter carried "
        "along the flown arc; burns through thrusters.delta_v_plan (Tsiolkovsky, mass history)",
    ),
    (
        "terminal",
        "ejecta.mission.terminal.simulate_terminal: 6-DOF ZEM/ZEV, camera bearing + "
        "rangefinder EKF, spin-axis estimate, thruster layout/allocator/PWM, Tsiolkovsky",
    ),
    (
        "capture",
        "grappler measured envelope at the simulated contact state (outside its range "
        "= failure), or ejecta.grappler.run_capture (MuJoCo)",
    ),
    (
        "return",
        "Lambert to the mothership from the craft's fix, truth-field coast, mid-course "
        "fix; the sample's mass aboard",
    ),
    (
        "dock",
        "ejecta.mission.terminal.simulate_docking against the mothership's port; sample "
        "transfer time and check",
    ),
)
_FATES = {Outcome.TIMEOUT: "in flight", Outcome.IMPACT: "impact", Outcome.ESCAPE: "escape"}
_PHASE_KG = ("separation", "intercept", "terminal", "return", "docking")


@dataclass
class AttemptDetail:
    """Everything of one attempt that the report's timeline and 3D view need."""

    row: dict[str, Any]
    particle: Trajectory | None = None
    observer: Trajectory | None = None
    outbound: list[Trajectory] = field(default_factory=list)
    inbound: list[Trajectory] = field(default_factory=list)
    mothership: np.ndarray | None = None  # (T, 7): t, state


def _empty_row(index: int, preset: str) -> dict[str, Any]:
    row: dict[str, Any] = {c: np.nan for c in COLUMNS}
    row.update(
        attempt=index,
        success=False,
        failure_reason="",
        failure_detail="",
        preset=preset,
        particle_fate="",
        daughter=-1,
        grappler="",
        failed_thruster=-1,
        n_replans=0,
        terminal_model="",
        sample_mass_kg=0.0,
        impulse_n_s=0.0,
    )
    for k in ("separation", "intercept", "midcourse", "terminal", "return", "docking"):
        row[f"dv_{k}_m_s"] = 0.0
    for k in _PHASE_KG:
        row[f"propellant_{k}_kg"] = 0.0
    row["dv_total_m_s"] = 0.0
    row["propellant_kg"] = 0.0
    return row


def _sample_orbit(
    d: ph.Daughter, ctx: MissionContext, t0: float, t1: float, dt: float
) -> Trajectory:
    times = np.arange(t0, t1 + dt, dt)
    return Trajectory(times, d.state(ctx, times), Outcome.TIMEOUT)


def _size_rng(rng: np.random.Generator) -> np.random.Generator:
    """A stream for the size estimate derived from the attempt's seed, consuming nothing of it."""
    ss = rng.bit_generator.seed_seq
    return np.random.default_rng(
        np.random.SeedSequence(ss.entropy, spawn_key=(*ss.spawn_key, 0x5A1E))
    )


class _Stop(Exception):
    """The chain of an attempt ended early: its failure reason and detail (see :func:`_finish`)."""

    def __init__(self, reason: str, detail: str = "") -> None:
        super().__init__(reason)
        self.reason = reason
        self.detail = detail


@dataclass
class _Attempt:
    """The running state of one attempt, shared by its phases: the row being filled, the mass
    ledger, the report's trajectories, the phase wall-clock timers and the daughter sent."""

    scen: MissionScenario
    ctx: MissionContext
    rng: np.random.Generator
    row: dict[str, Any]
    out: AttemptDetail
    mass: ph.CraftMassLedger
    wall0: float
    count0: tuple[int, int]
    walls: dict[str, float] = field(default_factory=dict)
    busy: list[ph.Daughter] = field(default_factory=list)
    ev: dict = field(default_factory=dict)
    t_w: float = 0.0

    def tick(self, name: str) -> None:
        """Add the wall time since the last tick to phase ``name``."""
        now = time.perf_counter()
        self.walls[name] = self.walls.get(name, 0.0) + now - self.t_w
        self.t_w = now


def run_attempt(
    scenario: MissionScenario,
    index: int,
    *,
    context: MissionContext | None = None,
    providers: MissionContext | None = None,
    fleet: list[ph.Daughter] | None = None,
    event: dict | None = None,
    rng: np.random.Generator | None = None,
    detail: bool = False,
) -> dict[str, Any] | AttemptDetail:
    """Run attempt ``index`` of ``scenario`` and return its row (or an :class:`AttemptDetail`).

    Parameters
    ----------
    scenario : MissionScenario
    index : int
        Attempt number; seeds the stream ``case_rng(seed, index)``.
    context : MissionContext, optional
        Resolved models (cached per process when omitted); ``providers`` is its old name.
    fleet : list of Daughter, optional
        Shared fleet (days mode); a fresh all-free fleet when omitted. The assigned daughter's
        ``free_at`` is updated.
    event : dict, optional
        A pre-drawn ejection event (days mode); drawn from the stream when omitted.
    rng : numpy Generator, optional
        Overrides the per-attempt stream (days mode).
    detail : bool
        Also return trajectories for the report.
    """
    if index < 0:
        raise ValueError(f"index must be >= 0, got {index}")
    ctx = context or providers or get_context(scenario)
    row = _empty_row(index, scenario.environment.preset)
    att = _Attempt(
        scen=scenario,
        ctx=ctx,
        rng=rng if rng is not None else case_rng(scenario.campaign.seed, index),
        row=row,
        out=AttemptDetail(row),
        mass=ph.CraftMassLedger(scenario.fleet.dry_mass_kg, scenario.fleet.propellant_kg),
        wall0=time.perf_counter(),
        count0=(ctx.counters["surrogate"], ctx.counters["exact"]),
    )
    try:
        _chain(att, fleet, event)
    except _Stop as stop:
        return _finish(att, stop.reason, stop.detail, detail)
    except ph.NavigationLost as lost:
        # the daughter's own filter gave up (its health check): the sortie ends on it
        reason = FailureReason.FILTER_NOT_CONVERGED
        return _finish(att, reason, f"on-board filter lost: {lost}", detail)
    return _finish(att, "", "", detail)


def _chain(att: _Attempt, fleet: list[ph.Daughter] | None, event: dict | None) -> None:
    """The phases in order; a phase that ends the attempt raises :class:`_Stop`."""
    truth = _particle(att, event)
    det, est_det = _detect(att, truth)
    fleet = fleet if fleet is not None else ph.make_fleet(att.scen.fleet)
    dau = _schedule(att, fleet, truth, det, est_det)
    observer, trk = _track(att, dau, truth, det, est_det)
    failed = _failed_thruster(att)
    nav, craft_true = _separate(att, dau, trk, observer, truth, failed)
    icp = _intercept(att, dau, nav, craft_true, truth, failed)
    term = _terminal(att, icp, truth, failed)
    _capture(att, term, dau)
    _return_and_dock(att, term, dau, failed)


# ----------------------------------------------------------------------------- the phases
def _particle(att: _Attempt, event: dict | None) -> Trajectory:
    """The ejection event (drawn, or given in days mode) and the particle's truth."""
    att.t_w = time.perf_counter()
    ev, row = att.ev, att.row
    ev.update(event if event is not None else att.ctx.draw_event(att.rng))
    if "spin_axis_N" not in ev:
        ax = att.rng.standard_normal(3)
        ev["spin_axis_N"] = ax / np.linalg.norm(ax)
    row.update(
        particle_diameter_m=ev["diameter_m"],
        particle_mass_kg=ev["mass_kg"],
        particle_speed_m_s=ev["speed_m_s"],
        particle_spin_rad_s=ev["spin_rad_s"],
        t_launch_s=ev["t_launch_s"],
    )
    truth = att.ctx.propagate(
        ev["r0_N"], ev["v0_N"], ev["t_launch_s"], att.scen.environment.max_flight_s, 30.0
    )
    row["particle_fate"] = _FATES.get(truth.outcome, str(truth.outcome))
    row["flight_time_s"] = truth.t_end - ev["t_launch_s"]
    att.out.particle = truth
    att.tick("particle")
    return truth


def _detect(att: _Attempt, truth: Trajectory) -> tuple[ph.Detection, tuple[np.ndarray, np.ndarray]]:
    """Phase 1: the mothership's detection and its estimate, the prior of all that follows."""
    det = ph.detect(att.ctx, truth, att.ev["diameter_m"], att.scen.mothership)
    att.tick("detect")
    if not det.detected:
        raise _Stop(FailureReason.NOT_DETECTED)
    att.row["t_detect_s"] = det.t_detect
    att.row["detect_range_m"] = det.range_m
    return det, ph.mothership_estimate(truth, det.t_detect, att.scen.tracking, att.rng)


def _schedule(
    att: _Attempt,
    fleet: list[ph.Daughter],
    truth: Trajectory,
    det: ph.Detection,
    est_det: tuple[np.ndarray, np.ndarray],
) -> ph.Daughter:
    """Phase 2: the dispatch policy on the size estimate, then the daughter assigned."""
    scen, row = att.scen, att.row
    policy = scen.days.policy
    # size decisions use the mothership's photometric estimate, from a stream of its own (the
    # other draws of the attempt do not move when the estimate's model changes)
    d_est = ph.estimate_diameter(
        att.ev["diameter_m"], scen.mothership.size_sigma_ln, _size_rng(att.rng)
    )
    row["diameter_est_m"] = d_est
    if policy == "min_size" and d_est < scen.days.min_diameter_m:
        raise _Stop(FailureReason.NO_FEASIBLE_INTERCEPT, "policy: below min_diameter_m")
    guid = scen.guidance
    span = guid.tof_max_s + guid.arrival_margin_s + 60.0  # no arrival later than tof_max_s
    coarse = ph.predict(att.ctx, est_det[0], det.t_detect, span, 30.0)
    if coarse is None:
        raise _Stop(FailureReason.NO_FEASIBLE_INTERCEPT, "schedule: predicted inside the body")
    asg = ph.schedule(att.ctx, fleet, det.t_detect, coarse, guid, policy, d_est)
    att.tick("schedule")
    if asg.daughter < 0:
        reason = {
            PhaseStatus.LATE: (
                FailureReason.PARTICLE_LANDED_FIRST
                if truth.outcome == Outcome.IMPACT
                else FailureReason.NO_FEASIBLE_INTERCEPT
            ),
            PhaseStatus.DV: FailureReason.DV_EXCEEDED,
        }.get(asg.reason, FailureReason.NO_FEASIBLE_INTERCEPT)
        raise _Stop(reason, f"schedule: {asg.reason}")
    row["daughter"] = asg.daughter
    dau = fleet[asg.daughter]
    row["grappler"] = dau.grappler
    att.mass.dry_kg = dau.dry_mass_kg
    return dau


def _track(
    att: _Attempt,
    dau: ph.Daughter,
    truth: Trajectory,
    det: ph.Detection,
    est_det: tuple[np.ndarray, np.ndarray],
) -> tuple[Trajectory, ph.Tracking]:
    """Phase 3: the daughter's own filter from its waiting orbit until it converges."""
    tcfg = att.scen.tracking
    observer = _sample_orbit(
        dau, att.ctx, det.t_detect, det.t_detect + tcfg.max_time_s + 60.0, 60.0
    )
    att.out.observer = observer
    craft_prior = ph.craft_fix(observer.states[0], tcfg, att.rng)
    trk = ph.track(att.ctx, truth, observer, det.t_detect, tcfg, att.rng, est_det, craft_prior)
    att.tick("track")
    if not trk.converged:
        if truth.t_end < det.t_detect + tcfg.max_time_s:
            if truth.outcome == Outcome.IMPACT:
                raise _Stop(FailureReason.PARTICLE_LANDED_FIRST, "landed during tracking")
            raise _Stop(FailureReason.NO_FEASIBLE_INTERCEPT, "particle left during tracking")
        raise _Stop(FailureReason.FILTER_NOT_CONVERGED)
    att.row["t_converged_s"] = trk.t_converged
    return observer, trk


def _failed_thruster(att: _Attempt) -> int:
    """The thruster failed for this sortie: the configured one, else a random draw (or -1)."""
    tcfg = att.scen.terminal
    failed = tcfg.failed_thruster
    if failed < 0 and tcfg.failure_probability > 0 and att.rng.random() < tcfg.failure_probability:
        failed = int(att.rng.integers(0, att.ctx.n_thrusters()))
    att.row["failed_thruster"] = failed
    return failed


def _separate(
    att: _Attempt,
    dau: ph.Daughter,
    trk: ph.Tracking,
    observer: Trajectory,
    truth: Trajectory,
    failed: int,
) -> tuple[ph.NavState, np.ndarray]:
    """Phase 4a: the daughter goes busy; a docked one separates (burn and coast). Returns the
    navigation state and the craft's truth at the start of the intercept."""
    scen, ctx, rng = att.scen, att.ctx, att.rng
    t_go = trk.t_converged + scen.guidance.latency_s
    nav = ph.navigate(ctx, trk.state_at(t_go), observer, truth, t_go, scen.tracking, rng)
    craft_true = dau.state(ctx, t_go)
    dau.free_at = np.inf  # busy until docked (see _release)
    dau.sorties += 1
    att.busy.append(dau)
    if dau.home == "docked" and scen.fleet.separation_dv_m_s > 0:
        # undocking: a separation burn away from the body, then a coast to clear the mothership
        up = craft_true[:3] / np.linalg.norm(craft_true[:3])
        burn = scen.fleet.separation_dv_m_s * up
        if not att.mass.burn(ctx, burn, "separation", failed):
            raise _Stop(FailureReason.DV_EXCEEDED, "separation: propellant or allocation")
        craft_true = craft_true + np.r_[0.0, 0.0, 0.0, burn]
        x = nav.x.copy()
        x[3:6] += burn
        nav = ph.NavState(nav.t, x, nav.P)
        t_sep = t_go + scen.fleet.separation_time_s
        seg = ctx.propagate(craft_true[:3], craft_true[3:], t_go, t_sep - t_go, 30.0)
        nav = ph.navigate(ctx, nav, seg, truth, t_sep, scen.tracking, rng)
        craft_true = seg.states[-1].copy()
        t_go = t_sep
    if nav.t < t_go - 1e-6:  # particle gone during separation
        raise _Stop(FailureReason.PARTICLE_LANDED_FIRST, "landed during separation")
    row = att.row
    row["est_err_particle_m"] = float(np.linalg.norm(truth.state_at(t_go)[:3] - nav.particle[:3]))
    row["est_err_craft_m"] = float(np.linalg.norm(craft_true[:3] - nav.craft[:3]))
    row["est_sigma_particle_m"] = float(np.sqrt(np.trace(nav.P[6:9, 6:9])))
    return nav, craft_true


#: Intercept plan statuses that end the attempt whatever the particle does.
_INTERCEPT_STOPS: dict[str, tuple[FailureReason, str]] = {
    PhaseStatus.INFEASIBLE: (
        FailureReason.NO_FEASIBLE_INTERCEPT,
        "no arc above the minimum altitude",
    ),
    PhaseStatus.DV: (FailureReason.DV_EXCEEDED, "intercept plan over the Delta-v budget"),
    PhaseStatus.PROPELLANT: (
        FailureReason.DV_EXCEEDED,
        "intercept: propellant exhausted or allocation infeasible",
    ),
}


def _intercept(
    att: _Attempt,
    dau: ph.Daughter,
    nav: ph.NavState,
    craft_true: np.ndarray,
    truth: Trajectory,
    failed: int,
) -> ph.Intercept:
    """Phase 4b: the Lambert departure and the re-plan loop up to the terminal hand-over."""
    scen, row = att.scen, att.row
    icp = ph.plan_intercept(
        att.ctx, nav, craft_true, truth, scen.guidance, scen.tracking, att.mass, att.rng,
        scen.terminal.handover_s, failed,
    )  # fmt: skip
    att.out.outbound = icp.path
    att.tick("intercept")
    row["t_depart_s"] = icp.t_depart
    row["n_replans"] = icp.n_replans
    row["t_arrive_s"] = icp.t_arrive
    if icp.status == PhaseStatus.LATE:
        if truth.outcome == Outcome.IMPACT:
            raise _Stop(FailureReason.PARTICLE_LANDED_FIRST, "no arrival time before landing")
        raise _Stop(FailureReason.NO_FEASIBLE_INTERCEPT, "particle leaves before any arrival")
    if icp.status in _INTERCEPT_STOPS:
        raise _Stop(*_INTERCEPT_STOPS[icp.status])
    if icp.status == PhaseStatus.CRASHED:
        dau.free_at = icp.t_depart + scen.return_.tof_max_s + scen.fleet.turnaround_s
        raise _Stop(FailureReason.NO_FEASIBLE_INTERCEPT, "craft hit the body during the transfer")
    if icp.status == PhaseStatus.LANDED or icp.t_arrive > truth.t_end:
        raise _Stop(FailureReason.PARTICLE_LANDED_FIRST, "arrival after the end of flight")
    # judged by truth: where the craft would be at the planned arrival without a terminal phase
    coast = att.ctx.propagate(
        icp.craft_true[:3], icp.craft_true[3:], icp.t_handover, icp.t_arrive - icp.t_handover, 30.0
    )
    row["arrival_miss_m"] = float(
        np.linalg.norm(coast.state_at(icp.t_arrive)[:3] - truth.state_at(icp.t_arrive)[:3])
    )
    return icp


def _terminal(att: _Attempt, icp: ph.Intercept, truth: Trajectory, failed: int) -> ph.Terminal:
    """Phase 5: the simulated terminal approach from the hand-over to contact."""
    nav = icp.nav
    assert nav is not None
    ev = att.ev
    term = ph.terminal_approach(
        att.ctx, icp.t_handover, icp.craft_true, nav, truth, ev["spin_axis_N"], ev["spin_rad_s"],
        att.scen.terminal, att.mass, failed, att.rng,
    )  # fmt: skip
    if term is None:
        raise _Stop(FailureReason.PARTICLE_LANDED_FIRST, "estimate predicts the end of flight")
    att.tick("terminal")
    att.row.update(
        terminal_model=term.model,
        contact_offset_m=term.offset_m,
        contact_closing_speed_m_s=term.rel_speed_m_s,
        align_err_deg=term.align_err_deg,
        contact_rel_spin_rad_s=term.rel_spin_rad_s,
        t_contact_s=term.t_contact,
    )
    if term.t_contact > truth.t_end:
        raise _Stop(FailureReason.PARTICLE_LANDED_FIRST, "landed during the terminal approach")
    if not term.reached:
        if "propellant" in term.reason:
            raise _Stop(FailureReason.DV_EXCEEDED, f"terminal: {term.reason}")
        raise _Stop(FailureReason.CAPTURE_FAILED, f"terminal: {term.reason}")
    return term


def _capture(att: _Attempt, term: ph.Terminal, dau: ph.Daughter) -> None:
    """Phase 5b: the grappler at the contact state; the sample is aboard from here on."""
    ev = att.ev
    ok, why, p = ph.capture(
        att.ctx, term, ev["spin_rad_s"], ev["diameter_m"], att.rng, dau.grappler
    )
    att.row["capture_p"] = p
    if not ok:
        raise _Stop(FailureReason.CAPTURE_FAILED, why)
    att.mass.sample_kg = ev["mass_kg"]  # the sample is part of the craft from here on


#: Return transfer statuses that end the attempt (any other non-ok one: docking failed).
_RETURN_STOPS: dict[str, tuple[FailureReason, str]] = {
    PhaseStatus.DV: (FailureReason.DV_EXCEEDED, "return plan over the Delta-v budget"),
    PhaseStatus.PROPELLANT: (
        FailureReason.DV_EXCEEDED,
        "return: propellant exhausted or allocation infeasible",
    ),
}


def _return_and_dock(att: _Attempt, term: ph.Terminal, dau: ph.Daughter, failed: int) -> None:
    """Phase 6: the return transfer, docking at the mothership's port and the sample transfer."""
    scen, row = att.scen, att.row
    ret = ph.return_transfer(
        att.ctx, term.craft_state_end, term.t_contact + 60.0, scen.return_, scen.guidance,
        scen.tracking, att.mass, att.rng, scen.return_.docking_approach_s, failed,
    )  # fmt: skip
    att.out.inbound = ret.path
    if ret.status != PhaseStatus.OK:
        att.tick("return")
        stop = _RETURN_STOPS.get(
            ret.status, (FailureReason.DOCKING_FAILED, f"return transfer {ret.status}")
        )
        raise _Stop(*stop)
    dock, dock_speed = ph.dock(att.ctx, ret, scen.terminal, scen.return_, att.mass, failed, att.rng)
    row["dock_closing_speed_m_s"] = dock_speed
    att.tick("return")
    row["dock_miss_m"] = dock.miss_m
    row["t_docked_s"] = dock.t_docked
    if not dock.docked:
        if "propellant" in dock.reason:
            raise _Stop(FailureReason.DV_EXCEEDED, f"docking: {dock.reason}")
        raise _Stop(FailureReason.DOCKING_FAILED, dock.reason)
    dau.free_at = dock.t_transferred + scen.fleet.turnaround_s
    # sample transfer: the daughter is latched and the sample is aboard (the check)
    if not dock.transferred:
        raise _Stop(FailureReason.DOCKING_FAILED, "sample transfer failed")
    row["t_transferred_s"] = dock.t_transferred
    row["sample_mass_kg"] = att.ev["mass_kg"]


# ----------------------------------------------------------------------------- the row
def _finish(
    att: _Attempt, reason: str, detail_text: str, detail: bool
) -> dict[str, Any] | AttemptDetail:
    """Close the row: outcome, Delta-v and propellant per phase, timers, Lambert counters; free
    the daughter sent (:func:`_release`); the mothership's track for the report."""
    row = att.row
    row["failure_reason"] = str(reason)
    row["failure_detail"] = detail_text or str(reason)
    row["success"] = reason == ""
    _book_mass(row, att.mass, att.scen.fleet.propellant_kg)
    for k in WALL_PHASES:
        row[f"wall_{k}_s"] = att.walls.get(k, 0.0)
    row["wall_total_s"] = time.perf_counter() - att.wall0
    row["n_lambert_surrogate"] = att.ctx.counters["surrogate"] - att.count0[0]
    row["n_lambert_exact"] = att.ctx.counters["exact"] - att.count0[1]
    _release(att)
    out = att.out
    if detail and out.particle is not None:
        t0 = att.ev["t_launch_s"]
        t_stop = row["t_docked_s"] if np.isfinite(row["t_docked_s"]) else out.particle.t_end
        t = np.linspace(t0, max(t_stop, t0 + 1.0), 400)
        out.mothership = np.column_stack((t, att.ctx.mothership.state(t)))
    return out if detail else row


def _book_mass(row: dict[str, Any], mass: ph.CraftMassLedger, load_kg: float) -> None:
    """Delta-v and propellant per phase (mid-course booked with the intercept), totals, impulse."""
    for k in ("separation", "intercept", "midcourse", "terminal", "return", "docking"):
        row[f"dv_{k}_m_s"] = float(mass.dv.get(k, 0.0))
    row["dv_total_m_s"] = float(sum(mass.dv.values()))
    row["propellant_separation_kg"] = mass.spent.get("separation", 0.0)
    row["propellant_intercept_kg"] = mass.spent.get("intercept", 0.0) + mass.spent.get(
        "midcourse", 0.0
    )
    for k in ("terminal", "return", "docking"):
        row[f"propellant_{k}_kg"] = mass.spent.get(k, 0.0)
    row["propellant_kg"] = float(sum(row[f"propellant_{k}_kg"] for k in _PHASE_KG))
    row["propellant_left_kg"] = float(load_kg - row["propellant_kg"])
    row["impulse_n_s"] = mass.impulse_n_s


def _release(att: _Attempt) -> None:
    """The daughter sent: free again after a sortie that ended without docking, and its
    propellant booked."""
    if not att.busy:
        return
    dau, row = att.busy[0], att.row
    if dau.free_at == np.inf:
        # a sortie that ended without docking: assume it limps home at the slowest return
        # (the daughter went busy at convergence, so t_converged_s is always set here; a NaN
        # free_at would take the daughter out of the fleet for good)
        times = np.array(
            [row["t_arrive_s"], row["t_depart_s"], row["t_contact_s"], row["t_converged_s"]]
        )
        t_last = float(times[np.isfinite(times)].max())
        never_left = not np.isfinite(row["t_depart_s"]) and att.mass.dv.get("separation", 0) == 0
        # a daughter that never left its waiting state is free again at once
        scen = att.scen
        dau.free_at = t_last + (
            0.0 if never_left else scen.return_.tof_max_s + scen.fleet.turnaround_s
        )
    dau.propellant_used_kg += row["propellant_kg"]

"""One capture attempt end to end: the timeline of :mod:`ejecta.mission.phases` chained.

:func:`run_attempt` is a pure function of ``(scenario, index)``: its random stream is
``ejecta.seeding.case_rng(seed, index)``, so the row it returns does not depend on which worker
runs it or when (wall-clock columns ``wall_*`` aside).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ejecta.mission import phases as ph
from ejecta.mission.config import MissionScenario
from ejecta.mission.providers import Providers, Trajectory, get_providers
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
    "t_converged_s",
    "t_depart_s",
    "t_arrive_s",
    "t_contact_s",
    "t_docked_s",
    "dv_intercept_m_s",
    "dv_midcourse_m_s",
    "dv_terminal_m_s",
    "dv_return_m_s",
    "dv_total_m_s",
    "propellant_kg",
    "impulse_n_s",
    "failed_thruster",
    "n_replans",
    "contact_offset_m",
    "contact_closing_speed_m_s",
    "align_err_deg",
    "dock_miss_m",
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
_FATES = {0: "in flight", 1: "impact", 2: "escape"}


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
        failed_thruster=-1,
        n_replans=0,
        dv_intercept_m_s=0.0,
        dv_midcourse_m_s=0.0,
        dv_terminal_m_s=0.0,
        dv_return_m_s=0.0,
        dv_total_m_s=0.0,
        propellant_kg=0.0,
        impulse_n_s=0.0,
        sample_mass_kg=0.0,
    )
    return row


def _sample_orbit(
    d: ph.Daughter, prov: Providers, scen: MissionScenario, t0: float, t1: float, dt: float
) -> Trajectory:
    times = np.arange(t0, t1 + dt, dt)
    return Trajectory(times, d.state(prov.mu, scen.mothership, times), 0)


def run_attempt(
    scenario: MissionScenario,
    index: int,
    *,
    providers: Providers | None = None,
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
    providers : Providers, optional
        Resolved models (cached per process when omitted).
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
    prov = providers or get_providers(scenario)
    rng = rng if rng is not None else case_rng(scenario.campaign.seed, index)
    scen = scenario
    guid = scen.guidance
    row = _empty_row(index, scen.environment.preset)
    det_out = AttemptDetail(row)
    wall0 = time.perf_counter()
    walls: dict[str, float] = {}
    busy: list[ph.Daughter] = []
    count0 = (prov.counters["surrogate"], prov.counters["exact"])
    ev: dict = {}

    def tick(name: str, t_start: float) -> float:
        now = time.perf_counter()
        walls[name] = now - t_start
        return now

    def finish(reason: str, detail_text: str = "") -> dict[str, Any] | AttemptDetail:
        row["failure_reason"] = reason
        row["failure_detail"] = detail_text or reason
        row["success"] = reason == ""
        row["dv_total_m_s"] = (
            row["dv_intercept_m_s"]
            + row["dv_midcourse_m_s"]
            + row["dv_terminal_m_s"]
            + row["dv_return_m_s"]
        )
        for k in ("particle", "detect", "schedule", "track", "intercept", "terminal", "return"):
            row[f"wall_{k}_s"] = walls.get(k, 0.0)
        row["wall_total_s"] = time.perf_counter() - wall0
        row["n_lambert_surrogate"] = prov.counters["surrogate"] - count0[0]
        row["n_lambert_exact"] = prov.counters["exact"] - count0[1]
        if busy and busy[0].free_at == np.inf:
            # a sortie that ended without docking: assume it limps home at the slowest return
            t_last = np.nanmax([row["t_arrive_s"], row["t_depart_s"], row["t_contact_s"]])
            busy[0].free_at = t_last + scen.return_.tof_max_s + scen.fleet.turnaround_s
        if detail and det_out.particle is not None:
            t_stop = row["t_docked_s"] if np.isfinite(row["t_docked_s"]) else det_out.particle.t_end
            t = np.linspace(ev["t_launch_s"], max(t_stop, ev["t_launch_s"] + 1.0), 400)
            det_out.mothership = np.column_stack(
                (t, ph.mothership_state(prov.mu, scen.mothership, t))
            )
        return det_out if detail else row

    # --- the particle ------------------------------------------------------------------
    t_w = time.perf_counter()
    ev.update(event if event is not None else prov.draw_event(rng))
    row.update(
        particle_diameter_m=ev["diameter_m"],
        particle_mass_kg=ev["mass_kg"],
        particle_speed_m_s=ev["speed_m_s"],
        particle_spin_rad_s=ev["spin_rad_s"],
        t_launch_s=ev["t_launch_s"],
    )
    truth = prov.propagate(
        ev["r0_N"], ev["v0_N"], ev["t_launch_s"], scen.environment.max_flight_s, 30.0
    )
    row["particle_fate"] = _FATES.get(truth.outcome, str(truth.outcome))
    row["flight_time_s"] = truth.t_end - ev["t_launch_s"]
    det_out.particle = truth
    t_w = tick("particle", t_w)

    # --- 1. detect ----------------------------------------------------------------------
    det = ph.detect(prov, truth, ev["diameter_m"], scen.mothership)
    t_w = tick("detect", t_w)
    if not det.detected:
        return finish("not detected")
    row["t_detect_s"] = det.t_detect
    row["detect_range_m"] = det.range_m

    # --- 2. schedule ----------------------------------------------------------------------
    fleet = fleet if fleet is not None else ph.make_fleet(scen.fleet)
    policy = scen.days.policy
    if policy == "min_size" and ev["diameter_m"] < scen.days.min_diameter_m:
        return finish("no feasible intercept", "policy: below min_diameter_m")
    asg = ph.schedule(prov, fleet, det.t_detect, truth, scen.mothership, guid, policy)
    t_w = tick("schedule", t_w)
    if asg.daughter < 0:
        reason = {
            "late": "particle landed first" if truth.outcome == 1 else "no feasible intercept",
            "dv": "dv exceeded",
        }.get(asg.reason, "no feasible intercept")
        return finish(reason, f"schedule: {asg.reason}")
    row["daughter"] = asg.daughter
    dau = fleet[asg.daughter]

    # --- 3. track -------------------------------------------------------------------------
    observer = _sample_orbit(
        dau, prov, scen, det.t_detect, det.t_detect + scen.tracking.max_time_s + 60.0, 60.0
    )
    det_out.observer = observer
    trk = ph.track(prov, truth, observer, det.t_detect, scen.tracking, rng)
    t_w = tick("track", t_w)
    if not trk.converged:
        if truth.t_end < det.t_detect + scen.tracking.max_time_s:
            if truth.outcome == 1:
                return finish("particle landed first", "landed during tracking")
            return finish("no feasible intercept", "particle left during tracking")
        return finish("filter not converged")
    row["t_converged_s"] = trk.t_converged

    # --- 4. intercept ---------------------------------------------------------------------
    t_dep = trk.t_converged + guid.latency_s
    craft0 = dau.state(prov.mu, scen.mothership, t_dep)
    icp = ph.plan_intercept(prov, craft0, t_dep, truth, trk, guid)
    det_out.outbound = icp.path
    t_w = tick("intercept", t_w)
    row["t_depart_s"] = icp.t_depart
    if icp.status == "late":
        if truth.outcome == 1:
            return finish("particle landed first", "no arrival time before landing")
        return finish("no feasible intercept", "particle leaves before any arrival")
    if icp.status == "infeasible":
        return finish("no feasible intercept", "no arc above the minimum altitude")
    if icp.status == "dv":
        return finish("dv exceeded", "intercept")
    row["dv_intercept_m_s"] = icp.dv_depart
    row["dv_midcourse_m_s"] = icp.dv_midcourse
    row["n_replans"] = icp.n_replans
    row["t_arrive_s"] = icp.t_arrive
    dau.free_at = np.inf  # busy until docked (see finish)
    dau.sorties += 1
    busy.append(dau)
    if icp.status == "crashed":
        dau.free_at = -np.inf  # lost; days mode treats a lost craft as replaced after turnaround
        dau.free_at = icp.t_depart + scen.return_.tof_max_s + scen.fleet.turnaround_s
        return finish("no feasible intercept", "craft hit the body during the transfer")
    if icp.t_arrive > truth.t_end:
        return finish("particle landed first", "arrival after the end of flight")

    # --- 5. terminal + capture ------------------------------------------------------------
    p_arr = truth.state_at(icp.t_arrive)
    axis = rng.standard_normal(3)
    term = ph.terminal(
        prov,
        icp.arrival,
        p_arr,
        icp.t_arrive,
        axis,
        ev["spin_rad_s"],
        ev["diameter_m"],
        scen.terminal,
        scen.fleet.dry_mass_kg,
        rng,
    )
    t_w = tick("terminal", t_w)
    row.update(
        dv_terminal_m_s=term.dv,
        propellant_kg=term.propellant_kg,
        impulse_n_s=term.impulse_n_s,
        failed_thruster=term.failed_thruster,
        contact_offset_m=term.offset_m,
        contact_closing_speed_m_s=term.rel_speed_m_s,
        align_err_deg=np.degrees(term.align_err_rad),
        t_contact_s=term.t_contact,
    )
    dv_so_far = icp.dv_depart + icp.dv_midcourse + term.dv
    if dv_so_far > guid.dv_budget_m_s:
        return finish("dv exceeded", "terminal")
    if term.t_contact > truth.t_end:
        return finish("particle landed first", "landed during terminal approach")
    if not term.feasible:
        return finish("capture failed", "thruster allocation infeasible")
    if not ph.capture(prov, term, ev["spin_rad_s"], ev["diameter_m"], rng):
        return finish("capture failed", f"grappler did not hold the rock ({scen.capture.model})")

    # --- 6. return and dock ---------------------------------------------------------------
    craft_c = truth.state_at(term.t_contact)
    ret = ph.return_and_dock(
        prov,
        craft_c,
        term.t_contact + 60.0,
        scen.mothership,
        scen.return_,
        guid,
        guid.dv_budget_m_s - dv_so_far,
        rng,
    )
    det_out.inbound = ret.path
    t_w = tick("return", t_w)
    row["dv_return_m_s"] = ret.dv
    row["dock_miss_m"] = ret.miss_m
    row["t_docked_s"] = ret.t_docked
    if ret.status == "dv":
        return finish("dv exceeded", "return")
    if ret.status != "ok":
        return finish("docking failed", f"return transfer {ret.status}")
    dau.free_at = ret.t_docked + scen.fleet.turnaround_s
    if not ret.docked:
        return finish("docking failed", "miss beyond docking tolerance")
    row["sample_mass_kg"] = ev["mass_kg"]
    return finish("")

"""One capture, end to end, and the success test.

Success is decided by a test, never by eye (issue 8):

1. **Damped** - at the end of the hold phase the rock's angular rate relative to the bus is below
   ``rate_tolerance`` and the speed of its centre relative to the bus below ``speed_tolerance``.
   The hold lasts ``hold_time`` and then goes on until the rock is quiet with a margin (rate
   and speed below ``damp_margin`` = 0.5 of the tolerances) or ``hold_time_max`` is reached,
   so a rock still settling is not judged on a knife edge (issue 14: halving the timestep
   changed 3 of 50 outcomes, all loosely caged 1 cm rocks whose rate sat at 0.32-0.36 rad/s
   after 0.5 s, against 0.11-0.12 at the half step).
2. **Caged** - from the held state, the rock is pulled in each of nine directions of the bus
   frame (+z away from the bus, +-x, +-y, and the four diagonals at 45 deg from +z), each time
   from the same saved state, with a small force ``m_rock * pull_accel`` on the rock and its
   reaction on the bus for ``pull_time``. It is caged if in every direction it moves, relative to
   the bus, less than ``cage_tolerance`` rock radii and less than half the distance it would
   drift free. With the defaults (9 m/s^2 for 0.15 s) a free rock drifts ~10 cm while a caged
   one moves at most its clearance in the cage, so the two separate clearly. This is the
   practical form of caging (Rimon & Blake, IJRR 18(9), 1999: the object
   cannot escape the closed-hand configuration), probed with finite pulls rather than computed
   on configuration space, so it also counts friction. The drives are all locked and a worm is
   not back-drivable, so the pulls run on the scene with the arms rigid at their held angles
   (:func:`ejecta.grappler.model.build_held_model`: 12 DOF, no lock constraints, a step 2-4x
   cheaper; against the locked-joint scene the same verdict, displacements within a median
   0.04 mm, ``tests/grappler/test_grappler_held.py``).

Reported alongside: peak and holding contact force on the rock, time to capture, drive work and
estimated electrical energy, how far the arms swept beyond the rock's far side.
"""

from __future__ import annotations

import math
import time
from typing import Any

import mujoco
import numpy as np

from ejecta.grappler.config import GrappleScenario
from ejecta.grappler.contact import effective_modulus, hertz_peak_pressure, windowed_peak
from ejecta.grappler.controller import CaptureController, State
from ejecta.grappler.mjcall import step_seconds
from ejecta.grappler.model import build_held_model, build_model, held_data, initial_data

#: Pull directions of the cage test, in the bus frame (unit vectors).
_D = 1.0 / math.sqrt(2.0)
PULL_DIRECTIONS = np.array(
    [
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [_D, 0.0, _D],
        [-_D, 0.0, _D],
        [0.0, _D, _D],
        [0.0, -_D, _D],
    ]
)


def scenario_with(
    scenario: GrappleScenario | None = None,
    *,
    rock_size: float | None = None,
    offset: float | None = None,
    spin: float | None = None,
    rel_speed: float | None = None,
    seed: int | None = None,
    strategy: str | None = None,
    design: str | None = None,
    **overrides: Any,
) -> GrappleScenario:
    """Copy of ``scenario`` (default: all defaults) with the common overrides applied, validated.

    ``design`` names a member of the shipped family (:mod:`ejecta.grappler.designs`: ``"xs"``,
    ``"s"``, ``"m"``, ``"l"``) or ``"auto"`` (the member the mission sends for ``rock_size``);
    its parameters are applied before ``overrides``, whose keys are dotted paths into the
    scenario (``"arms.n_arms"``, ``"drive.speed"``, ``"rock.spin_tilt"`` ...).
    """
    data = (scenario or GrappleScenario()).model_dump()
    if design is not None:
        from ejecta.grappler.designs import default_design_for, get_design

        if design == "auto":
            size = rock_size if rock_size is not None else data["rock"]["diameter"]
            # Beyond the family's range the nearest member is the best the fleet can send (the
            # rock's own range check below still rejects impossible sizes, naming rock.diameter).
            des = default_design_for(min(max(float(size), 0.005), 0.10))
        else:
            des = get_design(design)
        overrides = {**des.overrides(), **overrides}
    if rock_size is not None:
        data["rock"]["diameter"] = rock_size
    if offset is not None:
        data["rock"]["offset"] = offset
    if spin is not None:
        data["rock"]["spin"] = spin
    if rel_speed is not None:
        data["rock"]["rel_speed"] = rel_speed
    if seed is not None:
        data["seed"] = seed
    if strategy is not None:
        data["controller"]["strategy"] = strategy
    for key, value in overrides.items():
        parts = key.replace("__", ".").split(".")
        node = data
        for p in parts[:-1]:
            if p not in node or not isinstance(node[p], dict):
                raise ValueError(f"unknown scenario key {key!r}")
            node = node[p]
        if parts[-1] not in node:
            raise ValueError(f"unknown scenario key {key!r}")
        node[parts[-1]] = value
    from ejecta.config import validate_config

    return validate_config(GrappleScenario, data, source="run_capture arguments")


def _design_name(sc: GrappleScenario) -> str:
    """Name of the family member whose parameters ``sc`` carries, else ``"custom"``."""
    from ejecta.grappler.designs import FAMILY

    for des in FAMILY:
        ov = des.overrides()
        data = sc.model_dump()
        same = True
        for key, value in ov.items():
            a, b = key.split(".")
            if not math.isclose(float(data[a][b]), float(value), rel_tol=1e-9):
                same = False
                break
        if same:
            return des.name
    return "custom"


def cage_test(ctl: CaptureController) -> tuple[bool, np.ndarray]:
    """Pull the held rock in :data:`PULL_DIRECTIONS`; see the module docstring.

    Every drive is locked during the test and a locked worm is not back-drivable, so the pulls
    run on the scene with the arms rigid at their held angles
    (:func:`ejecta.grappler.model.build_held_model`), from the held bus and rock states.

    Returns
    -------
    caged : bool
    displacement : (9,) array
        Rock displacement relative to the bus at the end of each pull [m].
    """
    c = ctl.cfg.controller
    hm = build_held_model(ctl.gm, ctl.q)
    saved = held_data(hm, ctl.gm, ctl.d)
    free_drift = 0.5 * c.pull_accel * c.pull_time**2
    limit = min(c.cage_tolerance * 0.5 * ctl.cfg.rock.diameter, 0.5 * free_drift)
    spent: list[float] = []
    disp = pull_displacements(hm.model, saved, hm.rock_body, hm.bus_body, c, spent)
    ctl.add_mujoco_seconds(sum(spent))
    return bool(np.all(disp < limit)), disp


def pull_displacements(
    m: mujoco.MjModel,
    saved: mujoco.MjData,
    rock_body: int,
    bus_body: int,
    controller: Any,
    mujoco_seconds: list[float] | None = None,
) -> np.ndarray:
    """Rock displacement relative to the bus [m] after each pull of :data:`PULL_DIRECTIONS`.

    Each pull starts from ``saved`` and applies ``controller.pull_accel`` times the rock's mass
    on the rock (and its reaction on the bus), along the bus-frame direction, for
    ``controller.pull_time``. Works on any scene with a rock and a bus body (the held scene of
    :func:`cage_test`, or the full scene with its joints locked). MuJoCo's own step time of
    each pull [s] is appended to ``mujoco_seconds`` when given.

    The pulls run in ``saved`` itself, each restarted from its integration state (which alone
    sets what ``mj_step`` does: the same displacements as from a fresh copy, bit for bit,
    ``tests/grappler/test_grappler_held.py``); ``saved`` is left in that state, recomputed.
    """
    mass = float(m.body_mass[rock_body])
    n_steps = max(1, round(controller.pull_time / m.opt.timestep))
    disp = np.zeros(len(PULL_DIRECTIONS))
    what = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(m, what))
    mujoco.mj_getState(m, saved, state, what)
    r_bus0 = saved.xmat[bus_body].reshape(3, 3).copy()
    r0 = r_bus0.T @ (saved.xipos[rock_body] - saved.xpos[bus_body])
    for i, u_s in enumerate(PULL_DIRECTIONS):
        if i:
            mujoco.mj_setState(m, saved, state, what)
        f_n = r_bus0 @ (mass * controller.pull_accel * u_s)
        saved.xfrc_applied[:] = 0.0
        saved.xfrc_applied[rock_body, :3] = f_n
        saved.xfrc_applied[bus_body, :3] = -f_n
        t0 = step_seconds(saved)
        mujoco.mj_step(m, saved, n_steps)
        if mujoco_seconds is not None:
            mujoco_seconds.append(step_seconds(saved) - t0)
        r_bus = saved.xmat[bus_body].reshape(3, 3)
        r1 = r_bus.T @ (saved.xipos[rock_body] - saved.xpos[bus_body])
        disp[i] = float(np.linalg.norm(r1 - r0))
    mujoco.mj_setState(m, saved, state, what)
    mujoco.mj_forward(m, saved)
    return disp


def run_capture(
    scenario: GrappleScenario | None = None,
    *,
    return_log: bool = False,
    **inputs: Any,
) -> dict[str, Any]:
    """Simulate one capture and test whether it succeeded.

    Parameters
    ----------
    scenario : GrappleScenario, optional
        Full parameter set; defaults to :class:`GrappleScenario()`.
    return_log : bool
        Include the time histories (``"log"``) and the compiled model (``"model"``).
    **inputs
        The keywords of :func:`scenario_with`: ``rock_size`` (volume-equivalent diameter [m],
        0.005-0.15), ``offset`` (lateral offset from the grappler axis at deployment [m]),
        ``spin`` (rock spin relative to the bus [rad/s]), ``rel_speed`` (closing speed [m/s]),
        ``seed`` (rock shape and attitude), ``strategy`` (``"ripple"``, ``"sequential"``,
        ``"naive"``), ``design`` (family member or ``"auto"``, the member the mission sends for
        ``rock_size``; default ``"auto"`` when no ``scenario`` is given, else the scenario's own
        design) and dotted overrides, e.g. ``**{"arms.n_arms": 4}``.

    Returns
    -------
    dict
        ``captured`` (bool), ``caged``, ``damped``, ``crushed``, ``reason``,
        ``peak_contact_force_n``, ``peak_contact_pressure_pa``, ``holding_force_n``,
        ``time_to_capture_s`` (None if not captured), ``drive_work_j``, ``drive_energy_j``
        (work / gear efficiency), ``sweep_beyond_m``, ``final_rate_rad_s``, ``final_speed_m_s``,
        ``cage_displacement_m`` (per pull direction), ``sim_time_s``, ``wall_time_s``,
        ``realtime_factor``, ``mujoco_time_s`` (wall time of MuJoCo's own ``mj_step`` in the
        capture, by its timer), ``touch_without_contact`` (count, must be 0), the inputs, and the
        rock mass.

    Raises
    ------
    ejecta.config.ConfigError
        If an argument is outside its allowed range (the message names it).
    """
    design = inputs.pop("design", None)
    if design is None and scenario is None:
        design = "auto"
    sc = scenario_with(scenario, design=design, **inputs)
    wall0 = time.perf_counter()
    gm = build_model(sc)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    reason = _simulate(ctl)
    lg = ctl.log.arrays()
    test = _success_test(ctl, lg)
    forces = _contact_figures(ctl, lg)
    if not reason:
        reason = test.pop("reason")
    else:
        test.pop("reason")
    if forces["crushed"]:
        reason = "crushed"
    captured = bool(test["caged"] and test["damped"] and not forces["crushed"])
    wall = time.perf_counter() - wall0
    sim_time = ctl.time + test.pop("sim_extra")
    out: dict[str, Any] = {
        "captured": captured,
        "crushed": forces.pop("crushed"),
        "caged": bool(test["caged"]),
        "damped": bool(test["damped"]),
        "reason": reason if not captured else "",
        "design": design if design not in (None, "auto") else _design_name(sc),
        **forces,
        "timestep_s": float(gm.model.opt.timestep),
        "holding_force_n": test["holding"],
        "time_to_capture_s": test["t_capture"],
        "deploy_time_s": float(
            (ctl.t_hold if ctl.t_hold == ctl.t_hold else ctl.time) - ctl.t_deploy
        ),
        **_drive_figures(ctl, lg),
        "final_rate_rad_s": test["final_rate"],
        "final_speed_m_s": test["final_speed"],
        "cage_displacement_m": [float(x) for x in test["disp"]],
        "touch_without_contact": int(np.sum(~lg["contact_ok"])),
        **_inputs_of(sc, gm),
        "sim_time_s": sim_time,
        "wall_time_s": wall,
        "realtime_factor": sim_time / wall if wall > 0 else math.inf,
        "mujoco_time_s": ctl.mujoco_seconds(),
    }
    if return_log:
        out["log"] = lg
        out["model"] = gm
    return out


def _simulate(ctl: CaptureController) -> str:
    """Run the state machine to CHECK or FAILED; the failure reason ("" if it reached CHECK)."""
    c = ctl.cfg.controller
    t_limit = c.t_max + c.close_time + c.hold_time_max + 1.0
    while ctl.state not in (State.CHECK, State.FAILED):
        ctl.advance(t_limit)
        if ctl.escaped():
            ctl._enter(State.FAILED)
            return "escaped"
        if ctl.time > t_limit:
            ctl._enter(State.FAILED)
            return "timeout"
    return "" if ctl.state == State.CHECK else "deployment timeout"


def _success_test(ctl: CaptureController, lg: dict[str, np.ndarray]) -> dict[str, Any]:
    """Damped and caged tests, holding force and time to capture (module docstring)."""
    c = ctl.cfg.controller
    t, states = lg["t"], lg["state"]
    out: dict[str, Any] = {
        "caged": False,
        "damped": False,
        "disp": np.full(len(PULL_DIRECTIONS), np.nan),
        "t_capture": None,
        "holding": 0.0,
        "final_rate": float(lg["rate_rel"][-1]) if t.size else math.nan,
        "final_speed": float(lg["speed_rel"][-1]) if t.size else math.nan,
        "sim_extra": 0.0,
        "reason": "",
    }
    if ctl.state != State.CHECK:
        return out
    damped = out["final_rate"] < c.rate_tolerance and out["final_speed"] < c.speed_tolerance
    out["damped"] = damped
    if damped:  # an undamped rock fails anyway: the cage test is not run (NaN displacements)
        out["caged"], out["disp"] = cage_test(ctl)
        out["sim_extra"] = len(PULL_DIRECTIONS) * c.pull_time
    hold = states == State.HOLD
    t_hold = t[hold]
    if t_hold.size:
        late = hold & (t >= t_hold[0] + 0.5 * (t_hold[-1] - t_hold[0]))
        out["holding"] = float(np.mean(lg["force_total"][late]))
    if damped and out["caged"]:
        bad = (lg["rate_rel"] >= c.rate_tolerance) | (lg["speed_rel"] >= c.speed_tolerance)
        bad |= states < State.HOLD
        last_bad = t[bad].max() if bad.any() else ctl.t_deploy
        out["t_capture"] = float(last_bad - ctl.t_deploy)
    if not damped:
        out["reason"] = "not damped"
    elif not out["caged"]:
        out["reason"] = "not caged"
    return out


def _contact_figures(ctl: CaptureController, lg: dict[str, np.ndarray]) -> dict[str, Any]:
    """Peak forces, the rock-strength test (Hertz peak pressure of the largest single contact,
    window-averaged) and the first impact's net force."""
    sc, gm = ctl.cfg, ctl.gm
    t, states = lg["t"], lg["state"]
    active = states <= State.HOLD
    f_single = windowed_peak(t[active], lg["force_max"][active]) if active.any() else 0.0
    f_total = windowed_peak(t[active], lg["force_total"][active]) if active.any() else 0.0
    e_star = effective_modulus(
        sc.arms.pad_modulus, sc.arms.pad_poisson, sc.rock.youngs_modulus, sc.rock.poisson
    )
    p_peak = float(
        hertz_peak_pressure(f_single, 0.5 * sc.arms.link_width, 0.5 * sc.rock.diameter, e_star)
    )
    # First impact: the net contact force on the rock from its momentum change per control
    # period (zero gravity: contacts are the only force on it), over the first 40 ms after
    # the first contact: the period-averaged net force, free of sampling aliasing.
    first_impact = 0.0
    touching = np.flatnonzero(lg["force_total"] > 0.0)
    if touching.size and t.size > 1:
        i0 = max(int(touching[0]) - 1, 0)
        v = lg["v_rock"][(t >= t[i0]) & (t <= t[i0] + 0.04)]
        if len(v) > 1:
            dv = np.linalg.norm(np.diff(v, axis=0), axis=1)
            first_impact = float(dv.max() * gm.model.body_mass[gm.rock_body] / ctl.dt)
    return {
        "crushed": bool(f_single > 0.0 and p_peak > sc.rock.strength),
        "peak_contact_force_n": f_total,
        "peak_single_contact_force_n": f_single,
        "peak_contact_pressure_pa": p_peak if f_single > 0.0 else 0.0,
        "rock_strength_pa": sc.rock.strength,
        "first_impact_force_n": first_impact,
        "instant_peak_contact_force_n": float(lg["force_total"][active].max())
        if active.any()
        else 0.0,
    }


def _drive_figures(ctl: CaptureController, lg: dict[str, np.ndarray]) -> dict[str, float]:
    """Drive work and energy, peak drive torque, sweep beyond the rock's far side."""
    deploying = lg["state"] == State.DEPLOY
    return {
        "drive_work_j": ctl.work_pos,
        "drive_energy_j": ctl.work_pos / ctl.cfg.drive.efficiency,
        "peak_drive_torque_nm": float(np.abs(lg["tau"]).max()) if lg["t"].size else 0.0,
        "sweep_beyond_m": float(np.maximum(lg["sweep_beyond"][deploying], 0).max())
        if deploying.any()
        else 0.0,
    }


def _inputs_of(sc: GrappleScenario, gm: Any) -> dict[str, Any]:
    """The case's inputs and the rock's mass, for the result row."""
    return {
        "rock_mass_kg": float(gm.model.body_mass[gm.rock_body]),
        "rock_size_m": sc.rock.diameter,
        "offset_m": sc.rock.offset,
        "spin_rad_s": sc.rock.spin,
        "rel_speed_m_s": sc.rock.rel_speed,
        "seed": sc.seed,
        "strategy": sc.controller.strategy,
        "n_arms": sc.arms.n_arms,
        "n_links": sc.arms.n_links,
        "drive_speed_rad_s": sc.drive.speed,
    }

"""Compiled per-control-period kernels of the capture controller (issue 14, item 5: speed).

The controller runs once per control period (``controller.control_dt``, several MuJoCo steps).
Written as numpy on ``MjData`` views it cost ~250 us of Python per period - as much as the
physics of the period itself. These numba kernels do the same arithmetic on the same arrays
(views of ``MjData`` buffers, no copies):

* :func:`pre_step` - before ``mj_step``: the worm drives' period
  (:func:`ejecta.grappler.drive.step_drives`), then joint locks, lock angles, servo set-points,
  force limits and gains;
* :func:`post_step` - after ``mj_step``: joint angles and rates, drive torques (lock force of a
  held joint, servo force otherwise), touch readings, drive work, the normal contact forces on
  the rock with the touch/contact consistency check, the rock's state relative to the bus and,
  while deploying, how far the arm tips reach beyond the rock's far side, written to one row
  of a preallocated log; it also answers whether the rock has escaped;
* :func:`write_commands` - the writes of :func:`pre_step` alone (at the start);
* :func:`deploy_linkwise` - one period of the link-by-link (ripple / sequential) deployment;
* :func:`period_stretch_t` - whole stretches of deployment or hold periods in one call (the
  decision, :func:`pre_step`, MuJoCo's C ``mj_step`` called through its address,
  :func:`post_step`), up to the next event (:mod:`ejecta.grappler.mjcall`).

The ``*_t`` entry points take the bundles as plain tuples: numba types a named-tuple argument
in Python, field by field, so passing them costs more than the kernel's arithmetic.

Arguments are named-tuple bundles (numba passes them like plain tuples; the house pattern of
:mod:`ejecta.core.integrator_args`): :class:`Joints` and :class:`Scene` ids, :class:`Views` and
:class:`Commands` of the MuJoCo buffers, :class:`Constraints` of the step, the drive state
(:class:`ejecta.grappler.drive.DriveState`), constants (:class:`Servo`, :class:`Sensing`,
:class:`DeployParams`) and outputs (:class:`Readings`, :class:`LogRows`).

Each reproduces a numpy reference kept beside it (:meth:`CaptureController.relative_state`,
:meth:`CaptureController.rock_contact_forces`, :func:`ejecta.grappler.drive.measured_torques`);
``tests/grappler/test_grappler_kernels.py`` holds them equal on a mid-capture state.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from ejecta.grappler import mjcall
from ejecta.grappler.drive import (
    DRIVE,
    FOLLOW,
    HOLD,
    SLIP,
    DriveParams,
    DriveState,
    _step_kernel,
)

#: Entries of the scalar output of :func:`post_step`.
S_WORK_POS, S_WORK_ABS, S_FTOT, S_FMAX, S_OK, S_RATE, S_SPEED, S_SWEEP = range(8)

_EQ = 0  # mjCNSTR_EQUALITY (checked against mujoco at import in controller.py)


class Joints(NamedTuple):
    """Per-joint MuJoCo addresses (int64 arrays, one entry per joint, arm-major).

    Attributes
    ----------
    qadr, dadr : qpos and dof addresses.  act : actuator (servo) ids.  touch : sensordata
    addresses of the touch sensors.  geom, body : link geom and body ids.  lock : equality
    (joint lock) ids.  eq_to_flat : (neq,) flat joint index of each equality id (-1: none).
    """

    qadr: np.ndarray
    dadr: np.ndarray
    act: np.ndarray
    touch: np.ndarray
    geom: np.ndarray
    body: np.ndarray
    lock: np.ndarray
    eq_to_flat: np.ndarray


class Scene(NamedTuple):
    """Bus and rock ids: bodies, first dofs, the rock's geom."""

    bus: int
    rock: int
    bus_dof: int
    rock_dof: int
    rock_geom: int


class Views(NamedTuple):
    """``MjData`` buffers the measurements read after the step (views: they never move)."""

    qpos: np.ndarray
    qvel: np.ndarray
    xpos: np.ndarray
    xmat: np.ndarray
    xipos: np.ndarray
    sensordata: np.ndarray
    actuator_force: np.ndarray


class Commands(NamedTuple):
    """``MjData`` / ``MjModel`` buffers written before the step (views): eq_active, eq_data
    (lock angles), ctrl (servo set-points), forcerange, gainprm, biasprm (servo limits, gains),
    invweight (the bodies' inverse weights MuJoCo's contact regulariser reads) and invweight0
    (their compiled values, a copy).
    """

    eq_active: np.ndarray
    eq_data: np.ndarray
    ctrl: np.ndarray
    forcerange: np.ndarray
    gainprm: np.ndarray
    biasprm: np.ndarray
    invweight: np.ndarray
    invweight0: np.ndarray


class Constraints(NamedTuple):
    """This step's constraint rows (type, id, force) and contacts (geom pairs, first row)."""

    efc_type: np.ndarray
    efc_id: np.ndarray
    efc_force: np.ndarray
    con_geom: np.ndarray
    con_efc: np.ndarray


class Servo(NamedTuple):
    """Servo gains kp [N m/rad], kv [N m s/rad], the self-locking limit [N m] (SLIP's
    force limit); whether links held rigid by locked joints are weighted as the bus (body
    ``bus``) in the contact regulariser, and the links per arm."""

    kp: float
    kv: float
    holding_torque: float
    rigid_lock_contacts: bool
    bus: int
    n_links: int


class Sensing(NamedTuple):
    """Constants of the measurements: control period [s], contact threshold [N], link length
    [m], rock half-extent along the axis [m], escape radius [m]."""

    dt: float
    threshold: float
    link_length: float
    z_extent: float
    reach: float


class Readings(NamedTuple):
    """Per-joint measurement buffers beside the drive state: touch [N], lock torque [N m]."""

    touch: np.ndarray
    lock: np.ndarray


class LogRows(NamedTuple):
    """Preallocated per-period log (row ``i`` for control period ``i``)."""

    t: np.ndarray
    state: np.ndarray
    force_total: np.ndarray
    force_max: np.ndarray
    tau: np.ndarray
    q: np.ndarray
    touch: np.ndarray
    contact_ok: np.ndarray
    r_rel: np.ndarray
    rate_rel: np.ndarray
    speed_rel: np.ndarray
    sweep_beyond: np.ndarray
    v_rock: np.ndarray


def log_rows(n_rows: int, n_joints: int) -> LogRows:
    """Empty :class:`LogRows` for ``n_rows`` periods of ``n_joints`` joints."""
    f = np.zeros
    return LogRows(
        f(n_rows),
        f(n_rows, dtype=np.int64),
        f(n_rows),
        f(n_rows),
        f((n_rows, n_joints)),
        f((n_rows, n_joints)),
        f((n_rows, n_joints)),
        f(n_rows, dtype=np.bool_),
        f((n_rows, 3)),
        f(n_rows),
        f(n_rows),
        f(n_rows),
        f((n_rows, 3)),
    )


class Deploy(NamedTuple):
    """Per-arm bookkeeping of the link-by-link deployment.

    Attributes
    ----------
    active : (n_arms,) index of the deploying joint (n_links when done).
    start : (n_arms,) set-point of the active joint when it started.
    ripple_base : (n_arms,) set-point of the next joint when the active one started.
    ripple_on : (n_arms,) bool: the next joint still counter-rotates.
    """

    active: np.ndarray
    start: np.ndarray
    ripple_base: np.ndarray
    ripple_on: np.ndarray


class Links(NamedTuple):
    """What a deployment step reads and writes per joint: set-points [rad], angles [rad],
    modes, targets [rad], touch readings [N], stopped-on-contact flags."""

    setpoint: np.ndarray
    q: np.ndarray
    mode: np.ndarray
    target: np.ndarray
    touch: np.ndarray
    contact_stop: np.ndarray


class DeployParams(NamedTuple):
    """Arms, links per arm, contact threshold [N], joint limits [rad], ripple on/off."""

    n_arms: int
    n_links: int
    threshold: float
    q_min: float
    q_max: float
    ripple: bool


@numba.njit(cache=True)
def write_commands(
    drv: DriveState, js: Joints, v: Commands, servo: Servo
) -> None:  # pragma: no cover
    """Joint locks (held joints), lock angles, servo set-points, force limits and gains, and
    the contact weights of links held rigid (``servo.rigid_lock_contacts``: the study option
    ``sim.contact_model = "locked_links_as_bus"``)."""
    for j in range(drv.setpoint.shape[0]):
        e = js.lock[j]
        a = js.act[j]
        held = drv.mode[j] == HOLD
        v.eq_active[e] = held
        v.eq_data[e, 0] = drv.setpoint[j]
        v.ctrl[a] = drv.setpoint[j]
        lim = servo.holding_torque if drv.mode[j] == SLIP else drv.stall_limit[j]
        v.forcerange[a, 0] = -lim
        v.forcerange[a, 1] = lim
        on = 0.0 if held else 1.0  # a locked joint's motor is off: no servo torque on the lock
        v.gainprm[a, 0] = on * servo.kp
        v.biasprm[a, 1] = on * -servo.kp
        v.biasprm[a, 2] = on * -servo.kv
    if servo.rigid_lock_contacts:
        # A link whose joints from the ring outwards are all locked is rigid with the bus: in
        # MuJoCo's contact regulariser (compile-time inverse weights) it weighs as the bus.
        nl = servo.n_links
        for first in range(0, drv.setpoint.shape[0], nl):
            rigid = True
            for j in range(first, first + nl):
                rigid = rigid and drv.mode[j] == HOLD
                b = js.body[j]
                src = servo.bus if rigid else b
                v.invweight[b, 0] = v.invweight0[src, 0]
                v.invweight[b, 1] = v.invweight0[src, 1]


@numba.njit(cache=True)
def pre_step(
    drv: DriveState, dp: DriveParams, js: Joints, v: Commands, servo: Servo
) -> None:  # pragma: no cover - compiled
    """Before ``mj_step``: advance the drives (:func:`ejecta.grappler.drive.step_drives`),
    then :func:`write_commands`."""
    _step_kernel(drv, dp)
    write_commands(drv, js, v, servo)


@numba.njit(cache=True)
def _joint_readings(
    drv: DriveState, rd: Readings, js: Joints, v: Views, c: Constraints, dt: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """Joint angles, rates, touch, drive torques (lock force when held, servo otherwise);
    returns the drive work of the period (positive part, absolute) [J]."""
    n = drv.q.shape[0]
    for j in range(n):
        drv.q[j] = v.qpos[js.qadr[j]]
        drv.qdot[j] = v.qvel[js.dadr[j]]
        rd.touch[j] = v.sensordata[js.touch[j]]
        rd.lock[j] = 0.0
    for i in range(c.efc_type.shape[0]):  # constraint force of each active joint lock
        if c.efc_type[i] == _EQ:
            f = js.eq_to_flat[c.efc_id[i]]
            if f >= 0:
                rd.lock[f] = c.efc_force[i]
    wp = 0.0
    wa = 0.0
    for j in range(n):
        if drv.mode[j] == HOLD:
            drv.tau[j] = rd.lock[j]
        else:
            drv.tau[j] = v.actuator_force[js.act[j]]
        p = drv.tau[j] * drv.qdot[j]
        if p > 0.0:
            wp += p
        wa += abs(p)
    return wp * dt, wa * dt


@numba.njit(cache=True)
def _rock_forces(c: Constraints, rock_geom: int) -> tuple[float, float]:  # pragma: no cover
    """Total and largest normal contact force on the rock [N] (the first row of an elliptic
    contact is its normal force)."""
    total = 0.0
    fmax = 0.0
    for k in range(c.con_geom.shape[0]):
        if c.con_geom[k, 0] == rock_geom or c.con_geom[k, 1] == rock_geom:
            a = c.con_efc[k]
            if a >= 0:
                fn = abs(c.efc_force[a])
                total += fn
                if fn > fmax:
                    fmax = fn
    return total, fmax


@numba.njit(cache=True)
def _touch_consistent(
    rd: Readings, js: Joints, c: Constraints, thr: float, geom_seen: np.ndarray
) -> bool:  # pragma: no cover - compiled
    """False if a link's touch reads above ``thr`` while MuJoCo lists no contact of it."""
    n = rd.touch.shape[0]
    any_sensing = False
    for j in range(n):
        if rd.touch[j] > thr:
            any_sensing = True
            break
    if not any_sensing:
        return True
    ncon = c.con_geom.shape[0]
    if ncon == 0:
        return False
    geom_seen[:] = False
    for k in range(ncon):
        geom_seen[c.con_geom[k, 0]] = True
        geom_seen[c.con_geom[k, 1]] = True
    for j in range(n):
        if rd.touch[j] > thr and not geom_seen[js.geom[j]]:
            return False
    return True


@numba.njit(cache=True)
def _relative_state(
    v: Views, sc: Scene, r_rel: np.ndarray
) -> tuple[float, float]:  # pragma: no cover - compiled
    """Rock centre in the bus frame (into ``r_rel``) [m]; relative rate [rad/s] and speed
    [m/s] (free-joint linear velocity is the body origin's, in world axes)."""
    bus, rock, bdof, rdof = sc.bus, sc.rock, sc.bus_dof, sc.rock_dof
    xmat, qvel = v.xmat, v.qvel
    dx0 = v.xipos[rock, 0] - v.xpos[bus, 0]
    dx1 = v.xipos[rock, 1] - v.xpos[bus, 1]
    dx2 = v.xipos[rock, 2] - v.xpos[bus, 2]
    for k in range(3):  # r_bus.T @ dx
        r_rel[k] = xmat[bus, k] * dx0 + xmat[bus, 3 + k] * dx1 + xmat[bus, 6 + k] * dx2
    wb = np.empty(3)
    wr = np.empty(3)
    for k in range(3):
        wb[k] = (
            xmat[bus, 3 * k] * qvel[bdof + 3]
            + xmat[bus, 3 * k + 1] * qvel[bdof + 4]
            + xmat[bus, 3 * k + 2] * qvel[bdof + 5]
        )
        wr[k] = (
            xmat[rock, 3 * k] * qvel[rdof + 3]
            + xmat[rock, 3 * k + 1] * qvel[rdof + 4]
            + xmat[rock, 3 * k + 2] * qvel[rdof + 5]
        )
    c0 = wb[1] * dx2 - wb[2] * dx1
    c1 = wb[2] * dx0 - wb[0] * dx2
    c2 = wb[0] * dx1 - wb[1] * dx0
    v0 = qvel[rdof] - qvel[bdof] - c0
    v1 = qvel[rdof + 1] - qvel[bdof + 1] - c1
    v2 = qvel[rdof + 2] - qvel[bdof + 2] - c2
    d0 = wr[0] - wb[0]
    d1 = wr[1] - wb[1]
    d2 = wr[2] - wb[2]
    return math.sqrt(d0 * d0 + d1 * d1 + d2 * d2), math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)


@numba.njit(cache=True)
def _sweep_beyond(
    v: Views, js: Joints, bus: int, length: float, far_side: float
) -> float:  # pragma: no cover - compiled
    """How far the arm tips reach beyond the rock's far side along the approach axis [m]."""
    best = -np.inf
    for j in range(js.body.shape[0]):
        b = js.body[j]
        tip = 0.0
        for k in range(3):
            e = v.xpos[b, k] + length * v.xmat[b, 3 * k] - v.xpos[bus, k]
            tip += e * v.xmat[bus, 3 * k + 2]
        if tip > best:
            best = tip
    return best - far_side


@numba.njit(cache=True)
def post_step(
    drv: DriveState,
    rd: Readings,
    js: Joints,
    sc: Scene,
    v: Views,
    c: Constraints,
    p: Sensing,
    log: LogRows,
    row: int,
    work: np.ndarray,
    geom_seen: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """Measurements after one control period, written to log row ``row`` (``log.t`` and
    ``log.state`` are the caller's); ``work`` (2,) accumulates the drive work [J]. Returns
    True when the rock has escaped (beyond 1.2 ``p.reach`` or behind the bus face)."""
    wp, wa = _joint_readings(drv, rd, js, v, c, p.dt)
    work[0] += wp
    work[1] += wa
    ftot, fmax = _rock_forces(c, sc.rock_geom)
    r_rel = log.r_rel[row]
    rate, speed = _relative_state(v, sc, r_rel)
    log.force_total[row] = ftot
    log.force_max[row] = fmax
    log.contact_ok[row] = _touch_consistent(rd, js, c, p.threshold, geom_seen)
    log.rate_rel[row] = rate
    log.speed_rel[row] = speed
    if log.state[row] == 1:  # DEPLOY (controller.State)
        far = r_rel[2] + p.z_extent
        log.sweep_beyond[row] = _sweep_beyond(v, js, sc.bus, p.link_length, far)
    else:
        log.sweep_beyond[row] = np.nan
    n = drv.q.shape[0]
    for j in range(n):
        log.tau[row, j] = drv.tau[j]
        log.q[row, j] = drv.q[j]
        log.touch[row, j] = rd.touch[j]
    for k in range(3):
        log.v_rock[row, k] = v.qvel[sc.rock_dof + k]
    dist = math.sqrt(r_rel[0] ** 2 + r_rel[1] ** 2 + r_rel[2] ** 2)
    return dist > 1.2 * p.reach or r_rel[2] < -0.01


@numba.njit(cache=True)
def deploy_linkwise(lk: Links, ds: Deploy, p: DeployParams) -> bool:  # pragma: no cover - compiled
    """One period of link-by-link deployment (flat arrays, arm-major); True when all done.

    The arithmetic of :func:`ejecta.grappler.controller._deploy_linkwise_py`, joint by joint.
    """
    nl = p.n_links
    mode, setpoint, q, touch = lk.mode, lk.setpoint, lk.q, lk.touch
    for a in range(p.n_arms):
        f = a * nl
        k = ds.active[a]
        if k >= nl:
            continue
        if mode[f + k] == DRIVE:
            sensed = False
            for kk in range(k, nl):
                if touch[f + kk] > p.threshold:
                    sensed = True
                    break
            if sensed:
                mode[f + k] = HOLD  # stop on contact: the motor stops, the worm locks
                setpoint[f + k] = q[f + k]
                lk.contact_stop[f + k] = True
        if mode[f + k] == HOLD:
            k += 1
            ds.active[a] = k
            if k >= nl:
                continue
            mode[f + k] = DRIVE
            lk.target[f + k] = p.q_max
            ds.start[a] = setpoint[f + k]
            if k + 1 < nl:
                ds.ripple_base[a] = setpoint[f + k + 1]
                ds.ripple_on[a] = p.ripple
        if p.ripple and ds.ripple_on[a] and k + 1 < nl:
            stalled = mode[f + k + 1] == HOLD and setpoint[f + k] != ds.start[a]
            if mode[f + k] != DRIVE or stalled:
                ds.ripple_on[a] = False
                mode[f + k + 1] = HOLD
                setpoint[f + k + 1] = q[f + k + 1]
            else:
                mode[f + k + 1] = FOLLOW
                want = ds.ripple_base[a] - (setpoint[f + k] - ds.start[a])
                setpoint[f + k + 1] = max(want, p.q_min)
    for a in range(p.n_arms):
        if ds.active[a] < nl:
            return False
    return True


@numba.njit(cache=True)
def hold_done(
    held_for: float,
    n: int,
    rate_rel: np.ndarray,
    speed_rel: np.ndarray,
    hold_time: float,
    hold_time_max: float,
    rate_ok: float,
    speed_ok: float,
) -> bool:  # pragma: no cover - compiled
    """The hold's end test after ``held_for`` [s] with ``n`` log rows: at ``hold_time_max``, or
    after ``hold_time`` once the last row's relative rate and speed are below ``rate_ok``
    [rad/s] and ``speed_ok`` [m/s] (:meth:`CaptureController._hold_done`)."""
    if held_for >= hold_time_max - 1e-12:
        return True
    if held_for < hold_time - 1e-12 or n == 0:
        return False
    return rate_rel[n - 1] < rate_ok and speed_rel[n - 1] < speed_ok


# Plain-tuple entry points. Numba types a named-tuple argument in Python, field by field, and
# a plain tuple in its C fast path: post_step's eleven bundles cost ~25 us a call as named
# tuples and 7 us as plain ones, against ~2 us of arithmetic (issue 14, item 5). The controller
# binds its bundles once as plain tuples (the same arrays) and calls these, which rebuild the
# named tuples inside compiled code, where that costs nothing.
@numba.njit(cache=True)
def pre_step_t(
    drv: tuple, dp: tuple, js: tuple, v: tuple, servo: tuple
) -> None:  # pragma: no cover - compiled
    """:func:`pre_step` on plain tuples."""
    pre_step(DriveState(*drv), DriveParams(*dp), Joints(*js), Commands(*v), Servo(*servo))


@numba.njit(cache=True)
def post_step_t(
    drv: tuple,
    rd: tuple,
    js: tuple,
    sc: tuple,
    v: tuple,
    c: tuple,
    p: tuple,
    log: tuple,
    row: int,
    work: np.ndarray,
    geom_seen: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """:func:`post_step` on plain tuples."""
    return post_step(
        DriveState(*drv),
        Readings(*rd),
        Joints(*js),
        Scene(*sc),
        Views(*v),
        Constraints(*c),
        Sensing(*p),
        LogRows(*log),
        row,
        work,
        geom_seen,
    )


@numba.njit(cache=True)
def deploy_linkwise_t(lk: tuple, ds: tuple, p: tuple) -> bool:  # pragma: no cover - compiled
    """:func:`deploy_linkwise` on plain tuples."""
    return deploy_linkwise(Links(*lk), Deploy(*ds), DeployParams(*p))


# Compiled stretches of control periods (issue 14, item 5): the periods of the deployment and
# of the hold run in one call up to the next event, MuJoCo's C mj_step called through its
# address and the step's contacts read through the mjData layout (ejecta.grappler.mjcall).
# Each period is the Python loop's period, operation for operation
# (tests/grappler/test_grappler_compiled_loop.py holds the two bit-identical).

#: Stretch outcomes: stopped after a complete period (a snapshot is due and its rows are
#: full, the rock escaped or the time limit passed); the next period's deployment step ran and
#: its transition is the caller's; stopped before the next period, which the caller runs (the
#: hold ends, the log is full).
AFTER_PERIOD, DEPLOY_EVENT, YIELD = 0, 1, 2


@numba.njit(cache=True)
def _read_constraints(
    lay: mjcall.Layout, d: int, scr: mjcall.Scratch
) -> tuple[mjcall.Scratch, Constraints]:  # pragma: no cover - compiled
    """The step's constraints and contacts, copied into ``scr`` (grown when short): the
    (possibly new) scratch and the :class:`Constraints` view of it."""
    ncon, nefc = mjcall.step_counts(lay, d)
    if ncon > scr.con_geom.shape[0] or nefc > scr.efc_force.shape[0]:
        nc = 2 * max(ncon, scr.con_geom.shape[0])
        ne = 2 * max(nefc, scr.efc_force.shape[0])
        scr = mjcall.Scratch(
            np.zeros(ne, np.int32),
            np.zeros(ne, np.int32),
            np.zeros(ne),
            np.zeros((nc, 2), np.int32),
            np.zeros(nc, np.int32),
        )
    mjcall.read_step(lay, d, scr.efc_type, scr.efc_id, scr.efc_force, scr.con_geom, scr.con_efc)
    c = Constraints(
        scr.efc_type[:nefc],
        scr.efc_id[:nefc],
        scr.efc_force[:nefc],
        scr.con_geom[:ncon],
        scr.con_efc[:ncon],
    )
    return scr, c


@numba.njit(cache=True)
def period_stretch_t(
    lay_t: tuple,
    m: int,
    d: int,
    n_sub: int,
    state: int,
    pre: tuple,
    post: tuple,
    p_t: tuple,
    log_t: tuple,
    n0: int,
    work: np.ndarray,
    geom_seen: np.ndarray,
    dep: tuple,
    clock: tuple,
    tick0: int,
    record_every: int,
    snaps: tuple,
    scr_t: tuple,
) -> tuple[int, int, bool, bool]:  # pragma: no cover - compiled
    """Control periods of the deployment (``state`` 1) or the hold (3) from log row ``n0`` on,
    bundles as plain tuples (as the controller binds them).

    Each period is the controller's decision - the deployment step (``dep``: links, arms,
    parameters), or the hold's end test - then :func:`pre_step`, ``n_sub`` MuJoCo steps and
    :func:`post_step`. ``clock`` is (deployment start, deployment time limit, hold start,
    hold_time, hold_time_max, damped rate, damped speed, run time limit) [s, rad/s, m/s];
    ``tick0`` the controller's period count. Every ``record_every`` periods ``qpos`` is kept in
    ``snaps`` (rows (k, nq), times (k,), the count (1,)), the log's snapshot rows.

    Returns (periods completed, outcome, flag, escaped): after :data:`AFTER_PERIOD` the flag
    says a snapshot is due that found the rows full (the caller grows them and takes it),
    after :data:`DEPLOY_EVENT` that the deployment is complete.
    """
    lay = mjcall.Layout(*lay_t)
    drv, dp, js = DriveState(*pre[0]), DriveParams(*pre[1]), Joints(*pre[2])
    cmd, servo = Commands(*pre[3]), Servo(*pre[4])
    rd, sc, v = Readings(*post[1]), Scene(*post[3]), Views(*post[4])
    p, log = Sensing(*p_t), LogRows(*log_t)
    lk, ds, dpar = Links(*dep[0]), Deploy(*dep[1]), DeployParams(*dep[2])
    scr = mjcall.Scratch(*scr_t)
    snap_q, snap_t, n_snap = snaps
    t_deploy, t_max, t_state, hold_time, hold_time_max, rate_ok, speed_ok, t_limit = clock
    n = n0
    tick = tick0
    while True:
        if n >= log.t.shape[0]:
            return n - n0, YIELD, False, False
        now = mjcall.data_time(lay, d)
        if state == 1:  # DEPLOY (controller.State): the deployment step
            done = deploy_linkwise(lk, ds, dpar)
            if done or now - t_deploy > t_max:
                return n - n0, DEPLOY_EVENT, done, False
        elif hold_done(
            now - t_state,
            n,
            log.rate_rel,
            log.speed_rel,
            hold_time,
            hold_time_max,
            rate_ok,
            speed_ok,
        ):  # HOLD: the hold ends in this period; the caller takes the transition
            return n - n0, YIELD, False, False
        pre_step(drv, dp, js, cmd, servo)
        for _ in range(n_sub):
            mjcall.call_step(lay.mj_step, m, d)
        t = mjcall.data_time(lay, d)
        log.t[n] = t
        log.state[n] = state
        scr, c = _read_constraints(lay, d, scr)
        escaped = post_step(drv, rd, js, sc, v, c, p, log, n, work, geom_seen)
        n += 1
        snap = tick % record_every == 0
        tick += 1
        if snap and n_snap[0] < snap_t.shape[0]:
            k = n_snap[0]
            snap_q[k, :] = v.qpos
            snap_t[k] = t
            n_snap[0] = k + 1
            snap = False
        if escaped or t > t_limit or snap:
            return n - n0, AFTER_PERIOD, snap, escaped

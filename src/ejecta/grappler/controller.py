"""Capture state machine: approach, deploy link by link with stop-on-contact, close, hold, check.

Paper, "Generic Capture Mechanism": after matching position and rate along the target's spin
axis, the spacecraft extends each arm link by link, each link stopping when its contact sensor
fires and the next link then rotating forward, so the object is enveloped with low force; the
undeployed links follow a "rippling" motion that saves drive energy and avoids striking
obstructions beyond the object. The paper gives no algorithm for the ripple; the one here is:

**ripple** - while joint ``k`` of an arm turns forward by ``delta``, joint ``k+1`` turns back by
``delta`` (down to its lower limit). The undeployed remainder then keeps its direction and
*translates* with the tip of link ``k`` instead of swinging about joint ``k``: the tip of the arm
sweeps a circle of one link length instead of the whole remaining arm length, the drive moves
the remainder's mass instead of its moment of inertia about a distant joint, and when link ``k``
stops the next link starts from the previous link's direction, already close to the object.
The counter-rotation wave travels down the arm one joint at a time (hence "ripple").

**sequential** - link by link with stop-on-contact, remainder rigid (it swings with the link).

**naive** - the baseline the issue asks for: every joint of every arm closes at once, each joint
stopping when its own link senses contact.

A link "senses contact" when its touch sensor (the paper's contact wire) exceeds
``contact_threshold``; for link-by-link strategies the active joint stops when any link from it
outwards senses contact, since all of them are moved by it.

States: ``APPROACH`` (wait for the rock within the trigger gap; translation and rate matching are
done upstream by GNC, the residual relative state being this simulation's input), ``DEPLOY``,
``CLOSE`` (each joint turns a little further until the low grip torque is reached: a preload so
friction can damp the rock's spin), ``HOLD`` (rates damp: ``hold_time``, then until the rock
is quiet with a margin, at most ``hold_time_max``), ``CHECK`` (cage test, see
:mod:`ejecta.grappler.capture`), then ``CAPTURED`` or ``FAILED``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from enum import IntEnum

import mujoco
import numpy as np

from ejecta.grappler import kernels, mjcall
from ejecta.grappler.drive import DRIVE, FOLLOW, HOLD, DriveParams, drive_state
from ejecta.grappler.model import GrapplerModel, drive_gains, stowed_height

if int(mujoco.mjtConstraint.mjCNSTR_EQUALITY) != kernels._EQ:  # pragma: no cover
    raise ImportError("mujoco's mjCNSTR_EQUALITY changed: update ejecta.grappler.kernels._EQ")


class State(IntEnum):
    """Capture state machine states."""

    APPROACH = 0
    DEPLOY = 1
    CLOSE = 2
    HOLD = 3
    CHECK = 4
    CAPTURED = 5
    FAILED = 6


#: Per-arm bookkeeping of the link-by-link deployment (a named tuple of arrays).
DeployState = kernels.Deploy


class Log:
    """Time histories recorded at every control step, in preallocated arrays.

    Rows are filled by :func:`ejecta.grappler.kernels.post_step`; the capacity doubles when it
    runs out. Full ``qpos`` snapshots are kept every ``record_every`` steps (``qpos``,
    ``qpos_t``), in preallocated rows too: the compiled stretches write them without returning
    to Python (:func:`ejecta.grappler.kernels.period_stretch_t`), which takes the one that
    finds them full (:meth:`add_snapshot` grows them).
    """

    def __init__(self, n_joints: int, capacity: int = 1024, n_qpos: int = 0) -> None:
        self.n = 0
        self.rows = kernels.log_rows(max(16, int(capacity)), n_joints)
        self.rows_t = tuple(self.rows)  # the same arrays as a plain tuple, for the kernels
        self.snap_qpos = np.zeros((max(16, int(capacity) // 8), n_qpos))
        self.snap_t = np.zeros(self.snap_qpos.shape[0])
        self.n_snap = np.zeros(1, dtype=np.int64)  # an array: the kernels count in it

    def add_snapshot(self, qpos: np.ndarray, t: float) -> None:
        """Keep a ``qpos`` snapshot at time ``t`` [s], growing the rows when full."""
        k = int(self.n_snap[0])
        if k == self.snap_t.shape[0]:
            self.snap_qpos = np.concatenate([self.snap_qpos, np.zeros_like(self.snap_qpos)])
            self.snap_t = np.concatenate([self.snap_t, np.zeros_like(self.snap_t)])
        self.snap_qpos[k] = qpos
        self.snap_t[k] = t
        self.n_snap[0] = k + 1

    @property
    def qpos(self) -> np.ndarray:
        """The ``qpos`` snapshots ((n, nq); a view)."""
        return self.snap_qpos[: int(self.n_snap[0])]

    @property
    def qpos_t(self) -> np.ndarray:
        """Their times [s] ((n,); a view)."""
        return self.snap_t[: int(self.n_snap[0])]

    def next_row(self) -> int:
        """Index of the next row, growing the arrays when full."""
        if self.n == self.rows.t.shape[0]:
            self.rows = kernels.LogRows(*(np.concatenate([x, np.zeros_like(x)]) for x in self.rows))
            self.rows_t = tuple(self.rows)
        return self.n

    def arrays(self) -> dict[str, np.ndarray]:
        """The log as numpy arrays (one row per control step; copies)."""
        out = {k: v[: self.n].copy() for k, v in self.rows._asdict().items()}
        out["qpos"] = self.qpos.copy()
        out["qpos_t"] = self.qpos_t.copy()
        return out


def _deploy_linkwise(ctl: CaptureController, ripple: bool) -> bool:
    """One control step of link-by-link deployment; returns True when every arm is done.

    Runs the compiled :func:`ejecta.grappler.kernels.deploy_linkwise` (the same arithmetic as
    :func:`_deploy_linkwise_py`, the reference kept for the equality test). The bundles are
    built once per controller (views of its arrays) and kept on it.
    """
    cache = getattr(ctl, "_deploy_bundles", None)
    if cache is None or cache[0] != ripple:
        na, nl = ctl.shape
        c = ctl.cfg
        lk = kernels.Links(ctl.setpoint, ctl.q, ctl.mode, ctl.target, ctl.touch, ctl.contact_stop)
        p = kernels.DeployParams(
            na,
            nl,
            float(c.controller.contact_threshold),
            float(c.arms.q_min),
            float(c.arms.q_max),
            bool(ripple),
        )
        cache = (ripple, tuple(lk), tuple(ctl.deploy), tuple(p))
        ctl._deploy_bundles = cache
    return bool(kernels.deploy_linkwise_t(*cache[1:]))


def _deploy_linkwise_py(ctl: CaptureController, ripple: bool) -> bool:
    """Numpy/Python reference of :func:`_deploy_linkwise` (same arguments and result)."""
    na, nl = ctl.shape
    ds = ctl.deploy
    touch = ctl.touch.reshape(na, nl) > ctl.cfg.controller.contact_threshold
    sp = ctl.setpoint.reshape(na, nl)
    mode = ctl.mode.reshape(na, nl)
    q_min = ctl.cfg.arms.q_min
    for a in range(na):
        k = int(ds.active[a])
        if k >= nl:
            continue
        if mode[a, k] == DRIVE and touch[a, k:].any():
            mode[a, k] = HOLD  # stop on contact: the motor stops, the worm locks
            sp[a, k] = ctl.q.reshape(na, nl)[a, k]
            ctl.contact_stop.reshape(na, nl)[a, k] = True
        if mode[a, k] == HOLD:
            k += 1
            ds.active[a] = k
            if k >= nl:
                continue
            mode[a, k] = DRIVE
            ctl.target.reshape(na, nl)[a, k] = ctl.cfg.arms.q_max
            ds.start[a] = sp[a, k]
            if k + 1 < nl:
                ds.ripple_base[a] = sp[a, k + 1]
                ds.ripple_on[a] = ripple
        if ripple and ds.ripple_on[a] and k + 1 < nl:
            if mode[a, k] != DRIVE or (mode[a, k + 1] == HOLD and sp[a, k] != ds.start[a]):
                # The active joint stopped, or the remainder stalled (the drive locked it).
                ds.ripple_on[a] = False
                mode[a, k + 1] = HOLD
                sp[a, k + 1] = ctl.q.reshape(na, nl)[a, k + 1]
            else:
                mode[a, k + 1] = FOLLOW
                want = ds.ripple_base[a] - (sp[a, k] - ds.start[a])
                sp[a, k + 1] = max(want, q_min)
    return bool((ds.active >= nl).all())


def _deploy_naive(ctl: CaptureController) -> bool:
    """One control step of the naive closing: all joints at once, each stops on its own contact."""
    touch = ctl.touch > ctl.cfg.controller.contact_threshold
    stop = touch & (ctl.mode == DRIVE)
    ctl.mode[stop] = HOLD
    ctl.setpoint[stop] = ctl.q[stop]
    ctl.contact_stop[stop] = True
    return bool((ctl.mode == HOLD).all())


#: Deployment strategies: name -> one control step (returns True when deployment is complete).
STRATEGIES: dict[str, Callable[[CaptureController], bool]] = {
    "ripple": lambda c: _deploy_linkwise(c, ripple=True),
    "sequential": lambda c: _deploy_linkwise(c, ripple=False),
    "naive": _deploy_naive,
}


class CaptureController:
    """Runs the capture state machine on a :class:`GrapplerModel`.

    Parameters
    ----------
    gm : GrapplerModel
        The compiled scene.
    d : MjData
        Its data at the start (from :func:`ejecta.grappler.model.initial_data`).
    record_every : int
        Keep a full ``qpos`` snapshot every this many control steps (for images/animation).
    sequence : bool
        Run the capture state machine; False leaves the drives to the caller (``mode``,
        ``target``), for drive tests and hand-driven studies.
    """

    def __init__(
        self,
        gm: GrapplerModel,
        d: mujoco.MjData,
        record_every: int = 10,
        sequence: bool = True,
    ) -> None:
        self.gm = gm
        self.cfg = gm.scenario
        self.m = gm.model
        self.d = d
        self.shape = gm.shape
        self.sequence = sequence
        self.record_every = max(1, int(record_every))
        self.n_sub = max(1, round(self.cfg.controller.control_dt / self.m.opt.timestep))
        self.dt = self.n_sub * self.m.opt.timestep
        self._bind_kernels()
        self.contact_stop = np.zeros(self.q.size, dtype=bool)
        na = self.shape[0]
        self.deploy = DeployState(
            active=np.full(na, -1, dtype=np.int64),
            start=np.zeros(na),
            ripple_base=np.zeros(na),
            ripple_on=np.zeros(na, dtype=bool),
        )
        self.state = State.APPROACH
        self.t_state = 0.0
        self.t_deploy = math.nan
        self.t_hold = math.nan
        self._work = np.zeros(2)
        c = self.cfg.controller
        periods = (c.t_max + c.close_time + c.hold_time_max + 2.0) / self.dt
        self.log = Log(self.q.size, capacity=min(int(periods) + 2, 1024), n_qpos=self.m.nq)
        self._tick = 0
        self._escaped = False
        # (ripple, Links, Deploy, DeployParams) as plain tuples, once deploying
        self._deploy_bundles: tuple | None = None
        self._mj_seconds_other = 0.0  # MuJoCo's step time on the capture's other scenes [s]
        self._write_commands()

    def _bind_kernels(self) -> None:
        """The kernels' bundles: ids, views of the MuJoCo buffers, drive state, constants."""
        gm, m, d, cfg = self.gm, self.m, self.d, self.cfg
        n = gm.link_geoms.size
        self.act_ids = gm.drive_act.ravel()
        self.eq_to_flat = -np.ones(m.neq, dtype=np.int64)
        self.eq_to_flat[gm.drive_lock.ravel()] = np.arange(n)
        flat = [
            np.ascontiguousarray(a.ravel(), dtype=np.int64)
            for a in (
                gm.joint_qpos,
                gm.joint_dof,
                gm.drive_act,
                gm.touch_adr,
                gm.link_geoms,
                gm.link_bodies,
                gm.drive_lock,
            )
        ]
        self._joints = kernels.Joints(*flat, self.eq_to_flat)
        self._scene = kernels.Scene(
            gm.bus_body, gm.rock_body, gm.bus_dof, gm.rock_dof, gm.rock_geom
        )
        self._views = kernels.Views(
            d.qpos, d.qvel, d.xpos, d.xmat, d.xipos, d.sensordata, d.actuator_force
        )
        self._commands = kernels.Commands(
            d.eq_active,
            m.eq_data,
            d.ctrl,
            m.actuator_forcerange,
            m.actuator_gainprm,
            m.actuator_biasprm,
            m.body_invweight0,
            gm.invweight0 if gm.invweight0.size else m.body_invweight0.copy(),
        )
        setpoint = d.qpos[self._joints.qadr].copy()
        self.drv = drive_state(
            setpoint,
            setpoint.copy(),
            np.zeros(n),
            np.zeros(n),
            np.full(n, HOLD, dtype=np.int64),
            setpoint.copy(),
            cfg.drive.stall_torque,
        )
        self._readings = kernels.Readings(np.zeros(n), np.zeros(n))
        dr = cfg.drive
        self._drive_pars = DriveParams(
            float(dr.speed), float(dr.accel), float(dr.holding_torque), float(self.dt)
        )
        self.kp, self.kv = drive_gains(cfg)
        self._servo = kernels.Servo(
            float(self.kp),
            float(self.kv),
            float(dr.holding_torque),
            cfg.sim.contact_model == "locked_links_as_bus",
            int(gm.bus_body),
            int(gm.shape[1]),
        )
        self.reach = cfg.arms.base_radius + cfg.arms.n_links * cfg.arms.link_length
        self.reach += gm.rock.max_radius
        self._sensing = kernels.Sensing(
            float(self.dt),
            float(cfg.controller.contact_threshold),
            float(cfg.arms.link_length),
            float(gm.rock.z_extent),
            float(self.reach),
        )
        self._geom_seen = np.zeros(m.ngeom, dtype=np.bool_)
        c = cfg.controller
        # kernels.hold_done's limits: hold_time, hold_time_max, damped rate and speed
        self._hold_test = (
            float(c.hold_time),
            float(c.hold_time_max),
            c.damp_margin * c.rate_tolerance,
            c.damp_margin * c.speed_tolerance,
        )
        # The bundles as plain tuples of the same arrays (see the kernels' *_t entry points).
        self._pre_args = tuple(
            tuple(b)
            for b in (self.drv, self._drive_pars, self._joints, self._commands, self._servo)
        )
        self._post_args = tuple(
            tuple(b) for b in (self.drv, self._readings, self._joints, self._scene, self._views)
        )
        self._sensing_t = tuple(self._sensing)
        self._scratch = mjcall.scratch()
        # The deployment bundles' types for a hold stretch, which does not read them.
        na, nl = self.shape
        empty = np.zeros(0)
        self._no_deploy = (
            tuple(
                kernels.Links(empty, empty, np.zeros(0, np.int64), empty, empty, np.zeros(0, bool))
            ),
            tuple(kernels.Deploy(np.zeros(0, np.int64), empty, empty, np.zeros(0, bool))),
            tuple(kernels.DeployParams(na, nl, 0.0, 0.0, 0.0, False)),
        )

    # Per-joint arrays of the drive state and readings, by name (views, never copies).
    setpoint = property(lambda self: self.drv.setpoint)
    q = property(lambda self: self.drv.q)
    qd = property(lambda self: self.drv.qdot)
    tau = property(lambda self: self.drv.tau)
    mode = property(lambda self: self.drv.mode)
    target = property(lambda self: self.drv.target)
    vel = property(lambda self: self.drv.vel)
    stall_count = property(lambda self: self.drv.stall_count)
    stall_limit = property(lambda self: self.drv.stall_limit)
    touch = property(lambda self: self._readings.touch)
    work_pos = property(lambda self: float(self._work[0]), doc="positive drive work [J]")
    work_abs = property(lambda self: float(self._work[1]), doc="absolute drive work [J]")

    def mujoco_seconds(self) -> float:
        """Wall time [s] MuJoCo's ``mj_step`` took in this capture so far (its own timer, on
        every scene the capture used): the physics; the rest of the wall time is ours."""
        return mjcall.step_seconds(self.d) + self._mj_seconds_other

    def add_mujoco_seconds(self, seconds: float) -> None:
        """Count MuJoCo step time [s] spent on a scene of this capture's own (the cage test's)."""
        self._mj_seconds_other += float(seconds)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self.d.time)

    # ---------------------------------------------------------------- measurements
    def _write_commands(self) -> None:
        """Locks, servo set-points, force limits and gains for the coming period."""
        kernels.write_commands(self.drv, self._joints, self._commands, self._servo)

    def relative_state(self) -> tuple[np.ndarray, float, float]:
        """Rock centre in the bus frame [m], relative rate [rad/s], relative speed [m/s]."""
        d, gm = self.d, self.gm
        r_bus = d.xmat[gm.bus_body].reshape(3, 3)
        dx = d.xipos[gm.rock_body] - d.xpos[gm.bus_body]
        r_rel = r_bus.T @ dx
        w_bus = r_bus @ d.qvel[gm.bus_dof + 3 : gm.bus_dof + 6]
        r_rock = d.xmat[gm.rock_body].reshape(3, 3)
        w_rock = r_rock @ d.qvel[gm.rock_dof + 3 : gm.rock_dof + 6]
        v_bus0 = d.qvel[gm.bus_dof : gm.bus_dof + 3]
        # Free-joint linear velocity is that of the body origin (bus face centre), in world axes.
        # np.cross costs ~100 us per call from Python; this runs every control step.
        w_x_dx = np.array(
            [
                w_bus[1] * dx[2] - w_bus[2] * dx[1],
                w_bus[2] * dx[0] - w_bus[0] * dx[2],
                w_bus[0] * dx[1] - w_bus[1] * dx[0],
            ]
        )
        v_rel = d.qvel[gm.rock_dof : gm.rock_dof + 3] - v_bus0 - w_x_dx
        dw = w_rock - w_bus
        return r_rel, math.sqrt(float(dw @ dw)), math.sqrt(float(v_rel @ v_rel))

    def rock_contact_forces(self) -> tuple[float, float, bool]:
        """Total and largest normal contact force on the rock [N]; touch/contact consistency.

        Normal forces are read from the constraint solution directly (the first row of an
        elliptic-cone contact is its normal force), vectorised over the contacts. The third
        value is False if some link's touch sensor reads above the contact threshold while
        MuJoCo lists no contact for that link: the check that sensing never fires without a
        contact.
        """
        d = self.d
        ncon = d.ncon
        thr = self.cfg.controller.contact_threshold
        sensing = self.touch > thr
        if ncon == 0:
            return 0.0, 0.0, not sensing.any()
        con = d.contact
        geom = con.geom[:ncon]
        rock = self.gm.rock_geom
        sel = (geom[:, 0] == rock) | (geom[:, 1] == rock)
        total = fmax = 0.0
        if sel.any():
            adr = con.efc_address[:ncon][sel]
            adr = adr[adr >= 0]
            if adr.size:
                fn = np.abs(d.efc_force[adr])
                total = float(fn.sum())
                fmax = float(fn.max())
        ok = True
        if sensing.any():
            seen = self._geom_seen
            seen[:] = False
            seen[geom.ravel()] = True
            ok = bool(seen[self._joints.geom[sensing]].all())
        return total, fmax, ok

    # ---------------------------------------------------------------- state machine
    def _enter(self, state: State) -> None:
        self.state = state
        self.t_state = self.time

    def _approach(self) -> None:
        r_rel, _, _ = self.relative_state()
        gap = r_rel[2] - self.gm.rock.z_extent - stowed_height(self.cfg)
        if gap <= self.cfg.rock.gap + 1e-9 or gap <= 0.0:
            self.t_deploy = self.d.time
            self._enter(State.DEPLOY)
            if self.cfg.controller.strategy == "naive":
                self.mode[:] = DRIVE
                self.target[:] = self.cfg.arms.q_max
            else:
                # Prime every arm with joint 0 "done" at -1 so the step function starts it.
                self.deploy.active[:] = -1
                na, nl = self.shape
                for a in range(na):
                    f = a * nl
                    self.mode[f] = DRIVE
                    self.target[f] = self.cfg.arms.q_max
                    self.deploy.active[a] = 0
                    self.deploy.start[a] = self.setpoint[f]
                    self.deploy.ripple_base[a] = self.setpoint[f + 1]
                    self.deploy.ripple_on[a] = self.cfg.controller.strategy == "ripple"

    def _start_close(self) -> None:
        self._enter(State.CLOSE)
        c = self.cfg.controller
        # Close only the joints that stopped on contact: they press their links onto what they
        # touched, at the low grip torque. The others stay locked (driving them would only push
        # arms against each other).
        sel = self.contact_stop
        self.mode[sel] = DRIVE
        self.target[sel] = np.minimum(self.setpoint[sel] + c.close_angle, self.cfg.arms.q_max)
        self.stall_limit[:] = self.cfg.drive.grip_torque

    def _sequence_step(self) -> None:
        c = self.cfg.controller
        now = self.time
        if self.state == State.APPROACH:
            self._approach()
        if self.state == State.DEPLOY:
            self._after_deploy(STRATEGIES[c.strategy](self), now)
        elif self.state == State.CLOSE:
            if now - self.t_state >= c.close_time or (self.mode == HOLD).all():
                # Lock every running drive where its joint IS (not at its servo set-point, which
                # leads the joint by the tracking error: locking there would press the link
                # into the rock with the unbounded lock force).
                running = self.mode != HOLD
                self.setpoint[running] = self.q[running]
                self.mode[:] = HOLD
                self.stall_limit[:] = self.cfg.drive.stall_torque
                self.t_hold = now
                self._enter(State.HOLD)
        elif self.state == State.HOLD and self._hold_done(now - self.t_state):
            self._enter(State.CHECK)

    def _after_deploy(self, done: bool, now: float) -> None:
        """The transition after a deployment step taken at time ``now``: close when every arm
        is done, fail past the deployment time limit."""
        if done:
            self._start_close()
        elif now - self.t_deploy > self.cfg.controller.t_max:
            self._enter(State.FAILED)

    def _hold_done(self, held_for: float) -> bool:
        """The hold ends after ``hold_time`` once the rock is quiet relative to the bus (rate
        and speed below ``damp_margin`` times the success test's tolerances: a margin, so the
        test at the end does not sit on a knife edge), and at ``hold_time_max`` in any case."""
        rows = self.log.rows
        return bool(
            kernels.hold_done(held_for, self.log.n, rows.rate_rel, rows.speed_rel, *self._hold_test)
        )

    def step(self) -> None:
        """One control period: decide, move the drives, integrate, measure, log.

        :func:`ejecta.grappler.kernels.pre_step` (the drives' period and the commands), the
        physics substeps, then :func:`ejecta.grappler.kernels.post_step` on views of ``MjData``
        (its numpy references: :meth:`relative_state`, :meth:`rock_contact_forces`,
        :func:`ejecta.grappler.drive.measured_torques`).
        """
        if self.sequence:
            self._sequence_step()
        self._period()

    def _period(self) -> None:
        """The physics and measurements of one period, after the state machine's decision."""
        d = self.d
        kernels.pre_step_t(*self._pre_args)
        mujoco.mj_step(self.m, d, self.n_sub)
        lg = self.log
        row = lg.next_row()
        rows = lg.rows
        rows.t[row] = d.time
        rows.state[row] = int(self.state)
        con = d.contact
        cons = (d.efc_type, d.efc_id, d.efc_force, con.geom, con.efc_address)
        self._escaped = bool(
            kernels.post_step_t(
                *self._post_args, cons, self._sensing_t, lg.rows_t, row, self._work, self._geom_seen
            )
        )
        lg.n = row + 1
        if self._tick % self.record_every == 0:
            lg.add_snapshot(d.qpos, d.time)
        self._tick += 1

    def advance(self, t_limit: float = math.inf) -> None:
        """One control period or, where a compiled stretch applies, several: up to the next
        event (a transition, a snapshot, the rock's escape, ``t_limit`` [s] passed).

        The result is that of :meth:`step` repeated, bit for bit
        (:mod:`ejecta.grappler.mjcall`). The stretch covers the deployment of the link-by-link
        strategies and the hold; elsewhere (approach, close, the naive strategy) and where
        MuJoCo's layout cannot be checked this is :meth:`step`.
        """
        lay = mjcall.process_layout() if self.sequence else None
        deploying = self.state == State.DEPLOY and self._deploy_bundles is not None
        if lay is None or not (deploying or self.state == State.HOLD):
            self.step()
            return
        lg, c = self.log, self.cfg.controller
        clock = (self.t_deploy, c.t_max, self.t_state, *self._hold_test, t_limit)
        dep = self._deploy_bundles[1:] if deploying else self._no_deploy
        n, outcome, flag, escaped = kernels.period_stretch_t(
            lay,
            self.m._address,
            self.d._address,
            self.n_sub,
            int(self.state),
            self._pre_args,
            self._post_args,
            self._sensing_t,
            lg.rows_t,
            lg.n,
            self._work,
            self._geom_seen,
            dep,
            clock,
            self._tick,
            self.record_every,
            (lg.snap_qpos, lg.snap_t, lg.n_snap),
            self._scratch,
        )
        lg.n += n
        self._tick += n
        if n:
            self._escaped = bool(escaped)
        if outcome == kernels.AFTER_PERIOD and flag:  # a snapshot that found the rows full
            lg.add_snapshot(self.d.qpos, self.d.time)
        elif outcome == kernels.DEPLOY_EVENT:  # the period's deployment step ran: finish it
            self._after_deploy(bool(flag), self.time)
            self._period()
        elif outcome == kernels.YIELD:
            self.step()

    def escaped(self) -> bool:
        """True when the rock is beyond the arms' reach (or behind the bus face)."""
        if self.log.n == 0:
            r_rel = self.relative_state()[0]
            return bool(math.sqrt(float(r_rel @ r_rel)) > 1.2 * self.reach or r_rel[2] < -0.01)
        return self._escaped

"""Worm-drive model: non-back-drivable joints with a stall torque and a self-locking limit.

A miniature worm drive (paper, Fig. "Link Concept") cannot be turned from its output: the
friction of a worm of small lead angle exceeds the torque an external load produces at the
worm, so a stopped joint keeps its angle however it is loaded, up to the self-locking limit.
When driving, the motor delivers at most its stall torque; against a larger load it stops.

Model - two MuJoCo elements per joint, switched by the controller every control period:

* **motor off (HOLD)**: a hard joint-equality lock at the angle where the joint stopped
  (time constant two steps, impedance 0.999). It is solved with the other constraints, so a held
  joint keeps its angle under any load - below the stall torque and beyond it - which is what
  non-back-drivable means. Its constraint force is the torque the worm carries. If that exceeds
  the ``holding_torque`` (self-locking limit) the joint **slips** (SLIP: the lock is released and
  a servo holding the current angle with at most the holding torque lets it give way), and
  relocks once the load drops.
* **motor on (DRIVE / FOLLOW)**: the lock is released and a position servo with force limit
  equal to the **stall torque** moves the joint towards a set-point that advances at the drive
  speed (spin-up and braking at ``accel``). If the servo sits at its limit for
  :data:`STALL_STEPS` consecutive periods while (nearly) not turning, the drive has
  **stalled**: the joint locks where it is.
  FOLLOW is a joint whose set-point is moved by the controller (the ripple counter-rotation).

A single always-on equality constraint was tried first: its force is unbounded, so a kinematic
joint driving into a contact produced tens of N m within a step. A stiff torque-limited servo
alone chattered on the light chain and cannot hold a joint rigidly. Lock + limited servo gives a
bounded driving torque and a rigid hold, as the real mechanism does.

All functions act on flat arrays (one entry per joint) so the controller vectorises.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numba
import numpy as np

#: Drive modes.
HOLD = 0
DRIVE = 1
FOLLOW = 2
SLIP = 3

#: Control periods the servo must sit at its stall limit before a driving joint counts as
#: stalled (a one-period torque spike when a neighbouring joint stops is not a stall).
STALL_STEPS = 3

_EQ = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)


def lock_torques(d: mujoco.MjData, eq_to_flat: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Torques carried by the active joint locks [N m] (zero for unlocked joints), in place.

    Parameters
    ----------
    d : MjData
        After ``mj_step``.
    eq_to_flat : (neq,) int array
        Maps an equality id to a flat joint index.
    out : (n,) array
        Overwritten.
    """
    out[:] = 0.0
    nefc = d.nefc
    if nefc == 0:
        return out
    mask = d.efc_type[:nefc] == _EQ
    if mask.any():
        flat = eq_to_flat[d.efc_id[:nefc][mask]]
        ok = flat >= 0
        out[flat[ok]] = d.efc_force[:nefc][mask][ok]
    return out


class DriveState(NamedTuple):
    """Per-joint drive state, flat arrays (one entry per joint, arm-major), updated in place.

    Attributes
    ----------
    setpoint : set-point, the lock angle when held [rad].
    q, qdot : measured angle [rad] and rate [rad/s].
    tau : drive torque [N m] (lock force when held, servo force otherwise).
    mode : HOLD, DRIVE, FOLLOW or SLIP (int).
    target : angle each DRIVE joint moves towards [rad].
    vel : current set-point speed of each DRIVE joint [rad/s].
    stall_count : consecutive periods each motor-on joint has spent at its stall limit (int).
    stall_limit : servo force limit of motor-on joints [N m] (the closing phase sets the grip
        torque).
    """

    setpoint: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    mode: np.ndarray
    target: np.ndarray
    vel: np.ndarray
    stall_count: np.ndarray
    stall_limit: np.ndarray


class DriveParams(NamedTuple):
    """Drive constants: speed [rad/s], spin-up/braking rate [rad/s^2], self-locking limit
    [N m] and control period [s]."""

    speed: float
    accel: float
    holding_torque: float
    dt: float


def drive_state(
    setpoint: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    tau: np.ndarray,
    mode: np.ndarray,
    target: np.ndarray,
    stall_limit: float | np.ndarray,
) -> DriveState:
    """A :class:`DriveState` over the given arrays (views kept), zero speeds and stall counts;
    ``stall_limit`` may be a scalar (broadcast to a new per-joint array)."""
    n = q.shape[0]
    limit = np.ascontiguousarray(np.broadcast_to(np.asarray(stall_limit, float), (n,))).copy()
    return DriveState(
        setpoint, q, qdot, tau, mode, target, np.zeros(n), np.zeros(n, dtype=np.int64), limit
    )


def step_drives(state: DriveState, params: DriveParams) -> None:
    """Advance the worm drives' modes and set-points by one control period (in place).

    A numba kernel doing per joint exactly the arithmetic of :func:`step_drives_numpy` (the
    joints are independent), ~50x faster per call (issue 14: the controller's cost).

    Parameters
    ----------
    state : DriveState
        Set-points, measurements, modes, targets, speeds, stall counters and limits.
    params : DriveParams
        Drive speed and spin-up rate, self-locking limit, control period.
    """
    _step_kernel(state, DriveParams(*(float(x) for x in params)))


@numba.njit(cache=True)
def _step_kernel(s: DriveState, p: DriveParams) -> None:  # pragma: no cover - compiled
    speed, accel, holding, dt = p.speed, p.accel, p.holding_torque, p.dt
    for i in range(s.q.shape[0]):
        m = s.mode[i]
        motor_on = m == DRIVE or m == FOLLOW
        if m == DRIVE:
            direction = np.sign(s.target[i] - s.setpoint[i])
        else:
            direction = np.sign(s.setpoint[i] - s.q[i])
        at_limit = (abs(s.tau[i]) >= 0.98 * s.stall_limit[i]) and (
            s.qdot[i] * direction < 0.2 * speed
        )
        at_limit = at_limit or (motor_on and (s.qdot[i] * direction < -0.2 * speed))
        if motor_on and at_limit:
            s.stall_count[i] = s.stall_count[i] + 1
        else:
            s.stall_count[i] = 0
        if motor_on and s.stall_count[i] >= STALL_STEPS:
            s.setpoint[i] = s.q[i]
            m = HOLD
        slip = m == HOLD and abs(s.tau[i]) > holding
        if slip:
            m = SLIP
        if m == SLIP and not slip and abs(s.tau[i]) < 0.9 * holding:
            s.setpoint[i] = s.q[i]
            m = HOLD
        if m == SLIP:
            s.setpoint[i] = s.q[i]
        if m == DRIVE:
            delta = s.target[i] - s.setpoint[i]
            v = min(s.vel[i] + accel * dt, speed)
            v = min(v, np.sqrt(2.0 * accel * abs(delta)) + accel * dt)
            s.vel[i] = v
            s.setpoint[i] += min(max(delta, -v * dt), v * dt)
            if abs(delta) <= v * dt:
                m = HOLD
                s.setpoint[i] = s.q[i]
        s.mode[i] = m
        if m != DRIVE:
            s.vel[i] = 0.0


def step_drives_numpy(state: DriveState, params: DriveParams) -> None:
    """Reference (numpy) implementation of :func:`step_drives` (same parameters), kept as the
    oracle of the equality test of the compiled kernel."""
    setpoint, q, qdot, tau, mode, target, vel, stall_count, stall_torque = state
    speed, accel, holding_torque, dt = params
    if not mode.any():  # every joint held (HOLD == 0): only the self-locking limit can act
        if not (np.abs(tau) > holding_torque).any():
            stall_count[:] = 0
            vel[:] = 0.0
            return
    motor_on = (mode == DRIVE) | (mode == FOLLOW)
    # Stalled: at the torque limit and not advancing in the commanded direction (turning
    # backwards included: a worm is not back-driven while its motor runs either). A drive at its
    # limit that still advances is accelerating its chain, not stalled.
    direction = np.where(mode == DRIVE, np.sign(target - setpoint), np.sign(setpoint - q))
    at_limit = (np.abs(tau) >= 0.98 * stall_torque) & (qdot * direction < 0.2 * speed)
    at_limit |= motor_on & (qdot * direction < -0.2 * speed)
    stall_count[:] = np.where(motor_on & at_limit, stall_count + 1, 0)
    stalled = motor_on & (stall_count >= STALL_STEPS)
    if stalled.any():
        setpoint[stalled] = q[stalled]
        mode[stalled] = HOLD
    slip = (mode == HOLD) & (np.abs(tau) > holding_torque)
    mode[slip] = SLIP
    relock = (mode == SLIP) & ~slip & (np.abs(tau) < 0.9 * holding_torque)
    if relock.any():
        setpoint[relock] = q[relock]
        mode[relock] = HOLD
    slipping = mode == SLIP
    setpoint[slipping] = q[slipping]
    driving = mode == DRIVE
    if driving.any():
        delta = target[driving] - setpoint[driving]
        v = np.minimum(vel[driving] + accel * dt, speed)
        v = np.minimum(v, np.sqrt(2.0 * accel * np.abs(delta)) + accel * dt)
        vel[driving] = v
        setpoint[driving] += np.clip(delta, -v * dt, v * dt)
        arrived = np.abs(delta) <= v * dt
        idx = np.flatnonzero(driving)[arrived]
        mode[idx] = HOLD
        setpoint[idx] = q[idx]  # lock where the joint is, not where the servo aimed
    vel[mode != DRIVE] = 0.0


def apply_drives(
    m: mujoco.MjModel,
    d: mujoco.MjData,
    act_ids: np.ndarray,
    lock_ids: np.ndarray,
    setpoint: np.ndarray,
    mode: np.ndarray,
    stall_torque: float | np.ndarray,
    holding_torque: float,
    kp: float,
    kv: float,
    cache: dict | None = None,
) -> None:
    """Write locks, servo set-points and servo force limits for the coming period.

    (The capture controller does the same writes through the compiled
    :func:`ejecta.grappler.kernels.write_commands`; this numpy form is the reference.)

    ``cache`` (a dict owned by the caller) skips rewriting the force limits and gains when
    neither the modes nor the limits changed since the last call.
    """
    locked = mode == HOLD
    d.eq_active[lock_ids] = locked
    m.eq_data[lock_ids, 0] = setpoint
    d.ctrl[act_ids] = setpoint
    if cache is not None:
        key = (mode.tobytes(), np.asarray(stall_torque, float).tobytes())
        if cache.get("key") == key:
            return
        cache["key"] = key
    lim = np.where(mode == SLIP, holding_torque, stall_torque) * np.ones_like(setpoint)
    m.actuator_forcerange[act_ids, 0] = -lim
    m.actuator_forcerange[act_ids, 1] = lim
    # A locked joint's motor is off: no servo torque on top of the lock.
    on = ~locked
    m.actuator_gainprm[act_ids, 0] = on * kp
    m.actuator_biasprm[act_ids, 1] = on * -kp
    m.actuator_biasprm[act_ids, 2] = on * -kv


def measured_torques(
    d: mujoco.MjData,
    act_ids: np.ndarray,
    eq_to_flat: np.ndarray,
    mode: np.ndarray,
    lock_buf: np.ndarray,
    out: np.ndarray,
) -> np.ndarray:
    """Drive torque per joint [N m]: lock force when held, servo force otherwise (in place).

    The numpy reference of the torques :func:`ejecta.grappler.kernels.post_step` measures.
    """
    lock_torques(d, eq_to_flat, lock_buf)
    out[:] = np.where(mode == HOLD, lock_buf, d.actuator_force[act_ids])
    return out

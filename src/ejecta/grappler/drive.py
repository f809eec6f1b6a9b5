"""Worm-drive model: non-back-drivable joints with a stall torque and a self-locking limit.

A miniature worm drive (paper, Fig. "Link Concept") cannot be turned from its output: the
friction of a worm of small lead angle exceeds the torque an external load produces at the
worm, so a stopped joint keeps its angle however it is loaded, up to the self-locking limit.
When driving, the motor delivers at most its stall torque; against a larger load it stops.

Model (kinematic velocity control with a torque limit):

* each joint has a MuJoCo velocity servo ``tau = kv (w_cmd - qdot)``, integrated implicitly
  (``implicitfast``), whose force limit the controller sets every period to the **stall torque**
  while the joint drives and to the **holding torque** (self-locking limit, >= stall) while it
  holds;
* the controller closes a position loop on a set-point ``s``: ``w_cmd = sdot + K (s - q)``,
  ``K = 0.5 / control_dt``. While holding, ``sdot = 0`` and the joint is pinned to ``s``: under a
  steady load ``tau`` below the holding torque the angle error is ``tau / (kv K)`` (~1e-4 rad at
  the stall torque with the default gains) and does not grow - non-back-drivable, not a soft
  spring. Above the holding torque the servo saturates and the joint slips (the worm gives);
* while driving, ``s`` advances at the drive speed (spin-up at ``accel``, braking before a known
  target); if the servo sits at its stall limit for :data:`STALL_STEPS` consecutive periods the
  drive has stalled: the set-point is snapped to the measured angle and the joint holds.

A hard joint-equality constraint was tried first; its force is unbounded, so a kinematic joint
pushing into a contact produced tens of N m within a step. A torque-limited servo bounds the
force exactly as a real drive does.

All functions act on flat arrays (one entry per joint) so the controller vectorises.
"""

from __future__ import annotations

import numpy as np

#: Drive modes.
HOLD = 0
DRIVE = 1

#: Control periods the servo must sit at its stall limit before a driving joint counts as
#: stalled (a one-period torque spike when a neighbouring joint stops is not a stall).
STALL_STEPS = 3


def step_drives(
    setpoint: np.ndarray,
    q: np.ndarray,
    tau: np.ndarray,
    mode: np.ndarray,
    target: np.ndarray,
    vel: np.ndarray,
    stall_count: np.ndarray,
    speed: float,
    accel: float,
    stall_torque: float | np.ndarray,
    dt: float,
) -> np.ndarray:
    """Advance the worm-drive set-points by one control period (in place).

    Parameters
    ----------
    setpoint, q, tau : (n,) arrays
        Set-points [rad], measured angles [rad], drive torques of the last step [N m].
    mode : (n,) int array
        ``DRIVE`` or ``HOLD``; driving joints that reach their target or stall become ``HOLD``.
    target : (n,) array
        Angle each driving joint moves towards [rad].
    vel : (n,) array
        Current set-point speed of each joint [rad/s] (in place): it ramps up at ``accel`` as
        the motor spins up, brakes at ``accel`` before the target, and drops to zero when the
        joint stops (a self-locking worm stops as soon as its motor does).
    stall_count : (n,) int array
        Consecutive periods each joint has spent at its stall limit (in place).
    speed : float
        Drive speed [rad/s].
    accel : float
        Spin-up rate of the drive [rad/s^2].
    stall_torque : float or (n,) array
        Torque at which a driving joint stalls [N m] (per joint: the closing phase uses the
        lower grip torque).
    dt : float
        Control period [s].

    Returns
    -------
    sdot : (n,) array
        Set-point rate this period [rad/s] (the servo's feed-forward).
    """
    driving = mode == DRIVE
    at_limit = np.abs(tau) >= 0.98 * stall_torque
    stall_count[:] = np.where(driving & at_limit, stall_count + 1, 0)
    stalled = driving & (stall_count >= STALL_STEPS)
    if stalled.any():
        setpoint[stalled] = q[stalled]
        mode[stalled] = HOLD
        driving &= ~stalled
    sdot = np.zeros_like(setpoint)
    if driving.any():
        delta = target[driving] - setpoint[driving]
        v = np.minimum(vel[driving] + accel * dt, speed)
        v = np.minimum(v, np.sqrt(2.0 * accel * np.abs(delta)) + accel * dt)
        vel[driving] = v
        step = np.clip(delta, -v * dt, v * dt)
        setpoint[driving] += step
        sdot[driving] = step / dt
        arrived = np.abs(delta) <= v * dt
        mode[np.flatnonzero(driving)[arrived]] = HOLD
    vel[mode == HOLD] = 0.0
    return sdot


def servo_command(
    setpoint: np.ndarray, q: np.ndarray, sdot: np.ndarray, dt: float
) -> np.ndarray:
    """Velocity command of the servos: feed-forward plus position loop [rad/s].

    The loop gain ``0.5 / dt`` removes half the position error per control period: fast, and
    well inside the stability limit (1 / dt) of a sampled integrator loop.
    """
    return sdot + (0.5 / dt) * (setpoint - q)


def force_limits(
    mode: np.ndarray, stall_torque: float | np.ndarray, holding_torque: float
) -> np.ndarray:
    """Servo force limit per joint [N m]: stall torque while driving, holding torque otherwise."""
    return np.where(mode == DRIVE, stall_torque, holding_torque)

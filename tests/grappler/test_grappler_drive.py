"""Worm drive: non-back-drivable hold, stall when driving against a load above the stall torque."""

import mujoco
import numpy as np
import pytest

from ejecta.grappler import CaptureController, build_model, initial_data, scenario_with
from ejecta.grappler.drive import DRIVE, HOLD

STALL = 0.03


def _controller(**kw):
    # Rock far away: nothing touches the arms, only the applied load acts on the joint.
    sc = scenario_with(offset=0.4, spin=0.0, **{"drive.stall_torque": STALL}, **kw)
    gm = build_model(sc)
    d = initial_data(gm)
    return CaptureController(gm, d, sequence=False), gm, d


def _run(ctl, gm, d, joint, load, seconds):
    dof = int(gm.joint_dof.ravel()[joint])
    for _ in range(int(seconds / ctl.dt)):
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[dof] = load
        ctl.step()
    return float(ctl.q[joint])


@pytest.mark.parametrize("fraction", [0.3, 0.8, 0.97])
def test_held_joint_keeps_angle_below_stall_torque(fraction):
    ctl, gm, d = _controller()
    j = 1  # a mid-arm joint, carrying the distal links too
    q0 = float(d.qpos[gm.joint_qpos.ravel()[j]])
    for sign in (+1.0, -1.0):
        q = _run(ctl, gm, d, j, sign * fraction * STALL, 0.5)
        assert ctl.mode[j] == HOLD
        assert abs(q - q0) < 2e-4, f"held joint moved {q - q0:.2e} rad under {fraction} stall"


def test_held_joint_holds_beyond_stall_but_slips_beyond_holding_torque():
    ctl, gm, d = _controller()
    j = 0
    q0 = float(ctl.q[j])
    # Non-back-drivable: 3x the stall torque (below the self-locking limit) does not move it.
    q = _run(ctl, gm, d, j, 3.0 * STALL, 0.5)
    assert abs(q - q0) < 2e-4
    # Beyond the self-locking limit the worm gives way, in the direction of the load.
    hold = gm.scenario.drive.holding_torque
    q = _run(ctl, gm, d, j, 1.5 * hold, 0.2)
    assert q - q0 > 0.01


def test_driving_joint_stalls_against_load_above_stall_torque():
    ctl, gm, d = _controller()
    j = 0
    ctl.mode[j] = DRIVE
    ctl.target[j] = 1.0
    q0 = float(ctl.q[j])
    q = _run(ctl, gm, d, j, -2.0 * STALL, 0.5)
    assert ctl.mode[j] == HOLD, "the drive should have stalled and locked"
    assert q - q0 < 0.05, "a stalled drive must not advance"
    # Under a load below the stall torque it reaches its target.
    ctl2, gm2, d2 = _controller()
    ctl2.mode[j] = DRIVE
    ctl2.target[j] = 1.0
    q = _run(ctl2, gm2, d2, j, -0.5 * STALL, 1.5)
    assert q == pytest.approx(1.0, abs=0.03)


def test_seeded_random_loads_below_stall_never_move_a_held_arm():
    rng = np.random.default_rng(12)
    ctl, gm, d = _controller()
    q0 = ctl.q.copy()
    dofs = gm.joint_dof.ravel()
    for _ in range(100):
        d.qfrc_applied[:] = 0.0
        d.qfrc_applied[dofs] = rng.uniform(-0.9, 0.9, dofs.size) * STALL
        ctl.step()
    assert np.all(ctl.mode == HOLD)
    assert np.max(np.abs(ctl.q - q0)) < 2e-4
    assert mujoco.mj_name2id(gm.model, mujoco.mjtObj.mjOBJ_BODY, "rock") >= 0


def test_compiled_drive_step_equals_the_numpy_reference():
    from ejecta.grappler.drive import DriveParams, DriveState, step_drives, step_drives_numpy

    rng = np.random.default_rng(5)
    for _ in range(50):
        n = 36
        stall = rng.uniform(0.01, 0.05, n) if rng.random() < 0.5 else np.full(n, 0.03)
        a = DriveState(
            rng.uniform(-1, 1, n),  # setpoint
            rng.uniform(-1, 1, n),  # q
            rng.uniform(-2, 2, n),  # qdot
            rng.uniform(-0.1, 0.1, n),  # tau
            rng.integers(0, 4, n),  # mode
            rng.uniform(-1.5, 1.5, n),  # target
            rng.uniform(0, 2, n),  # vel
            rng.integers(0, 4, n),  # stall_count
            stall,
        )
        b = DriveState(*(x.copy() for x in a))
        p = DriveParams(1.5, 20.0, 0.06, 0.004)
        step_drives(a, p)
        step_drives_numpy(b, p)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)

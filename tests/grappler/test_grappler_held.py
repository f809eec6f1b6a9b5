"""The cage test on the rigid held scene equals the pulls on the locked-joint scene (issue 14).

:func:`ejecta.grappler.capture.cage_test` pulls the held rock on
:func:`ejecta.grappler.model.build_held_model` (arms rigid at their held angles, fused with the
bus). Here the same nine pulls are also run on the full scene with every joint locked by its
worm-drive constraint, from the same held state: the verdict is the same and the rock's
displacements agree (median difference 0.04 mm; the largest, 1.2 mm of the 6 mm limit, is a
loosely caged rock's path). The held scene has the full scene's geometry
and mass.
"""

import mujoco
import numpy as np
import pytest

from ejecta.grappler import CaptureController, State, build_model, initial_data, scenario_with
from ejecta.grappler.capture import cage_test, pull_displacements
from ejecta.grappler.model import build_held_model, held_data


def _locked_pulls(ctl: CaptureController) -> np.ndarray:
    """The cage test's pulls on the full scene, joints held by their locks."""
    saved = mujoco.MjData(ctl.m)
    mujoco.mj_copyData(saved, ctl.m, ctl.d)
    return pull_displacements(ctl.m, saved, ctl.gm.rock_body, ctl.gm.bus_body, ctl.cfg.controller)


@pytest.fixture(scope="module")
def held():
    sc = scenario_with(
        design="auto", rock_size=0.012, offset=0.003, spin=3.5, rel_speed=0.005, seed=0
    )
    gm = build_model(sc)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    while ctl.state not in (State.CHECK, State.FAILED):
        ctl.step()
    assert ctl.state == State.CHECK
    return ctl


def test_held_scene_has_the_geometry_and_mass_of_the_locked_scene(held):
    ctl = held
    hm = build_held_model(ctl.gm, ctl.q)
    hd = held_data(hm, ctl.gm, ctl.d)
    assert hm.model.nv == 12 and hm.model.neq == 0
    m, d = ctl.m, ctl.d
    for gid in ctl.gm.link_geoms.ravel()[::5]:
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, int(gid))
        hid = mujoco.mj_name2id(hm.model, mujoco.mjtObj.mjOBJ_GEOM, name)
        np.testing.assert_allclose(hd.geom_xpos[hid], d.geom_xpos[gid], atol=1e-6)
    total = float(m.body_subtreemass[ctl.gm.bus_body])
    assert float(hm.model.body_mass[hm.bus_body]) == pytest.approx(total, rel=1e-9)
    np.testing.assert_allclose(hd.xipos[hm.rock_body], d.xipos[ctl.gm.rock_body], atol=1e-7)


def test_cage_test_on_the_held_scene_matches_the_locked_joints(held):
    caged, disp = cage_test(held)
    ref = _locked_pulls(held)
    c = held.cfg.controller
    free_drift = 0.5 * c.pull_accel * c.pull_time**2
    limit = min(c.cage_tolerance * 0.5 * held.cfg.rock.diameter, 0.5 * free_drift)
    assert caged == bool(np.all(ref < limit))
    assert disp.max() < 0.5 * limit and ref.max() < 0.5 * limit  # a clear verdict
    # A loosely caged rock's path differs in detail (the locked scene's links keep a lock
    # compliance and touch each other): typical pulls agree to ~0.05 mm, all to a quarter of
    # the 6 mm limit.
    diff = np.abs(disp - ref)
    assert np.median(diff) < 1e-4 and diff.max() < 0.25 * limit, diff


def test_pulls_restart_from_the_saved_state_as_from_a_fresh_copy(held):
    """The pulls run in the saved data itself, restarted from its integration state: the
    displacements are those of pulls from a fresh copy each time, bit for bit, and the saved
    data is left in its state."""
    from ejecta.grappler.capture import PULL_DIRECTIONS

    ctl = held
    hm = build_held_model(ctl.gm, ctl.q)
    saved = held_data(hm, ctl.gm, ctl.d)
    qpos0, qvel0 = saved.qpos.copy(), saved.qvel.copy()
    c = ctl.cfg.controller
    disp = pull_displacements(hm.model, saved, hm.rock_body, hm.bus_body, c)
    np.testing.assert_array_equal(saved.qpos, qpos0)
    np.testing.assert_array_equal(saved.qvel, qvel0)
    m, rock, bus = hm.model, hm.rock_body, hm.bus_body
    mass = float(m.body_mass[rock])
    ref = np.zeros(len(PULL_DIRECTIONS))
    for i, u in enumerate(PULL_DIRECTIONS):
        work = held_data(hm, ctl.gm, ctl.d)  # a fresh copy of the held state
        r_bus = work.xmat[bus].reshape(3, 3)
        r0 = r_bus.T @ (work.xipos[rock] - work.xpos[bus])
        work.xfrc_applied[rock, :3] = r_bus @ (mass * c.pull_accel * u)
        work.xfrc_applied[bus, :3] = -work.xfrc_applied[rock, :3]
        mujoco.mj_step(m, work, max(1, round(c.pull_time / m.opt.timestep)))
        r_bus = work.xmat[bus].reshape(3, 3)
        ref[i] = np.linalg.norm(r_bus.T @ (work.xipos[rock] - work.xpos[bus]) - r0)
    np.testing.assert_array_equal(disp, ref)

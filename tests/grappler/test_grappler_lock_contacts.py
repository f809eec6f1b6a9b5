"""The study option ``sim.rigid_lock_contacts``: rock contacts on locked links as stiff as on
a rigid arm.

MuJoCo's soft contact is mass-normalised: its regulariser ``efc_R`` comes from the bodies'
inverse weights computed at compile time (``body_invweight0``), which for a link see its own
light inertia through its hinges. A worm-locked link is rigid with the bus (it is not
back-drivable), and the contact time constant was calibrated for a rock meeting a rigidly held
pad (:func:`ejecta.grappler.model.contact_timeconst`). With the option on, each control period
the controller gives every link whose joints from the ring outwards are all locked the bus's
inverse weights, and every other link its compiled ones. Checked here: the weights follow the
locks through a capture, and at a configuration with several locked links pressing on the rock
the regulariser of every rock contact equals the one on the held scene, where the arms are
fused with the bus.
"""

import mujoco
import numpy as np
import pytest

from ejecta.grappler import CaptureController, State, build_model, initial_data, scenario_with
from ejecta.grappler.drive import HOLD
from ejecta.grappler.model import build_held_model, held_data

#: A 3 cm rock on member m, spin axis tilted: several locked links press on it.
CASE = {
    "rock_size": 0.03,
    "offset": 0.004,
    "spin": 1.0,
    "rel_speed": 0.005,
    "seed": 5,
    "design": "auto",
    "rock.spin_tilt": 0.3,
    "sim.rigid_lock_contacts": True,
}


def _rigid_links(ctl: CaptureController) -> np.ndarray:
    locked = (ctl.mode == HOLD).reshape(ctl.gm.shape)
    return np.cumprod(locked, axis=1).astype(bool)


def test_locked_links_take_the_bus_weights_and_free_links_their_own():
    gm = build_model(scenario_with(**CASE))
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    w = gm.model.body_invweight0
    seen = set()
    while ctl.state not in (State.CHECK, State.FAILED):
        ctl.step()
        rigid = _rigid_links(ctl)
        bodies = gm.link_bodies
        np.testing.assert_array_equal(
            w[bodies[rigid]], np.broadcast_to(gm.invweight0[gm.bus_body], w[bodies[rigid]].shape)
        )
        np.testing.assert_array_equal(w[bodies[~rigid]], gm.invweight0[bodies[~rigid]])
        seen.add((bool(rigid.any()), bool((~rigid).any())))
    assert (True, True) in seen  # some links rigid while others move
    np.testing.assert_array_equal(w[gm.bus_body], gm.invweight0[gm.bus_body])


def test_rock_contacts_on_locked_links_regularise_as_on_the_rigid_arm():
    gm = build_model(scenario_with(**CASE))
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    rigid_geoms = gm.link_geoms
    while True:  # until the rock touches at least two links held rigid by their locks
        ctl.step()
        assert ctl.state not in (State.CHECK, State.FAILED)
        on = set(rigid_geoms[_rigid_links(ctl)].tolist())
        touching = {int(g) for i in range(d.ncon) for g in d.contact[i].geom}
        if len(on & touching) >= 2:
            break
    hm = build_held_model(gm, ctl.q)
    hd = held_data(hm, gm, d)
    rock_h = mujoco.mj_name2id(hm.model, mujoco.mjtObj.mjOBJ_GEOM, "g_rock")
    rigid = _rigid_links(ctl).ravel()

    def rock_rows(m, dd, rock):
        out = {}
        for i in range(dd.ncon):
            c = dd.contact[i]
            if rock in (c.geom1, c.geom2) and c.efc_address >= 0:
                other = c.geom1 if c.geom2 == rock else c.geom2
                out[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other)] = dd.efc_R[c.efc_address]
        return out

    full = rock_rows(gm.model, d, gm.rock_geom)
    held = rock_rows(hm.model, hd, rock_h)
    names = {
        f"g_a{i}l{k}": i * gm.shape[1] + k for i in range(gm.shape[0]) for k in range(gm.shape[1])
    }
    on_rigid = [n for n in full if n in names and rigid[names[n]] and n in held]
    assert on_rigid, "no rock contact on a locked link"
    for n in on_rigid:
        assert full[n] == pytest.approx(held[n], rel=0.05), n

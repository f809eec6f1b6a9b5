"""Contact models (``sim.contact_model``): the rock's contacts as stiff as the rigid-pad
calibration assumes.

MuJoCo's soft contact is mass-normalised: its regulariser ``efc_R`` comes from the bodies'
inverse weights computed at compile time (``body_invweight0``), which for a link see its own
light inertia through its hinges. A worm-driven link is not back-drivable, locked or driving,
and the contact time constant was calibrated for a rock meeting a rigidly held pad
(:func:`ejecta.grappler.model.contact_timeconst`).

* ``"rigid_pad"`` (the default): explicit rock-link pairs whose impedance compensates the link's
  compiled weight (:func:`ejecta.grappler.model.rigid_pad_impedance`). Checked here: every rock
  contact, on locked and on driven links, regularises as on the held scene (arms fused with the
  bus) within 5 %, where MuJoCo's compiled weights make it 1.5-7x softer.
* ``"locked_links_as_bus"`` (a study option): each control period the controller gives every
  link whose joints from the ring outwards are all locked the bus's inverse weights, and every
  other link its compiled ones. Checked here: the weights follow the locks through a capture,
  and rock contacts on links held rigid regularise as on the held scene.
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
    "sim.contact_model": "locked_links_as_bus",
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


def _rock_rows(m, dd, rock):
    """efc_R of each rock contact's normal row, by the other geom's name."""
    out = {}
    for i in range(dd.ncon):
        c = dd.contact[i]
        if rock in (c.geom1, c.geom2) and c.efc_address >= 0:
            other = c.geom1 if c.geom2 == rock else c.geom2
            out[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other)] = dd.efc_R[c.efc_address]
    return out


@pytest.mark.parametrize("model", ["rigid_pad", "compiled"])
def test_rigid_pad_rock_contacts_regularise_as_on_the_fused_arm(model):
    """The default's rock contacts, on driven and on locked links alike, regularise as on the
    scene with the arms fused with the bus; MuJoCo's compiled weights make them softer."""
    gm = build_model(scenario_with(**{**CASE, "sim.contact_model": model}))
    assert gm.model.npair == (gm.link_geoms.size if model == "rigid_pad" else 0)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    ratios = {"driven": [], "locked": []}
    while ctl.state not in (State.CHECK, State.FAILED) and len(ratios["driven"]) < 40:
        ctl.step()
        full = _rock_rows(gm.model, d, gm.rock_geom)
        if not full:
            continue
        hm = build_held_model(gm, ctl.q)
        hd = held_data(hm, gm, d)
        rock_h = mujoco.mj_name2id(hm.model, mujoco.mjtObj.mjOBJ_GEOM, "g_rock")
        held = _rock_rows(hm.model, hd, rock_h)
        for name, r in full.items():
            if name in held and name.startswith("g_a"):
                i, k = (int(x) for x in name[3:].split("l"))
                kind = "locked" if ctl.mode[i * gm.shape[1] + k] == HOLD else "driven"
                ratios[kind].append(r / held[name])
    assert ratios["driven"] and ratios["locked"], ratios
    every = np.concatenate([ratios["driven"], ratios["locked"]])
    if model == "rigid_pad":
        np.testing.assert_allclose(every, 1.0, rtol=0.05)
    else:
        assert np.median(every) > 1.5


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

    full = _rock_rows(gm.model, d, gm.rock_geom)
    held = _rock_rows(hm.model, hd, rock_h)
    names = {
        f"g_a{i}l{k}": i * gm.shape[1] + k for i in range(gm.shape[0]) for k in range(gm.shape[1])
    }
    on_rigid = [n for n in full if n in names and rigid[names[n]] and n in held]
    assert on_rigid, "no rock contact on a locked link"
    for n in on_rigid:
        assert full[n] == pytest.approx(held[n], rel=0.05), n

"""The compiled stretches of control periods equal the Python period loop (issue 14, item 5).

``CaptureController.advance`` runs the deployment and the hold in compiled stretches that call
MuJoCo's C ``mj_step`` through its address and read the step's contacts and constraint rows
through the ``mjData`` layout (:mod:`ejecta.grappler.mjcall`). Here, on seeded captures of all
three strategies (the naive one falls back to the Python period), every logged quantity, the
state machine's path, the period count and the final MuJoCo state equal those of
``CaptureController.step`` repeated, bit for bit; the layout is checked against the bindings'
own views, scratch arrays that are too small grow, and MuJoCo's own step timer counts the steps
the compiled code takes.
"""

import math

import mujoco
import numpy as np
import pytest

from ejecta.grappler import (
    CaptureController,
    State,
    build_model,
    initial_data,
    mjcall,
    scenario_with,
)
from ejecta.grappler.capture import run_capture

CHECK = {"rock_size": 0.012, "offset": 0.003, "spin": 3.5, "rel_speed": 0.005, "seed": 0}
CASES = [
    ({**CHECK}, {}),
    ({**CHECK, "seed": 3}, {"controller.strategy": "sequential"}),
    ({**CHECK, "seed": 1}, {"controller.strategy": "naive"}),
    (  # a 3 cm rock on the m member, spin axis tilted: more contacts, longer deployment
        {"rock_size": 0.03, "offset": 0.004, "spin": 1.0, "rel_speed": 0.005, "seed": 5},
        {"rock.spin_tilt": 0.3},
    ),
]


def _run(
    kw: dict, overrides: dict, compiled: bool, scratch=None, snap_rows: int | None = None
) -> CaptureController:
    sc = scenario_with(design="auto", **kw, **overrides)
    gm = build_model(sc)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    if scratch is not None:
        ctl._scratch = scratch
    if snap_rows is not None:  # snapshot rows that fill up during the capture
        ctl.log.snap_qpos = np.zeros((snap_rows, gm.model.nq))
        ctl.log.snap_t = np.zeros(snap_rows)
    while ctl.state not in (State.CHECK, State.FAILED):
        if compiled:
            ctl.advance(math.inf)
        else:
            ctl.step()
    return ctl


def _assert_same(a: CaptureController, b: CaptureController) -> None:
    la, lb = a.log.arrays(), b.log.arrays()
    assert la.keys() == lb.keys()
    for key in la:
        np.testing.assert_array_equal(la[key], lb[key], err_msg=key)
    assert a.state == b.state and a._tick == b._tick
    assert a.t_hold == b.t_hold or (math.isnan(a.t_hold) and math.isnan(b.t_hold))
    np.testing.assert_array_equal(a.d.qpos, b.d.qpos)
    np.testing.assert_array_equal(a.d.qvel, b.d.qvel)
    np.testing.assert_array_equal(a.drv.tau, b.drv.tau)
    assert a.work_pos == b.work_pos


@pytest.mark.parametrize(("kw", "overrides"), CASES, ids=["ripple", "sequential", "naive", "3cm"])
def test_compiled_stretches_equal_the_python_loop(kw, overrides):
    a = _run(kw, overrides, compiled=True)
    b = _run(kw, overrides, compiled=False)
    assert a.state == State.CHECK  # the whole capture, hold included
    _assert_same(a, b)


def test_too_small_scratch_grows_and_changes_nothing():
    a = _run(CHECK, {}, compiled=True, scratch=mjcall.scratch(n_con=1, n_efc=1))
    b = _run(CHECK, {}, compiled=False)
    _assert_same(a, b)


def test_full_snapshot_rows_grow_and_change_nothing():
    a = _run(CHECK, {}, compiled=True, snap_rows=2)
    b = _run(CHECK, {}, compiled=False)
    assert a.log.snap_t.shape[0] > 2 and a.log.qpos.shape[0] > 20
    np.testing.assert_array_equal(a.log.qpos_t, np.sort(a.log.qpos_t))
    _assert_same(a, b)


def test_layout_matches_the_bindings_on_a_capture_scene():
    lay = mjcall.process_layout()
    assert lay is not None, "MuJoCo's declarations disagree with its library"
    sc = scenario_with(design="auto", **CHECK)
    gm = build_model(sc)
    d = initial_data(gm)
    ctl = CaptureController(gm, d)
    while d.ncon < 3:
        ctl.step()
    assert mjcall.layout(d) == lay  # the offsets are checked against d's own views
    assert mjcall.step_counts(lay, d._address) == (d.ncon, d.nefc)
    assert mjcall.data_time(lay, d._address) == d.time
    scr = mjcall.scratch()
    mjcall.read_step(lay, d._address, *scr)
    np.testing.assert_array_equal(scr.efc_type[: d.nefc], d.efc_type)
    np.testing.assert_array_equal(scr.efc_id[: d.nefc], d.efc_id)
    np.testing.assert_array_equal(scr.efc_force[: d.nefc], d.efc_force)
    np.testing.assert_array_equal(scr.con_geom[: d.ncon], d.contact.geom)
    np.testing.assert_array_equal(scr.con_efc[: d.ncon], d.contact.efc_address)


def test_layout_check_needs_contacts():
    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='0.1'/></body></worldbody></mujoco>"
    )
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    with pytest.raises(ValueError, match="contacts"):
        mjcall.layout(d)


def test_mujoco_timer_counts_the_compiled_steps():
    ctl = _run(CHECK, {}, compiled=True)
    steps = ctl.d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].number
    assert steps == ctl._tick * ctl.n_sub  # every period's substeps, compiled or not
    r = run_capture(**CHECK)
    assert 0.0 < r["mujoco_time_s"] < r["wall_time_s"]

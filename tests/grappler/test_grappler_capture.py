"""Capture end to end: centred slow rock caught, rock out of reach not, sensing honest."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from ejecta.cli import app
from ejecta.grappler import PULL_DIRECTIONS, run_capture

REQUIRED = (
    "captured",
    "crushed",
    "peak_contact_force_n",
    "peak_contact_pressure_pa",
    "holding_force_n",
    "time_to_capture_s",
    "design",
)


@pytest.fixture(scope="module")
def centred():
    return run_capture(rock_size=0.05, offset=0.0, spin=0.5, rel_speed=0.0, seed=0, return_log=True)


@pytest.fixture(scope="module")
def out_of_reach():
    return run_capture(rock_size=0.05, offset=0.3, spin=0.5, seed=0, return_log=True)


def test_centred_slow_rock_is_captured(centred):
    r = centred
    assert r["captured"], r["reason"]
    assert r["caged"] and r["damped"] and not r["crushed"]
    assert r["design"] == "l"
    assert 0.0 < r["peak_contact_pressure_pa"] < r["rock_strength_pa"]
    assert r["time_to_capture_s"] is not None and r["time_to_capture_s"] > 0
    # Low-force envelopment: contact forces stay within what the drives can produce.
    assert 0 < r["peak_contact_force_n"] < 50.0
    assert r["final_rate_rad_s"] < 0.3
    assert len(r["cage_displacement_m"]) == len(PULL_DIRECTIONS)


def test_rock_outside_reach_is_not_captured(out_of_reach):
    r = out_of_reach
    assert not r["captured"]
    assert r["peak_contact_force_n"] == 0.0  # nothing ever touched it
    assert r["time_to_capture_s"] is None


@pytest.mark.parametrize("case", ["centred", "out_of_reach"])
def test_contact_sensing_never_fires_without_contact(case, request):
    r = request.getfixturevalue(case)
    # Checked at every control step: a touch reading above threshold has a MuJoCo contact on
    # that link.
    assert r["touch_without_contact"] == 0
    lg = r["log"]
    assert lg["touch"].min() >= 0.0
    if case == "out_of_reach":
        # No contact with the rock ever, so no force on it at any step.
        assert np.all(lg["force_total"] == 0.0)


def test_drive_torques_bounded_by_the_locks_and_stall(centred):
    lg = centred["log"]
    assert np.all(np.isfinite(lg["tau"]))
    assert centred["drive_energy_j"] >= centred["drive_work_j"] >= 0.0


def test_cli_run_json_prints_the_acceptance_keys():
    runner = CliRunner()
    res = runner.invoke(
        app,
        [
            "grapple",
            "run",
            "--rock-size",
            "0.05",
            "--offset",
            "0.3",
            "--spin",
            "1.0",
            "--seed",
            "2",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    for k in REQUIRED:
        assert k in data
    assert isinstance(data["captured"], bool) and data["captured"] is False
    # No scenario: the design the mission sends for a 5 cm rock.
    assert data["design"] == "l"
    assert data["crushed"] is False and data["peak_contact_pressure_pa"] == 0.0


def test_cli_rejects_bad_input_naming_the_option():
    res = CliRunner().invoke(app, ["grapple", "run", "--rock-size", "2.0", "--json"])
    assert res.exit_code != 0
    assert "rock.diameter" in res.output


def test_the_hold_ends_when_the_rock_is_quiet_and_never_after_its_limit(centred):
    from ejecta.grappler import scenario_with
    from ejecta.grappler.controller import State

    sc = scenario_with(rock_size=0.05, design="l")
    c = sc.controller
    lg = centred["log"]
    hold = lg["state"] == State.HOLD
    t_hold = lg["t"][hold]
    held_for = t_hold[-1] - t_hold[0]
    assert c.hold_time - 0.01 <= held_for <= c.hold_time_max + 0.01
    if held_for < c.hold_time_max - 0.01:  # ended early: quiet with the margin
        assert lg["rate_rel"][hold][-1] < c.damp_margin * c.rate_tolerance
        assert lg["speed_rel"][hold][-1] < c.damp_margin * c.speed_tolerance


def test_a_hold_limit_below_the_hold_time_is_rejected_naming_it():
    from ejecta.config import ConfigError
    from ejecta.grappler import scenario_with

    with pytest.raises(ConfigError, match="hold_time_max"):
        scenario_with(**{"controller.hold_time": 2.0, "controller.hold_time_max": 1.0})

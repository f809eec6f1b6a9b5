"""Stowage and the front-face constraint (issue 14): every shipped member's folded pose measured
on its MuJoCo model, designs that cannot stow reported naming the parameter, hand-computed
geometry, and the design search's constraints built on it."""

import itertools
import math

import numpy as np
import pytest

from ejecta.grappler.capture import scenario_with
from ejecta.grappler.designs import FAMILY, get_design
from ejecta.grappler.search import (
    FACE_HALF_M,
    UNMEASURED,
    constraint_values,
    constraint_violations,
)
from ejecta.grappler.stowage import (
    BUS_MASS_KG,
    DEPLOY_LIMIT_S,
    GRID_STEP_RAD,
    HEIGHT_ALLOWANCE_M,
    MASS_LIMIT_KG,
    TERMINAL_PHASE_S,
    _planar_clear,
    _plane,
    measure_pose,
    stowage_report,
    stowed_pose,
)

#: Measured figures of the shipped members (the table of ejecta.grappler.designs):
#: footprint radius [m], stowed height [m], deploy time [s], mass [kg].
EXPECTED = {
    "xs": (0.0183, 0.0016, 0.0, 0.0110),
    "s": (0.0362, 0.0021, 0.0, 0.0123),
    "m": (0.0498, 0.0135, 0.378, 0.0217),
    "l": (0.0495, 0.0318, 3.388, 0.1195),
    "xl": (0.0497, 0.0596, 4.517, 0.2800),
}


@pytest.fixture(scope="module")
def reports():
    return {d.name: d.stowage() for d in FAMILY}


@pytest.mark.parametrize("name", [d.name for d in FAMILY])
def test_every_shipped_member_stows_collision_free_inside_the_face(reports, name):
    rep = reports[name]
    foot, height, deploy, mass = EXPECTED[name]
    assert rep.footprint_radius_m == pytest.approx(foot, abs=1e-4)
    assert rep.height_m == pytest.approx(height, abs=1e-4)
    assert rep.deploy_time_s == pytest.approx(deploy, abs=2e-3)
    assert rep.mass_kg == pytest.approx(mass, abs=1e-4)
    # MuJoCo: no contact between links or with the bus in the stowed pose, nor on the way open.
    assert rep.interpenetration_m == 0.0 and rep.min_clearance_m > 0.0
    assert rep.deploy_min_clearance_m > 0.0 and rep.deploy_schedule != "none"
    assert rep.collision_free and rep.search_exhaustive
    assert rep.face_half_m == FACE_HALF_M == 0.05
    assert rep.fits_face and rep.footprint_radius_m <= FACE_HALF_M
    assert rep.fits_height and rep.height_m <= HEIGHT_ALLOWANCE_M
    assert rep.fits_deploy and rep.deploy_time_s <= DEPLOY_LIMIT_S
    # Stowage never changes a member's capture parameters: the joint angles stay in the travel.
    sc = scenario_with(**get_design(name).overrides())
    assert all(sc.arms.q_min <= q <= sc.arms.q_max for q in rep.q_stowed_rad)


def test_mass_limit_holds_for_xs_to_l_and_xl_is_reported_with_its_remedy(reports):
    for name in ("xs", "s", "m", "l"):
        assert reports[name].fits_mass and reports[name].fits, reports[name].reasons
    xl = reports["xl"]
    assert not xl.fits_mass and not xl.fits
    assert xl.mass_kg > MASS_LIMIT_KG == pytest.approx(0.25)
    (reason,) = xl.reasons
    assert "mass 0.2800 kg > 0.250 kg" in reason and "1.120 kg" in reason
    # The stated rule: the limit is a quarter of the bus it flies on.
    assert xl.min_bus_mass_kg == pytest.approx(1.12)
    assert get_design("xl").stowage(bus_mass_kg=1.12).fits_mass
    assert not get_design("xl").stowage(bus_mass_kg=1.1).fits_mass


def test_stated_limits_match_the_mission_room():
    from ejecta.mission.config import TerminalConfig
    from ejecta.mission.design import BUS_MASS_KG as MISSION_BUS

    assert BUS_MASS_KG == MISSION_BUS
    assert TerminalConfig.model_fields["handover_s"].default == TERMINAL_PHASE_S
    assert DEPLOY_LIMIT_S == pytest.approx(TERMINAL_PHASE_S / 30.0)


def test_open_pose_is_the_old_flat_stow_and_the_naive_closed_claw_interpenetrates():
    sc = scenario_with(**get_design("xl").overrides())
    a = sc.arms
    flat = measure_pose(sc, [0.0] * a.n_links)
    # Hand-computed: arms lying flat and radially outward, capsule axes 1 mm + w/2 above the face.
    assert flat["footprint_radius_m"] == pytest.approx(0.04 + 6 * 0.025 + 0.003, abs=1e-9)
    assert flat["height_m"] == pytest.approx(0.006 + 0.001, abs=1e-9)
    assert flat["interpenetration_m"] == 0.0
    # Every joint at its closing travel: the 6-link chain wraps more than a turn onto itself.
    claw = measure_pose(sc, [a.q_max] * a.n_links)
    assert claw["interpenetration_m"] > 1e-3 and claw["min_clearance_m"] < 0.0


TWO_LINK = {
    "arms.n_links": 2,
    "arms.q_max": 1.6,
    "arms.link_length": 0.025,
    "arms.base_radius": 0.02,
    "arms.link_width": 0.004,
}


def test_two_link_arm_matches_hand_computed_forward_kinematics():
    sc = scenario_with(**TWO_LINK)
    q0, q1 = 1.2, 0.3
    r, z0, length = 0.002, 0.003, 0.025
    # Joint points in the arm's radial plane: (0.02, z0), then +L (cos, sin) of q0 and of q0 + q1
    rho = [0.02, 0.02 + length * math.cos(q0)]
    z = [z0, z0 + length * math.sin(q0)]
    rho.append(rho[-1] + length * math.cos(q0 + q1))
    z.append(z[-1] + length * math.sin(q0 + q1))
    got = measure_pose(sc, [q0, q1])
    assert got["footprint_radius_m"] == pytest.approx(max(rho) + r, abs=1e-9)
    assert got["height_m"] == pytest.approx(max(z) + r, abs=1e-9)
    assert got["interpenetration_m"] == 0.0


def test_two_link_stowed_pose_is_the_grid_optimum():
    sc = scenario_with(**TWO_LINK)
    pose = stowed_pose(sc)
    pl = _plane(sc)
    grid = np.arange(pl.q_max, pl.q_min - 1e-9, -GRID_STEP_RAD)
    best = math.inf
    for q in itertools.product(grid, repeat=2):
        if not _planar_clear(pl, q):
            continue
        z = [pl.z_min, pl.z_min + pl.length * math.sin(q[0])]
        z.append(z[-1] + pl.length * math.sin(q[0] + q[1]))
        rho = [pl.base_r, pl.base_r + pl.length * math.cos(q[0])]
        rho.append(rho[-1] + pl.length * math.cos(q[0] + q[1]))
        if max(rho) + pl.radius <= pl.face_half:
            best = min(best, max(z) + pl.radius)
    assert pose.within_face and pose.exhaustive
    assert pose.height_m == pytest.approx(best, abs=1e-12)
    # Flat (0, 0) would reach 0.02 + 0.05 + 0.002 = 0.072 m: the arm must fold.
    assert pose.q != (0.0, 0.0)
    rep = stowage_report(TWO_LINK)
    assert rep.footprint_radius_m == pytest.approx(pose.footprint_radius_m, abs=1e-9)
    assert rep.height_m == pytest.approx(pose.height_m, abs=1e-9)
    # The planar clearance rule is conservative: MuJoCo finds at least its link clearance.
    assert rep.min_clearance_m >= min(pl.clearance, 0.001) - 1e-9


@pytest.mark.parametrize(
    "overrides,key",
    [
        ({"arms.base_radius": 0.049, "arms.link_width": 0.004}, "arms.base_radius"),
        ({"arms.n_links": 12, "arms.link_length": 0.05}, "arms.link_length"),
    ],
)
def test_a_design_that_cannot_stow_is_reported_naming_the_parameter(overrides, key):
    rep = stowage_report(overrides)
    assert not rep.fits_face and not rep.fits
    assert rep.footprint_radius_m > FACE_HALF_M
    assert any(key in r and "footprint" in r for r in rep.reasons), rep.reasons


def test_bad_input_names_the_argument():
    with pytest.raises(TypeError, match="design"):
        stowage_report(42)
    with pytest.raises(ValueError, match="bus_mass_kg"):
        stowage_report(get_design("s"), bus_mass_kg=-1.0)
    with pytest.raises(TypeError, match="scenario"):
        stowed_pose({"arms.n_links": 4})
    with pytest.raises(ValueError, match="q must hold arms.n_links"):
        measure_pose(scenario_with(), [0.0, 0.0])
    with pytest.raises(ValueError, match="arms.link_width"):
        stowage_report({"arms.link_width": 0.02})


def test_search_constraints_use_the_folded_stowage():
    # The m member at scale 0.375 broke the old flat rule (0.015 + 6 x 0.009375 = 0.071 m) and
    # now fits: the search's constraint set is the stowage report.
    p = {"scale": 0.375, "n_arms": 6, "n_links": 6, "speed_factor": 1.0, "torque_factor": 1.0}
    vals = constraint_values(p)
    rep = get_design("m").stowage()
    assert vals["stowed_radius_m"] == pytest.approx(rep.footprint_radius_m)
    assert vals["stowed_height_m"] == pytest.approx(rep.height_m)
    assert vals["deploy_time_s"] == pytest.approx(rep.deploy_time_s)
    assert vals["invalid"] == 0.0
    assert all(g <= 0.0 for g in constraint_violations(vals))
    # The builder rejects a 2-link arm that cannot reach the axis: invalid, violated, finite.
    bad = constraint_values({**p, "n_links": 2})
    g = constraint_violations(bad)
    assert bad["invalid"] == 1.0 and g[1] == UNMEASURED and g[-1] > 0.0
    assert all(math.isfinite(v) for v in g)

"""Cited / closed-form reference cases for thruster-set analysis.

* The classic 12-thruster pure-couple layout: its wrench columns are [s_c e_c; s_b s_c e_a] with
  a = c + 1 (mod 3), so the attainable set is the product of three planar squares
  {alpha (1, 1) + beta (1, -1) : |alpha|, |beta| <= 1}; each square has inradius sqrt(2) and every
  pure axis command reaches 2 (two thrusters act on each axis). Removing any thruster leaves a
  square with the origin on its boundary: radius 0, not single-failure tolerant
  (REFERENCES.md section 5).
* Counting (Marcus 1984): 7 thrusters minimum for 6-DOF, 9 for single-failure tolerance, 8 never.
"""

import numpy as np
import pytest

from ejecta.thrusters import (
    ThrusterSet,
    axis_authority,
    check,
    command_ball_radii,
    counting_explanation,
    load_default_layout,
    load_layout,
    min_fuel,
    pure_couple_12,
)
from ejecta.thrusters.analysis import is_positive_spanning_lp


def test_pure_couple_controllable_not_fault_tolerant():
    rep = check(pure_couple_12())
    assert rep["controllable"] is True
    assert rep["fault_tolerant"] is False
    assert rep["nominal_radius"] == pytest.approx(np.sqrt(2.0), rel=1e-12)
    assert rep["worst_failure_radius"] == pytest.approx(0.0, abs=1e-12)
    assert rep["tests_agree"]
    # Every single failure loses some direction (radius 0), not only the worst one.
    assert all(f["radius"] < 1e-12 and not f["controllable"] for f in rep["failures"])


def test_pure_couple_axis_authority_and_fuel():
    A = pure_couple_12().normalized_columns()
    np.testing.assert_allclose(axis_authority(A), 2.0, rtol=1e-9)
    # A pure force along an axis costs exactly its magnitude (two co-directed thrusters).
    np.testing.assert_allclose(min_fuel(A), 1.0, rtol=1e-9)


def test_pure_couple_shipped_file_matches_builder():
    a = load_layout("pure_couple_12").normalized_columns()
    b = pure_couple_12().normalized_columns()
    np.testing.assert_allclose(a, b, atol=1e-12)


def test_default_layout_is_nine_thruster_fault_tolerant():
    lay = load_default_layout()
    assert lay.n == 9
    rep = check(lay)
    assert rep["controllable"] and rep["fault_tolerant"] and rep["tests_agree"]
    assert rep["worst_failure_radius"] > 0.109  # the issue's earlier best for N = 9
    assert rep["plume_ok"]


def test_minimal_seven_controllable_never_fault_tolerant():
    lay = load_layout("minimal7")
    rep = check(lay)
    assert lay.n == 7
    assert rep["controllable"] and not rep["fault_tolerant"]
    assert "N >= 9" in rep["explanation"]


@pytest.mark.parametrize("name,target", [("ft10_best", 0.292), ("ft12_best", 0.900)])
def test_shipped_designs_beat_issue_targets(name, target):
    rep = check(load_layout(name), lp_details=False)
    assert rep["fault_tolerant"]
    assert rep["worst_failure_radius"] > target


def test_six_thrusters_cannot_span():
    rng = np.random.default_rng(3)
    for _ in range(20):
        A = rng.normal(size=(6, 6))
        assert not is_positive_spanning_lp(A)
        assert command_ball_radii(A)[0] == 0.0


def test_eight_never_fault_tolerant_marcus():
    """Marcus 1984: no 8 vectors in R^6 are positively 2-spanning (arbitrary vectors, not only
    thruster lines), so every 8-thruster set has a failure with zero radius."""
    rng = np.random.default_rng(8)
    for _ in range(200):
        A = rng.normal(size=(6, 8))
        _, r_fail = command_ball_radii(A)
        assert r_fail.min() < 1e-12


def test_counting_explanation_states_the_bounds():
    assert "cannot be controllable" in counting_explanation(6)
    assert "never single-failure tolerant" in counting_explanation(8)
    assert "possible" in counting_explanation(9)


def test_layout_validation_errors():
    with pytest.raises(ValueError, match="positions"):
        ThrusterSet(np.zeros((3, 2)), np.ones((3, 2)), 1.0, 0.1)
    with pytest.raises(ValueError, match="max_thrust"):
        ThrusterSet(np.ones((2, 3)), np.ones((2, 3)), -1.0, 0.1)
    with pytest.raises(ValueError, match="bus_radius"):
        ThrusterSet(np.ones((2, 3)), np.ones((2, 3)), 1.0, 0.0)
    with pytest.raises(ValueError, match="directions must be non-zero"):
        ThrusterSet(np.ones((2, 3)), np.zeros((2, 3)), 1.0, 0.1)
    with pytest.raises(KeyError, match="shipped layouts"):
        load_layout("no_such_layout")


def test_json_roundtrip(tmp_path):
    lay = load_default_layout()
    p = lay.to_json(tmp_path / "x.json")
    back = ThrusterSet.from_json(p)
    np.testing.assert_allclose(back.positions, lay.positions)
    np.testing.assert_allclose(back.directions, lay.directions)
    np.testing.assert_allclose(back.max_thrust, lay.max_thrust)
    assert back.bus_radius == lay.bus_radius


def test_plume_constraint_detects_inward_exhaust():
    # Exhaust straight into the sphere (force pointing outward) violates the plume constraint.
    p = np.array([[0.1, 0.0, 0.0], [0.0, 0.1, 0.0]])
    u = np.array([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])
    lay = ThrusterSet(p, u, 1.0, 0.1)
    assert lay.plume_ok().tolist() == [False, True]


def test_toml_roundtrip(tmp_path):
    lay = load_layout("ft10_best")
    back = load_layout(str(lay.to_toml(tmp_path / "x.toml")))
    np.testing.assert_allclose(back.normalized_columns(), lay.normalized_columns(), atol=1e-12)

"""Design search: short runs only (the long searches live in benchmarks/bench_thrusters.py)."""

import numpy as np
import pytest

from ejecta.thrusters import check, design_layout
from ejecta.thrusters.design import _LayoutProblem, decode, fitness


def test_decode_respects_plume_constraint_and_sphere():
    rng = np.random.default_rng(0)
    prob = _LayoutProblem(9, 0.1, 10.0, "worst_failure")
    x = prob.xl + rng.random((50, prob.n_var)) * (prob.xu - prob.xl)
    pos, u = decode(x, 9, 0.1, 10.0)
    np.testing.assert_allclose(np.linalg.norm(pos, axis=-1), 0.1)
    np.testing.assert_allclose(np.linalg.norm(u, axis=-1), 1.0)
    # Exhaust (-u) leaves the sphere at least 10 deg above the tangent plane.
    clearance = np.degrees(np.arcsin(np.einsum("pij,pij->pi", -u, pos / 0.1)))
    assert clearance.min() >= 10.0 - 1e-9


def test_fitness_graded_and_exact():
    rng = np.random.default_rng(1)
    prob = _LayoutProblem(9, 0.1, 0.0, "worst_failure")
    x = prob.xl + rng.random((200, prob.n_var)) * (prob.xu - prob.xl)
    f, r = fitness(x, 9, 0.1)
    assert np.all((f > 0) == (r > 0))
    assert np.all(f[r > 0] == r[r > 0])
    assert np.all(f[r == 0] <= 0)


def test_short_search_is_reproducible_and_reported_exactly():
    kw = {
        "restarts": 1,
        "candidates": 1,
        "pop_size": 40,
        "max_gen": 60,
        "extra_gen": 2,
        "slp_iter": 15,
    }
    a = design_layout(9, seed=3, **kw)
    b = design_layout(9, seed=3, **kw)
    np.testing.assert_allclose(a.layout.positions, b.layout.positions)
    rep = check(a.layout, lp_details=False)
    assert rep["worst_failure_radius"] == pytest.approx(a.radius, abs=1e-10)
    assert rep["fault_tolerant"] == a.feasible
    assert rep["plume_ok"]


def test_slp_improves_a_feasible_layout():
    res = design_layout(
        10, seed=1, restarts=1, candidates=1, pop_size=40, max_gen=80, extra_gen=1, slp_iter=0
    )
    # The search is seeded (no wall-clock cap), so this is deterministic: at seed 1 the short GA
    # finds a feasible layout (radius 0.058). If a change makes it infeasible, that is a
    # regression of the GA, reported here rather than skipped.
    assert res.feasible and res.radius > 0.0
    # Same seed, same GA individual, then polished: SLP only accepts improving steps, and 20 of
    # them raise the radius (measured: 0.058 -> 0.386), recomputed independently by check().
    res2 = design_layout(
        10, seed=1, restarts=1, candidates=1, pop_size=40, max_gen=80, extra_gen=1, slp_iter=20
    )
    assert res2.radius > 2.0 * res.radius
    assert check(res2.layout, lp_details=False)["worst_failure_radius"] == pytest.approx(
        res2.radius, abs=1e-10
    )


def test_bad_arguments():
    with pytest.raises(ValueError, match="n must be >= 7"):
        design_layout(6)
    with pytest.raises(ValueError, match="objective"):
        design_layout(9, objective="max")


@pytest.mark.slow
@pytest.mark.parametrize(
    "n,target,cap", [(9, 0.109, 110.0), (10, 0.292, 120.0), (12, 0.900, 150.0)]
)
def test_unseeded_search_beats_issue_targets(n, target, cap):
    """The issue's targets: worst single-failure radius above 0.109 / 0.292 / 0.900 from unseeded
    random starts within a ~2 minute wall-clock cap (2 cores)."""
    res = design_layout(n, seed=11, restarts=20, slp_iter=600, time_s=cap)
    assert res.feasible and res.first_feasible_s is not None
    assert res.radius > target
    assert check(res.layout, lp_details=False)["fault_tolerant"]


def test_cubesat_box_design_respects_faces_and_plume():
    box = (0.1, 0.1, 0.2)
    res = design_layout(
        9,
        seed=2,
        restarts=1,
        candidates=1,
        pop_size=40,
        max_gen=60,
        extra_gen=2,
        slp_iter=10,
        box_size=box,
        radius=0.1,
    )
    lay = res.layout
    assert lay.bus == "box"
    half = 0.5 * np.array(box)
    # Every thruster sits on a face of the box ...
    np.testing.assert_allclose(np.max(np.abs(lay.positions) / half, axis=1), 1.0, atol=1e-12)
    # ... and its exhaust clears that face.
    assert np.all(lay.plume_ok())
    rep = check(lay, lp_details=False)
    assert rep["worst_failure_radius"] == pytest.approx(res.radius, abs=1e-10)

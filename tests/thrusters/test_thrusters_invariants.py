"""Invariants on seeded random layouts: the three controllability tests and the exact radius."""

import numpy as np
import pytest

from ejecta.core.thrusters import radius_stats, subsets
from ejecta.thrusters import ThrusterSet, command_ball_radii, positive_null_vector
from ejecta.thrusters.analysis import (
    SPAN_TOL,
    ball_radius_sampled,
    matrix_rank,
    twelve_direction_test,
)


def _reference_radius(A):
    """Independent numpy implementation: SVD normal of every 5-subset, min support."""
    best, best_n = np.inf, None
    for s in subsets(A.shape[1], 5):
        M = A[:, s]
        u, sv, _ = np.linalg.svd(M, full_matrices=True)
        if sv[-1] < 1e-10 * sv[0]:
            continue
        n = u[:, -1]
        for sgn in (1.0, -1.0):
            h = np.maximum(sgn * n @ A, 0.0).sum()
            if h < best:
                best, best_n = h, sgn * n
    return (0.0 if best == np.inf else best), best_n


def _ray_length(A, d):
    """Largest lam with lam d attainable (LP), an independent check of the ball radius."""
    from scipy.optimize import linprog

    n = A.shape[1]
    c = np.zeros(n + 1)
    c[-1] = -1
    res = linprog(
        c,
        A_eq=np.hstack([A, -d[:, None]]),
        b_eq=np.zeros(6),
        bounds=[(0, 1)] * n + [(0, None)],
        method="highs",
    )
    return res.x[-1]


def _random_layout(rng, n, tangentish=True):
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    d = rng.normal(size=(n, 3))
    if tangentish:
        d -= (np.einsum("ij,ij->i", d, p) + 0.3 * rng.random(n))[:, None] * p
    return ThrusterSet(0.1 * p, d, 1.0, 0.1)


@pytest.mark.parametrize("seed", range(12))
def test_three_tests_agree_on_random_layouts(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(7, 13))
    # Alternate thruster-line layouts and arbitrary column sets (more often spanning).
    A = _random_layout(rng, n).normalized_columns() if seed % 2 else rng.normal(size=(6, n))
    t, x = positive_null_vector(A)
    lp = matrix_rank(A) == 6 and t > SPAN_TOL
    twelve = twelve_direction_test(A)
    r, _ = command_ball_radii(A)
    assert lp == twelve == (r > SPAN_TOL)
    if lp:
        assert np.all(x > 0) and np.allclose(A @ x, 0.0, atol=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_exact_radius_matches_reference_and_lp(seed):
    rng = np.random.default_rng(100 + seed)
    # Force positive spanning: add the negatives of a few random columns.
    B = rng.normal(size=(6, 5))
    A = np.hstack([B, -B.sum(axis=1, keepdims=True), rng.normal(size=(6, 4))])
    r, _ = command_ball_radii(A)
    r_ref, n_star = _reference_radius(A)
    assert r == pytest.approx(r_ref, rel=1e-9, abs=1e-12)
    assert r > 0
    # The ball touches the boundary along the minimising facet normal ...
    assert _ray_length(A, n_star) == pytest.approx(r, rel=1e-7)
    # ... and no direction reaches less far than r.
    for d in rng.normal(size=(20, 6)):
        assert _ray_length(A, d / np.linalg.norm(d)) >= r * (1 - 1e-9)
    assert ball_radius_sampled(A, 5000, seed) >= r * (1 - 1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_failure_radii_equal_reduced_set_radius(seed):
    rng = np.random.default_rng(200 + seed)
    A = rng.normal(size=(6, 11))
    r_nom, r_fail = command_ball_radii(A)
    for j in range(A.shape[1]):
        r_j, _ = command_ball_radii(np.delete(A, j, axis=1))
        assert r_fail[j] == pytest.approx(r_j, abs=1e-12)
        assert r_fail[j] <= r_nom + 1e-12


def test_radius_rotation_and_scale_invariance():
    rng = np.random.default_rng(5)
    lay = _random_layout(rng, 12)
    r0, f0 = command_ball_radii(lay.normalized_columns())
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    rot = ThrusterSet(lay.positions @ q.T, lay.directions @ q.T, 1.0, 0.1)
    r1, f1 = command_ball_radii(rot.normalized_columns())
    assert r1 == pytest.approx(r0, rel=1e-10, abs=1e-13)
    np.testing.assert_allclose(f1, f0, rtol=1e-9, atol=1e-13)
    A = lay.normalized_columns()
    assert command_ball_radii(3.0 * A)[0] == pytest.approx(3.0 * r0, rel=1e-10, abs=1e-13)


def test_margins_sign_matches_spanning():
    rng = np.random.default_rng(9)
    for _ in range(30):
        A = rng.normal(size=(6, int(rng.integers(7, 12))))
        r, rf, m1, m2 = radius_stats(A, subsets(A.shape[1], 5))
        assert (m1 > 0) == (r > 0)
        assert (m2 > 0) == (rf.min() > 0)

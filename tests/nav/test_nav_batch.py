"""Batch least-squares IOD: recovers the truth from noise-free data and improves on the prior."""

import numpy as np
import pytest

from ejecta.nav import NavScenario, batch_least_squares, make_truth, simulate_los


@pytest.fixture(scope="module")
def truth():
    return make_truth(NavScenario(duration_h=2.0, frame_interval_s=60.0))


def test_noise_free_data_give_back_the_truth(truth):
    z_p, _ = simulate_los(truth.x_s[:, :3], truth.x_p[:, :3], 0.0, np.random.default_rng(0))
    xt = np.r_[truth.x_s[0], truth.x_p[0]]
    P0 = np.diag(np.r_[[1.0] * 3, [1e-8] * 3, [1.0] * 3, [1e-8] * 3])
    x0 = xt + np.r_[[0.5, -0.3, 0.2], [5e-5] * 3, [-0.4, 0.1, 0.3], [-5e-5] * 3]
    r = batch_least_squares(truth.times, z_p, x0, P0 * 1e6, mu=truth.mu, eps=1e-4)
    assert r.converged
    np.testing.assert_allclose(r.x0[[0, 1, 2, 6, 7, 8]], xt[[0, 1, 2, 6, 7, 8]], atol=5e-3)
    np.testing.assert_allclose(r.x_end, np.r_[truth.x_s[-1], truth.x_p[-1]], atol=1e-2)


def test_noisy_batch_beats_the_prior(truth):
    rng = np.random.default_rng(3)
    xt = np.r_[truth.x_s[0], truth.x_p[0]]
    sig = np.r_[[10.0] * 3, [1e-3] * 3, [10.0] * 3, [1e-3] * 3]
    errs_prior, errs_post = [], []
    for _ in range(5):
        z_p, _ = simulate_los(truth.x_s[:, :3], truth.x_p[:, :3], 1e-4, rng)
        x0 = xt + sig * rng.standard_normal(12)
        r = batch_least_squares(truth.times, z_p, x0, np.diag(sig**2), mu=truth.mu, eps=1e-4)
        e_end = r.x_end - np.r_[truth.x_s[-1], truth.x_p[-1]]
        errs_post.append(np.linalg.norm(e_end[[3, 4, 5, 9, 10, 11]]))
        errs_prior.append(np.linalg.norm((x0 - xt)[[3, 4, 5, 9, 10, 11]]))
        assert np.all(np.linalg.eigvalsh(r.P_end) > 0)
    # velocity is the slow part (several hours, paper section 2.2): 2 h of data already help
    assert np.mean(errs_post) < 0.75 * np.mean(errs_prior)


def test_bad_inputs_raise(truth):
    with pytest.raises(ValueError, match="times"):
        batch_least_squares(
            truth.times[:1], np.zeros((1, 3)), np.zeros(12), np.eye(12), mu=1.0, eps=1e-4
        )
    with pytest.raises(ValueError, match="z_p"):
        batch_least_squares(
            truth.times, np.zeros((3, 3)), np.zeros(12), np.eye(12), mu=1.0, eps=1e-4
        )

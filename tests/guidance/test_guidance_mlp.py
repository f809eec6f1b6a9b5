"""MLP kernels and Levenberg-Marquardt: Jacobians match finite differences, LM converges."""

import numpy as np
import pytest

from ejecta.core import mlp
from ejecta.guidance.config import LMConfig
from ejecta.guidance.train import levenberg_marquardt


@pytest.mark.parametrize("sizes", [(3, 5, 4, 1), (7, 16, 8, 1), (3, 6, 6, 5), (2, 4, 3)])
def test_jacobian_matches_finite_differences(sizes):
    rng = np.random.default_rng(sum(sizes))
    p = mlp.init_params(sizes, rng) + 0.1 * rng.normal(size=mlp.n_params(sizes))
    x = rng.normal(size=(9, sizes[0]))
    y, jac = mlp.forward_jacobian(p, sizes, x)
    np.testing.assert_allclose(y, mlp.forward(p, sizes, x), atol=1e-14)
    num = np.empty_like(jac)
    h = 1e-6
    for k in range(p.size):
        dp = np.zeros_like(p)
        dp[k] = h
        num[:, :, k] = (mlp.forward(p + dp, sizes, x) - mlp.forward(p - dp, sizes, x)) / (2 * h)
    np.testing.assert_allclose(jac, num, atol=1e-8)


def test_numba_forward_matches_numpy_and_counts():
    rng = np.random.default_rng(1)
    sizes = (3, 16, 8, 1)
    p = mlp.init_params(sizes, rng)
    x = rng.normal(size=(50, 3))
    np.testing.assert_allclose(
        mlp.forward_batch(p, np.array(sizes), x), mlp.forward(p, sizes, x), atol=1e-12
    )
    assert mlp.n_params(sizes) == 3 * 16 + 16 + 16 * 8 + 8 + 8 + 1
    assert mlp.n_params((7, 16, 8, 1)) * 7 == 1911  # the paper's seven networks
    flops, tanh = mlp.flops_per_sample(sizes)
    assert tanh == 24 and flops == 2 * (48 + 128 + 8) + 16 + 8 + 1


def test_lm_fits_a_smooth_function_and_records_mu():
    rng = np.random.default_rng(3)
    x = rng.uniform(-1, 1, size=(400, 2))
    y = (np.sin(2 * x[:, 0]) * np.cos(x[:, 1]))[:, None]
    sizes = (2, 8, 1)
    p0 = mlp.init_params(sizes, rng)
    p, h = levenberg_marquardt(p0, sizes, x, y, LMConfig(epochs=60))
    assert len(h.mu) == len(h.rms_train) > 5
    assert np.all(np.diff(h.rms_train) <= 1e-15)  # LM only accepts descending steps
    assert h.rms_train[-1] < 0.02 * np.std(y)
    # validation-based selection returns the best-validation weights
    xv = rng.uniform(-1, 1, size=(100, 2))
    yv = (np.sin(2 * xv[:, 0]) * np.cos(xv[:, 1]))[:, None]
    p2, h2 = levenberg_marquardt(p0, sizes, x, y, LMConfig(epochs=30, patience=5), xv, yv)
    e = np.sqrt(np.mean((mlp.forward(p2, sizes, xv) - yv) ** 2))
    assert e == pytest.approx(min(h2.rms_val), rel=1e-9)

"""Distributions of the launch model: draws recover their exact moments within sampling error."""

import math

import numpy as np
import pytest

from ejecta.config import ConfigError, validate_config
from ejecta.environment.config import LaunchModel
from ejecta.environment.distributions import (
    Bands,
    Exponential,
    Fixed,
    LogNormal,
    PowerLaw,
    Uniform,
    sample,
)

N = 200_000

DISTS = [
    Fixed(value=0.3),
    Uniform(low=0.05, high=0.25),
    PowerLaw(low=0.06, high=3.3, index=3.709),
    PowerLaw(low=1.0, high=10.0, index=1.0),
    PowerLaw(low=1.0, high=10.0, index=2.0),
    LogNormal(median=0.0074, sigma=0.8, low=0.0022, high=0.061),
    Exponential(low=0.06, mean=0.095, high=3.3),
    Bands(edges=[(-75.0, -30.0), (30.0, 75.0)], area_weighted=True),
    Bands(edges=[(0.0, 1.0), (2.0, 4.0)], weights=[0.25, 0.75]),
]


@pytest.mark.parametrize("dist", DISTS, ids=lambda d: d.kind)
def test_mean_and_support_recovered(dist):
    x = sample(dist, np.random.default_rng(1), N)
    lo, hi = dist.bounds()
    assert x.min() >= lo - 1e-12 and x.max() <= hi + 1e-12
    sem = x.std() / math.sqrt(N)
    assert abs(x.mean() - dist.mean()) <= 5 * sem + 1e-12


def test_paper_speed_law_has_the_papers_mean():
    # concept paper: mean launch speed 9.5 cm/s, range 6-330 cm/s
    assert PowerLaw(low=0.06, high=3.3, index=3.709).mean() == pytest.approx(0.095, rel=1e-3)


def test_power_law_slope_recovered():
    d = PowerLaw(low=1.0, high=100.0, index=2.5)
    x = sample(d, np.random.default_rng(2), N)
    # maximum-likelihood slope of a truncated power law, solved by bisection
    s = np.log(x).mean()

    def score(q):
        k = 1 - q
        a, b = 1.0, 100.0
        dlogz = (b**k * math.log(b) - a**k * math.log(a)) / (b**k - a**k) - 1 / k
        return dlogz - s

    lo, hi = 1.1, 5.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if score(lo) * score(mid) <= 0:
            hi = mid
        else:
            lo = mid
    assert 0.5 * (lo + hi) == pytest.approx(2.5, abs=0.03)


def test_literature_size_median():
    # Chesley et al. 2020: diameters 0.22-6.1 cm, median 0.74 cm
    x = sample(PowerLaw(low=0.0022, high=0.061, index=1.342), np.random.default_rng(3), N)
    assert np.median(x) == pytest.approx(0.0074, rel=0.01)


def test_area_weighted_band_is_uniform_in_sin_latitude():
    x = sample(Bands(edges=[(-90.0, 90.0)], area_weighted=True), np.random.default_rng(4), N)
    u = np.sin(np.radians(x))
    # uniform on [-1, 1]: mean 0, variance 1/3
    assert abs(u.mean()) < 5 * math.sqrt(1 / 3 / N)
    assert u.var() == pytest.approx(1 / 3, rel=0.01)


def test_bad_parameters_name_the_key():
    with pytest.raises(ValueError, match="high"):
        Uniform(low=1.0, high=0.0)
    with pytest.raises(ValueError, match="weights"):
        Bands(edges=[(0.0, 1.0)], weights=[1.0, 2.0])
    with pytest.raises(ConfigError, match="speed_m_s"):
        validate_config(
            LaunchModel,
            {
                "event_rate_per_day": 1.0,
                "speed_m_s": {"kind": "uniform", "low": -1.0, "high": 1.0},
                "diameter_m": {"kind": "fixed", "value": 0.01},
            },
        )
    with pytest.raises(ConfigError, match="latitude_deg"):
        validate_config(
            LaunchModel,
            {
                "event_rate_per_day": 1.0,
                "speed_m_s": {"kind": "fixed", "value": 0.1},
                "latitude_deg": {"kind": "uniform", "low": -100, "high": 0},
                "diameter_m": {"kind": "fixed", "value": 0.01},
            },
        )
    with pytest.raises(ValueError, match="n must be"):
        sample(Fixed(value=1.0), np.random.default_rng(0), -1)

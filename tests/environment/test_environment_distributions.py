"""Distributions of the launch model: draws recover their exact moments within sampling error."""

import math

import numpy as np
import pytest
from scipy import special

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
from ejecta.environment.presets import PRESETS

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


def _cdf(dist, x):
    """The distribution's CDF written out here from its definition (not the package's code)."""
    x = np.asarray(x, float)
    if isinstance(dist, Uniform):
        return np.clip((x - dist.low) / (dist.high - dist.low), 0.0, 1.0)
    if isinstance(dist, PowerLaw):
        a, b, k = dist.low, dist.high, 1.0 - dist.index
        if abs(k) < 1e-12:
            return np.log(x / a) / math.log(b / a)
        return (x**k - a**k) / (b**k - a**k)
    if isinstance(dist, LogNormal):
        phi = lambda z: 0.5 * (1.0 + special.erf(z / math.sqrt(2.0)))  # noqa: E731
        z = lambda v: (np.log(v) - math.log(dist.median)) / dist.sigma  # noqa: E731
        lo, hi = phi(z(dist.low)), phi(z(dist.high))
        return (phi(z(x)) - lo) / (hi - lo)
    if isinstance(dist, Bands):
        w = np.asarray(dist.weights, float) if dist.weights is not None else None
        if w is None:
            w = np.array([math.sin(math.radians(h)) - math.sin(math.radians(lo))
                          for lo, h in dist.edges])  # fmt: skip
        w = w / w.sum()
        out = np.zeros_like(x)
        for wi, (lo, hi) in zip(w, dist.edges, strict=True):
            s0, s1 = math.sin(math.radians(lo)), math.sin(math.radians(hi))
            out += wi * np.clip((np.sin(np.radians(np.clip(x, -90, 90))) - s0) / (s1 - s0), 0, 1)
        return out
    raise AssertionError(f"no reference CDF for {dist.kind}")


def _preset_laws():
    """Every random law the shipped presets draw from (``Fixed`` laws checked separately)."""
    out = []
    for name, model in PRESETS.items():
        for field in ("burst_size", "latitude_deg", "local_solar_time_h", "speed_m_s",
                      "diameter_m"):  # fmt: skip
            d = getattr(model, field)
            if d is not None and not isinstance(d, Fixed):
                out.append(pytest.param(d, id=f"{name}-{field}"))
    return out


@pytest.mark.parametrize("dist", _preset_laws())
def test_preset_laws_follow_their_definition(dist):
    """Kolmogorov-Smirnov distance of 200,000 draws from the law's CDF below the 0.1 % critical
    value 1.95 / sqrt(N) = 0.0044 (one fixed seed), and every draw inside the support."""
    x = np.sort(sample(dist, np.random.default_rng(7), N))
    lo, hi = dist.bounds()
    assert x[0] >= lo - 1e-12 and x[-1] <= hi + 1e-12
    f = _cdf(dist, x)
    ecdf_hi = np.arange(1, N + 1) / N
    ks = max(np.max(ecdf_hi - f), np.max(f - (ecdf_hi - 1.0 / N)))
    assert ks < 1.95 / math.sqrt(N), ks


def test_preset_laws_have_their_documented_figures():
    """The figures presets.py states for its laws: paper speeds mean 9.5 cm/s, median 7.8 cm/s,
    single-particle events; literature launched diameters median 2 mm (D^-2 on 1-61 mm), > 80 %
    of events from mid-latitudes (Pelgrift et al. 2020), 12:44-19:00 local solar time."""
    rng = np.random.default_rng(8)
    paper, lit = PRESETS["paper"], PRESETS["literature"]
    v = sample(paper.speed_m_s, rng, N)
    assert v.mean() == pytest.approx(0.095, rel=0.01)
    assert np.median(v) == pytest.approx(0.078, abs=0.0006)
    assert isinstance(paper.burst_size, Fixed) and paper.burst_size.value == 1.0
    d = sample(lit.diameter_m, rng, N)
    assert np.median(d) == pytest.approx(2 * 0.001 * 0.061 / 0.062, rel=0.01)  # 2ab/(a+b)
    lat = np.abs(sample(lit.latitude_deg, rng, N))
    assert np.mean((lat >= 30.0) & (lat <= 75.0)) > 0.80
    t = sample(lit.local_solar_time_h, rng, N)
    assert t.min() >= 12.0 + 44.0 / 60.0 and t.max() <= 19.0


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

"""Configurable one-dimensional distributions used by the launch model.

Every distribution of the launch model (speed, size, burst size, latitude, local solar time,
cone angle) is one of the pydantic models below, selected in a scenario file by its ``kind``
key, for example::

    [environment.launch.speed]
    kind = "power_law"
    low = 0.06
    high = 3.3
    index = 3.2

All are sampled by inverse transform (or exact truncation) from a caller-supplied
``numpy.random.Generator``, so a seeded stream always gives the same draw.
"""

from __future__ import annotations

import math
from typing import Annotated, Literal

import numpy as np
from pydantic import Field, model_validator
from scipy import special

from ejecta.config import StrictModel

__all__ = [
    "Bands",
    "Distribution",
    "Exponential",
    "Fixed",
    "LogNormal",
    "PowerLaw",
    "Uniform",
    "sample",
]


class Fixed(StrictModel):
    """A constant value."""

    kind: Literal["fixed"] = "fixed"
    value: float

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` copies of ``value``."""
        return np.full(n, self.value, dtype=np.float64)

    def mean(self) -> float:
        """Exact mean."""
        return self.value

    def bounds(self) -> tuple[float, float]:
        """Support [low, high]."""
        return self.value, self.value


class Uniform(StrictModel):
    """Uniform on [low, high]."""

    kind: Literal["uniform"] = "uniform"
    low: float
    high: float

    @model_validator(mode="after")
    def _check(self) -> Uniform:
        if not self.high >= self.low:
            raise ValueError(f"uniform: high ({self.high}) must be >= low ({self.low})")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` samples."""
        return rng.uniform(self.low, self.high, n)

    def mean(self) -> float:
        """Exact mean."""
        return 0.5 * (self.low + self.high)

    def bounds(self) -> tuple[float, float]:
        """Support [low, high]."""
        return self.low, self.high


class PowerLaw(StrictModel):
    """Truncated power law, pdf(x) proportional to x**(-index) on [low, high], 0 < low < high.

    The usual form of size-frequency distributions (differential index ``q``: dN/dD ~ D^-q)
    and of the ejection-speed tail (Housen & Holsapple 2011, Icarus 211, 856, for impact ejecta).
    """

    kind: Literal["power_law"] = "power_law"
    low: float = Field(gt=0.0)
    high: float = Field(gt=0.0)
    index: float

    @model_validator(mode="after")
    def _check(self) -> PowerLaw:
        if not self.high > self.low:
            raise ValueError(f"power_law: high ({self.high}) must be > low ({self.low})")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` samples by inverse transform."""
        u = rng.random(n)
        return self.ppf(u)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Quantile function at probabilities ``u`` in [0, 1]."""
        a, b, k = self.low, self.high, 1.0 - self.index
        if abs(k) < 1e-12:
            return a * (b / a) ** u
        return (a**k + u * (b**k - a**k)) ** (1.0 / k)

    def mean(self) -> float:
        """Exact mean."""
        a, b, q = self.low, self.high, self.index
        if abs(q - 1.0) < 1e-12:
            norm = math.log(b / a)
        else:
            norm = (b ** (1 - q) - a ** (1 - q)) / (1 - q)
        if abs(q - 2.0) < 1e-12:
            m1 = math.log(b / a)
        else:
            m1 = (b ** (2 - q) - a ** (2 - q)) / (2 - q)
        return m1 / norm

    def bounds(self) -> tuple[float, float]:
        """Support [low, high]."""
        return self.low, self.high


class LogNormal(StrictModel):
    """Log-normal with median ``median`` and log-standard deviation ``sigma``, truncated to
    [low, high] (sampled exactly by inverse transform of the truncated normal in log x)."""

    kind: Literal["lognormal"] = "lognormal"
    median: float = Field(gt=0.0)
    sigma: float = Field(gt=0.0)
    low: float = Field(default=0.0, ge=0.0)
    high: float = math.inf

    @model_validator(mode="after")
    def _check(self) -> LogNormal:
        if not self.high > self.low:
            raise ValueError(f"lognormal: high ({self.high}) must be > low ({self.low})")
        return self

    def _cdf_bounds(self) -> tuple[float, float]:
        mu, s = math.log(self.median), self.sigma
        za = -math.inf if self.low <= 0 else (math.log(self.low) - mu) / s
        zb = math.inf if not math.isfinite(self.high) else (math.log(self.high) - mu) / s
        return float(special.ndtr(za)), float(special.ndtr(zb))

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` samples."""
        ca, cb = self._cdf_bounds()
        u = ca + rng.random(n) * (cb - ca)
        u = np.clip(u, 1e-300, 1.0 - 1e-16)
        x = np.exp(math.log(self.median) + self.sigma * special.ndtri(u))
        return np.clip(x, self.low, self.high)

    def mean(self) -> float:
        """Exact mean of the truncated distribution."""
        mu, s = math.log(self.median), self.sigma
        ca, cb = self._cdf_bounds()
        za = -math.inf if self.low <= 0 else (math.log(self.low) - mu) / s
        zb = math.inf if not math.isfinite(self.high) else (math.log(self.high) - mu) / s
        num = special.ndtr(zb - s) - special.ndtr(za - s)
        return float(math.exp(mu + 0.5 * s * s) * num / (cb - ca))

    def bounds(self) -> tuple[float, float]:
        """Support [low, high]."""
        return self.low, self.high


class Exponential(StrictModel):
    """Shifted exponential: x = low + E with E exponential of mean ``mean - low``, truncated at
    ``high`` (sampled exactly)."""

    kind: Literal["exponential"] = "exponential"
    low: float = 0.0
    mean_value: float = Field(alias="mean")
    model_config = {**StrictModel.model_config, "populate_by_name": True}
    high: float = math.inf

    @model_validator(mode="after")
    def _check(self) -> Exponential:
        if not self.mean_value > self.low:
            raise ValueError(f"exponential: mean ({self.mean_value}) must be > low ({self.low})")
        if not self.high > self.low:
            raise ValueError(f"exponential: high ({self.high}) must be > low ({self.low})")
        return self

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` samples."""
        lam = 1.0 / (self.mean_value - self.low)
        cb = 1.0 - math.exp(-lam * (self.high - self.low)) if math.isfinite(self.high) else 1.0
        u = rng.random(n) * cb
        return self.low - np.log1p(-u) / lam

    def mean(self) -> float:
        """Exact mean of the truncated distribution."""
        if not math.isfinite(self.high):
            return self.mean_value
        s = self.mean_value - self.low
        w = self.high - self.low
        return self.low + s - w * math.exp(-w / s) / (1.0 - math.exp(-w / s))

    def bounds(self) -> tuple[float, float]:
        """Support [low, high]."""
        return self.low, self.high


class Bands(StrictModel):
    """A mixture of uniform bands: band ``i`` is [edges[i][0], edges[i][1]] with weight
    ``weights[i]``. With ``area_weighted = true`` the bands are latitudes [deg] and points are
    uniform in area (uniform in sin(latitude)) inside each band."""

    kind: Literal["bands"] = "bands"
    edges: list[tuple[float, float]] = Field(min_length=1)
    weights: list[float] | None = None
    area_weighted: bool = False

    @model_validator(mode="after")
    def _check(self) -> Bands:
        for lo, hi in self.edges:
            if not hi >= lo:
                raise ValueError(f"bands: each band needs high >= low, got ({lo}, {hi})")
            if self.area_weighted and not (-90.0 <= lo and hi <= 90.0):
                raise ValueError(f"bands: latitude bands must lie in [-90, 90], got ({lo}, {hi})")
        if self.weights is not None:
            if len(self.weights) != len(self.edges):
                raise ValueError("bands: weights must have one entry per band")
            if any(w < 0 for w in self.weights) or sum(self.weights) <= 0:
                raise ValueError("bands: weights must be non-negative with a positive sum")
        return self

    def _probabilities(self) -> np.ndarray:
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float)
        elif self.area_weighted:
            w = np.array(
                [math.sin(math.radians(hi)) - math.sin(math.radians(lo)) for lo, hi in self.edges]
            )
        else:
            w = np.array([hi - lo for lo, hi in self.edges], dtype=float)
        if w.sum() <= 0:  # all bands of zero width: equal weights
            w = np.ones(len(self.edges))
        return w / w.sum()

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` samples."""
        p = self._probabilities()
        idx = rng.choice(len(self.edges), size=n, p=p)
        lo = np.array([e[0] for e in self.edges])[idx]
        hi = np.array([e[1] for e in self.edges])[idx]
        u = rng.random(n)
        if self.area_weighted:
            s0, s1 = np.sin(np.radians(lo)), np.sin(np.radians(hi))
            return np.degrees(np.arcsin(np.clip(s0 + u * (s1 - s0), -1.0, 1.0)))
        return lo + u * (hi - lo)

    def mean(self) -> float:
        """Exact mean (numerical for area-weighted bands)."""
        p = self._probabilities()
        means = []
        for lo, hi in self.edges:
            if self.area_weighted and hi > lo:
                x = np.linspace(math.radians(lo), math.radians(hi), 2001)
                w = np.cos(x)
                means.append(math.degrees(float(np.trapezoid(x * w, x) / np.trapezoid(w, x))))
            else:
                means.append(0.5 * (lo + hi))
        return float(np.dot(p, means))

    def bounds(self) -> tuple[float, float]:
        """Support [min low, max high]."""
        return min(e[0] for e in self.edges), max(e[1] for e in self.edges)


#: Any configurable distribution, chosen in TOML by ``kind``.
Distribution = Annotated[
    Fixed | Uniform | PowerLaw | LogNormal | Exponential | Bands,
    Field(discriminator="kind"),
]


def sample(
    dist: Fixed | Uniform | PowerLaw | LogNormal | Exponential | Bands,
    rng: np.random.Generator,
    n: int,
) -> np.ndarray:
    """Draw ``n`` float64 samples of ``dist`` from ``rng``.

    Raises
    ------
    ValueError
        If ``n`` is negative.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n}")
    return np.asarray(dist.draw(rng, int(n)), dtype=np.float64)

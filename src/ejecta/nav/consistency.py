"""Filter consistency: NEES and NIS against chi-square bands (Bar-Shalom, Li & Kirubarajan 2001,
Estimation with Applications to Tracking and Navigation, section 5.4).

For N Monte Carlo runs the average NEES at one epoch, (1/N) sum_i e_i^T P_i^-1 e_i, is
chi-square with N n degrees of freedom divided by N when the filter is consistent; its two-sided
95% band is [chi2.ppf(0.025, N n) / N, chi2.ppf(0.975, N n) / N]. Same for the NIS with the
measurement dimension.
"""

from __future__ import annotations

import numpy as np
from scipy import stats


def chi2_band(dof: int, runs: int, level: float = 0.95) -> tuple[float, float]:
    """Two-sided band of the run-averaged NEES/NIS (dof per run, ``runs`` runs).

    Returns (low, high) such that a consistent filter's average lies inside with probability
    ``level``.
    """
    if dof < 1 or runs < 1:
        raise ValueError(f"dof and runs must be >= 1, got dof={dof}, runs={runs}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), got {level}")
    a = 0.5 * (1.0 - level)
    lo, hi = stats.chi2.ppf([a, 1.0 - a], dof * runs) / runs
    return float(lo), float(hi)


def nees(err: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Normalised estimation error squared e^T P^-1 e.

    Parameters
    ----------
    err : (..., n)
        Estimate minus truth.
    P : (..., n, n)
        Covariances.
    """
    err = np.asarray(err, dtype=np.float64)
    sol = np.linalg.solve(P, err[..., None])[..., 0]
    return np.einsum("...i,...i->...", err, sol)


def summarize(values: np.ndarray, dof: int, level: float = 0.95) -> dict[str, float | list]:
    """Consistency figures of an (runs, T) NEES or NIS array (NaN where undefined).

    Returns the time-mean of the run-averaged statistic (``mean``), its value at the last epoch
    (``final``), the band for the run count, and the fraction of epochs whose run-average lies
    inside the band (``in_band_fraction``; about ``level`` for a consistent filter).
    """
    v = np.asarray(values, dtype=np.float64)
    if v.ndim != 2:
        raise ValueError(f"values must be (runs, T), got shape {v.shape}")
    count = np.sum(np.isfinite(v), axis=0)
    keep = count > 0
    avg = np.full(v.shape[1], np.nan)
    avg[keep] = np.nansum(v[:, keep], axis=0) / count[keep]
    lo_hi = np.array([chi2_band(dof, int(c), level) for c in count[keep]])
    inside = (avg[keep] >= lo_hi[:, 0]) & (avg[keep] <= lo_hi[:, 1])
    runs = int(v.shape[0])
    lo, hi = chi2_band(dof, runs, level)
    return {
        "mean": float(np.nanmean(avg)),
        "final": float(avg[keep][-1]),
        "band": [lo, hi],
        "in_band_fraction": float(np.mean(inside)),
        "dof": int(dof),
        "runs": runs,
    }

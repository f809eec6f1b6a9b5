"""Headline figure of the navigation room in the default suite (CHANGELOG #5): the default
filter's ANEES on the paper scenario lies inside its 95 % chi-square band; the paper's filter's
does not.

The band is recomputed here from the chi-square quantiles (Bar-Shalom, Li & Kirubarajan 2001,
sec. 5.4: N runs of an n-state filter, [chi2.ppf(0.025, N n) / N, chi2.ppf(0.975, N n) / N]).
``anees`` is the time mean of the run-averaged NEES over the 10 h track.

Measured (this scenario, 40 seeds of 20 runs): ANEES 9.2-16.1, mean 12.46 (12 expected), inside
the 20-run band [9.95, 14.24] for 35 of 40 seeds (4 above, 1 below): the default filter is
slightly optimistic (about 4 % on the NEES), which the 100-run band [11.06, 12.98] still holds.
"""

import pytest
from scipy import stats

from ejecta.nav import DEFAULT_FILTER, NavRunConfig, run_tracking


def _band(dof: int, runs: int) -> tuple[float, float]:
    lo, hi = stats.chi2.ppf([0.025, 0.975], dof * runs) / runs
    return float(lo), float(hi)


def test_default_filter_anees_inside_its_band_on_a_20_run_paper_monte_carlo():
    s = run_tracking(NavRunConfig(runs=20, seed=1))["summary"]
    assert s["filter"] == DEFAULT_FILTER and s["runs"] == 20 and s["lost_runs"] == 0
    lo, hi = _band(12, 20)
    assert s["anees_band"] == pytest.approx([lo, hi], rel=1e-12)
    assert lo < s["anees"] < hi, s["anees"]  # measured 13.25 in [9.95, 14.24]
    nlo, nhi = _band(s["nis_dof"], 20)
    assert nlo < s["anis"] < nhi, s["anis"]
    # The band discriminates: the paper's 18-state EKF (Q = 1e-30) is far outside it.
    p = run_tracking(NavRunConfig(runs=20, seed=1, filter="ekf18_paper"))["summary"]
    assert p["anees"] > hi, p["anees"]


def test_default_filter_anees_inside_the_100_run_band():
    s = run_tracking(NavRunConfig(runs=100, seed=2))["summary"]
    lo, hi = _band(12, 100)
    assert lo < s["anees"] < hi, s["anees"]

"""Headline figures of the ``literature`` preset in the default suite (CHANGELOG #4, presets.py).

Stated (180 days, seeds 1-4, ``benchmarks/check_literature_preset.py``): the tracked sample splits
66.7 / 18.4 / 14.9 % (re-impact / more than one orbit / escape) with a 6.0 h median lifetime.

Here: a shorter run, 120 days of seed 1 (~3,700 launched, ~108 tracked; ~42 s of CPU), its
default physics and observation model, on the built-in shape. Expected spread of a 108-particle
tracked sample (binomial, one standard deviation): 4.5 / 3.7 / 3.4 points; median lifetime about
+-0.7 h (the bootstrap of check_literature_preset.py gives +-0.4 h for 313 particles, scaled by
sqrt(313 / 108)). The tolerances (+-5 points, +-1.5 h) are therefore 1.1-1.5 sigma for the
fractions and ~2 sigma for the median: the run is seeded, so the result is fixed, but another
seed of the same length may fall outside them without anything being wrong. Measured: 66.7 /
22.2 / 11.1 %, 6.68 h, 108 tracked.
"""

import numpy as np
import pytest

from ejecta.environment import run_population
from ejecta.environment.analysis import summary

STATED = {"reimpact": 66.7, "orbit": 18.4, "escape": 14.9}
STATED_MEDIAN_H = 6.0
DAYS, SEED = 120.0, 1


@pytest.fixture(scope="module")
def literature_run():
    table = run_population("literature", DAYS, SEED)
    return table, summary(table)


def test_literature_split_within_5_points_of_the_stated_figures(literature_run):
    table, s = literature_run
    seen = table["observed"].to_numpy(bool)
    assert s["observed_n"] == int(seen.sum()) >= 80  # enough tracked particles to mean something
    for outcome, stated in STATED.items():
        ours = 100.0 * s[f"observed_fraction_{outcome}"]
        # recomputed from the table, not only read from the summary
        assert ours == pytest.approx(100.0 * np.mean(table["outcome"][seen] == outcome))
        assert abs(ours - stated) <= 5.0, (outcome, ours, stated)


def test_literature_median_lifetime_within_1_5_h_of_the_stated_figure(literature_run):
    table, s = literature_run
    seen = table["observed"].to_numpy(bool)
    median_h = float(np.median(table["flight_time_s"].to_numpy(float)[seen])) / 3600.0
    assert median_h == pytest.approx(s["observed_median_lifetime_h"])
    assert abs(median_h - STATED_MEDIAN_H) <= 1.5, median_h

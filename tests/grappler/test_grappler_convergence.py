"""Timestep convergence (issue 14, item 1): a regression guard on eight seeded captures
(family members xs, s and m; 6 mm - 3.5 cm rocks), and what is and is not converged.

Measured with ``benchmarks/bench_grappler.py --convergence 100 --halvings 40`` (100 contacts
drawn from the paper population, members s and m; each at its geometric step, at half of it,
and at the geometric step with the rock's initial offset moved by 0.1 um and by 10 um; the
default contact model ``"rigid_pad"``):

* outcomes: halving the step changes 0 of 100 (Wilson 95 % [0, 3.7] %; the issue's limit is
  2 %), either nudge 0 of 100; 100 of 100 captured in each run. A separate 40-contact draw
  captured 40 of 40 at each of h, h/2, h/4 and h/8. Here: none of eight changes (asserted);
* peak force (``peak_contact_force_n``, the largest 20 ms average of the total normal force on
  the rock), per case: NOT converged to 10 %. Halving leaves 14 % of the cases within 10 %
  (median |change| 79 %), and a 10 um nudge of the initial offset, 240x finer than the 2.4 mm
  the terminal phase delivers, leaves 21 % within 10 % (median |change| 44 %): a single
  trajectory's peak is chaotic, set by which link squeezes the rock against a locked one and
  when. Over the population the paired median ratio is 0.86 (bootstrap 95 % [0.62, 1.02]) for
  h/2 against h; on 40 contacts (``--halvings 40``) 1.05 [0.82, 1.22], 0.76 [0.54, 0.85] and
  1.28 [0.91, 1.57] per halving to h/8 (means 531, 425, 375, 399 mN): no trend with the step,
  but a spread wider than 10 % even as a population statistic, while the 10 um nudge gives
  1.00 [0.93, 1.08];
* peak contact pressure (the crush test, ~ F^(1/3)): 34 % of cases within 10 %, paired median
  ratio 0.94 [0.90, 0.99] for h/2 against h; on 40 contacts 0.97 [0.91, 1.00], 0.94 [0.86,
  1.00] and 0.99 [0.97, 1.09] per halving: within 10 % as a population statistic at every
  halving, not per case. Asserted on the eight cases here: the paired median ratio within 10 %
  (measured 0.99);
* the 0.1 um nudge at the geometric step leaves 64 % of peak forces within 10 % but moves some
  single peaks by -68 .. +1196 %: single peaks are sensitive to the initial state as well as to
  the step (asserted: some of the eight move by > 10 %).
"""

import numpy as np
import pytest

from ejecta.grappler import run_capture, scenario_with
from ejecta.grappler.model import contact_timeconst, geometric_timestep, lock_timeconst

CASES = [  # diameter [m], offset [m], spin [rad/s], seed
    (0.012, 0.003, 3.5, 0),
    (0.012, 0.003, 3.5, 1),
    (0.015, 0.0, 0.5, 5),
    (0.025, 0.004, 2.0, 3),
    (0.008, 0.002, 1.0, 2),
    (0.006, 0.001, 4.0, 7),
    (0.018, 0.002, 2.0, 11),
    (0.035, 0.003, 1.0, 12),
]
#: Initial-offset perturbation that probes the sensitivity to the initial state [m].
PERTURB_M = 1e-7


@pytest.fixture(scope="module")
def runs():
    out = []
    for dia, off, spin, seed in CASES:
        kw = dict(rock_size=dia, spin=spin, rel_speed=0.005, seed=seed, design="auto")
        sc = scenario_with(offset=off, **kw)
        h = geometric_timestep(sc)
        base = run_capture(sc)
        half = run_capture(sc, **{"sim.timestep": 0.5 * h})
        pert = run_capture(scenario_with(offset=off + PERTURB_M, **kw))
        out.append((base, half, pert))
    return out


def test_halving_the_timestep_keeps_the_outcomes(runs):
    changed = sum(
        a["captured"] != b["captured"] or a["crushed"] != b["crushed"] for a, b, _ in runs
    )
    assert changed / len(runs) <= 0.02, [(a["reason"], b["reason"]) for a, b, _ in runs]
    assert all(b["timestep_s"] == pytest.approx(0.5 * a["timestep_s"]) for a, b, _ in runs)
    assert all(p["timestep_s"] == a["timestep_s"] for a, _, p in runs)


def test_halving_changes_the_step_not_the_contact_or_lock_physics():
    sc = scenario_with(rock_size=0.012, spin=3.5, rel_speed=0.005, design="s")
    h = geometric_timestep(sc)
    half = scenario_with(sc, **{"sim.timestep": 0.5 * h})
    assert contact_timeconst(half) == contact_timeconst(sc)
    assert lock_timeconst(half) == lock_timeconst(sc) == pytest.approx(2.0 * h)
    assert h <= 0.5 * contact_timeconst(sc) + 1e-12  # MuJoCo: a time constant >= two steps


def test_halving_keeps_the_paired_median_peak_pressure(runs):
    ratio = [b["peak_contact_pressure_pa"] / a["peak_contact_pressure_pa"] for a, b, _ in runs]
    assert all(a["peak_contact_pressure_pa"] > 0 for a, _, _ in runs)
    assert abs(float(np.median(ratio)) - 1.0) <= 0.10, ratio


def test_single_peaks_are_sensitive_to_the_initial_state(runs):
    # Why the per-case 10 % is read as a statistic: a 0.1 um nudge of the initial
    # offset, at the same step, moves some single peak forces by more than 10 %.
    lr = np.array(
        [np.log(p["peak_contact_force_n"] / a["peak_contact_force_n"]) for a, _, p in runs]
    )
    assert np.max(np.abs(lr)) > np.log(1.1), lr

"""Timestep convergence (issue 14): halving the step must not change capture outcomes (at
most 2 % of a seeded set: none of these four) and must keep the median peak contact pressure
within 10 %.

Per-case peak *forces* are not converged (the contact history of a tumbling rock in a rigid
worm-locked cage is chaotic: halving the step moves single-case peaks by up to tens of per
cent either way); the crush test uses the pressure (~F^(1/3)) and the set median is the
converged statistic checked here.
"""

import numpy as np
import pytest

from ejecta.grappler import run_capture, scenario_with
from ejecta.grappler.model import geometric_timestep

CASES = [  # diameter [m], offset [m], spin [rad/s], seed
    (0.012, 0.003, 3.5, 0),
    (0.012, 0.003, 3.5, 1),
    (0.015, 0.0, 0.5, 5),
    (0.025, 0.004, 2.0, 3),
]


@pytest.fixture(scope="module")
def pairs():
    out = []
    for dia, off, spin, seed in CASES:
        sc = scenario_with(
            rock_size=dia, offset=off, spin=spin, rel_speed=0.005, seed=seed, design="auto"
        )
        h = geometric_timestep(sc)
        out.append((run_capture(sc), run_capture(sc, **{"sim.timestep": 0.5 * h})))
    return out


def test_halving_the_timestep_keeps_the_outcomes(pairs):
    changed = sum(a["captured"] != b["captured"] or a["crushed"] != b["crushed"] for a, b in pairs)
    assert changed / len(pairs) <= 0.02, [(a["reason"], b["reason"]) for a, b in pairs]
    assert all(b["timestep_s"] == pytest.approx(0.5 * a["timestep_s"]) for a, b in pairs)


def test_halving_the_timestep_keeps_the_median_peak_pressure(pairs):
    pa = np.median([a["peak_contact_pressure_pa"] for a, _ in pairs])
    pb = np.median([b["peak_contact_pressure_pa"] for _, b in pairs])
    assert pa > 0 and abs(pb / pa - 1.0) <= 0.10, (pa, pb)

"""The grappler's headline figures (issue 14's goal), held on the shipped envelope.

CHANGELOG / closing note: over the paper preset's contacts the population-weighted capture
probability is 0.947 with 95 % interval [0.910, 0.969] (goal >= 0.9, lower bound >= 0.85);
literature preset 0.888. `ejecta grapple population --population paper` prints them.

History of the figure: 0.863 / 0.912 [0.868, 0.942] before the issue-14 follow-up's physics
(Hertz-matched contacts, 2 ms steps where the geometry allows, the hold that lasts until the
rock is quiet); 0.977 [0.948, 0.989] and literature 0.918 with MuJoCo's compile-time contact
weights (``sim.contact_model = "compiled"``), whose rock contacts were softer than the rigid-pad
calibration (peak forces x0.64, pressures x0.86 of the default's, ``bench_grappler.py
--lock-study``); now the default ``"rigid_pad"``, whose 10 cm rocks crush in 54 of 192 cases.
"""

import pytest

from ejecta.grappler.envelope import load_default_envelope
from ejecta.grappler.population import per_size_table, sample_contacts, weighted_capture


@pytest.fixture(scope="module")
def env():
    return load_default_envelope()


def test_paper_population_meets_the_goal(env):
    res = weighted_capture(env, sample_contacts("paper", 20000, seed=0))
    assert res["p"] == pytest.approx(0.947, abs=0.005)
    assert res["p"] >= 0.9 and res["lo"] >= 0.85
    assert res["outside_fraction"] < 0.01


def test_literature_population_figure(env):
    res = weighted_capture(env, sample_contacts("literature", 20000, seed=0))
    assert res["p"] == pytest.approx(0.888, abs=0.01)


def test_per_size_table_has_every_size_and_stays_below_the_crush_limit(env):
    table = {round(100 * r["diameter_m"], 1): r for r in per_size_table(env, n=4000, seed=0)}
    assert {1.0, 1.5, 2.0, 3.0, 5.0, 8.0} <= set(table)
    for d in (1.0, 1.5, 2.0, 3.0):
        assert table[d]["p"] >= 0.85, (d, table[d])
        assert table[d]["lo"] <= table[d]["p"] <= table[d]["hi"]
    # the shipped default's peak contact pressure stays well under Bennu's weaker boulders'
    # tensile strength (0.44 MPa, Rozitis et al. 2020)
    assert max(r["peak_pressure_pa"] for r in table.values()) < 0.44e6


def test_shipped_envelope_crushes_only_at_the_largest_node():
    """The shipped envelope: of its 1152 measured cases 54 crush, all 10 cm rocks (the xl
    member, 192 cases at that node); no smaller rock does."""
    import csv
    from importlib import resources

    from ejecta.grappler.envelope import DEFAULT_ENVELOPE_FILE

    text = resources.files("ejecta").joinpath("data", DEFAULT_ENVELOPE_FILE).read_text()
    rows = list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    crushed = {}
    for r in rows:
        d = float(r["diameter_m"])
        crushed[d] = crushed.get(d, 0) + int(r["n_crushed"])
    assert sum(int(r["n"]) for r in rows) == 1152
    assert crushed[0.1] == 54
    assert all(v == 0 for d, v in crushed.items() if d < 0.1)

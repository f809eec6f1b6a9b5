"""The design space offers only flyable grapplers, and a lost on-board filter ends a sortie.

* A stowed member fills the 10 cm face (:mod:`ejecta.grappler.stowage`), so a daughter carries
  one; every set :data:`ejecta.mission.design.GRAPPLER_SETS` offers must fit the face, the
  height allowance and the mass limit of the design space's 1 kg bus.
* The daughter's filter declares itself lost by its own health check; the mission must then end
  the sortie ("filter not converged"), not carry the lost estimate into the next leg (which once
  crashed a design-search replicate with "P0 must be symmetric positive definite").
"""

import numpy as np
import pytest

from ejecta.grappler.designs import get_design
from ejecta.mission import design as dz
from ejecta.mission import load_scenario
from ejecta.mission import phases as ph
from ejecta.mission.attempt import run_attempt
from ejecta.nav import tracking
from ejecta.nav.filters import FilterResult


def test_every_offered_grappler_set_is_flyable_on_the_design_bus():
    members = {m for s in dz.GRAPPLER_SETS.values() for m in s}
    assert members and "xl" not in members  # 0.28 kg: over a quarter of the 1 kg bus
    for name in sorted(members):
        rep = get_design(name).stowage(bus_mass_kg=dz.BUS_MASS_KG)
        assert rep.fits, (name, rep.reasons)
    assert not get_design("xl").stowage(bus_mass_kg=dz.BUS_MASS_KG).fits_mass
    for members_ in dz.GRAPPLER_SETS.values():
        assert members_, "an empty set would put the whole family on every daughter"


def test_the_whole_family_on_every_daughter_is_not_a_design():
    scen = load_scenario(**{"fleet.grapplers": [], "fleet.dry_mass_kg": 1.4446})
    with pytest.raises(ValueError, match="fleet.grapplers"):
        dz.levers_of(scen)


def _result(P_last, lost=False):
    T = 3
    P = np.repeat(np.eye(12)[None], T, 0)
    P[-1] = P_last
    return FilterResult(
        times=np.arange(T, dtype=float),
        x=np.zeros((T, 12)),
        P=P,
        nis=np.full(T, np.nan),
        nis_dof=2,
        accepted=np.zeros(T, bool),
        status="ok",
        lost=lost,
        t_lost=None,
        filter_name="fake",
    )


class _FakeFilter:
    """Ends every leg on an indefinite covariance, which the kernel only checks after updates."""

    spec = type("S", (), {"name": "fake"})()

    def __init__(self):
        self.calls = 0

    def run(self, times, z_p, x0, P0, z_b=None, valid=None):
        self.calls += 1
        np.linalg.cholesky(0.5 * (P0 + P0.T))  # the real filter refuses a bad prior too
        bad = np.eye(12)
        bad[0, 0] = -1.0
        return _result(bad)


def test_a_leg_ending_on_an_indefinite_covariance_loses_the_track():
    times = np.arange(6, dtype=float)
    z = np.zeros((6, 3))
    nf = _FakeFilter()
    res = tracking._run_with_maneuvers(
        nf, times, z, z, np.ones(6, bool), np.zeros(12), np.eye(12), [(2.0, np.ones(3))]
    )
    assert nf.calls == 1  # the next leg never starts from it
    assert res.lost and "positive definite" in res.status and res.t_lost == 2.0


def test_a_lost_filter_ends_the_sortie_not_the_run(monkeypatch):
    def lost(*_a, **_k):
        raise ph.NavigationLost("lost: innovations rejected repeatedly at t = 0 s")

    monkeypatch.setattr(ph, "navigate", lost)
    scen = load_scenario(**{"campaign.events": 12})
    rows = [run_attempt(scen, k) for k in range(12)]
    hit = [r for r in rows if r["failure_detail"].startswith("on-board filter lost")]
    assert hit, [r["failure_detail"] for r in rows]
    assert all(r["failure_reason"] == "filter not converged" and not r["success"] for r in hit)
    assert not any(r["success"] for r in rows)  # nothing past separation without navigation

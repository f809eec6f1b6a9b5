"""Guidance's default GM and spin come from ejecta.constants, and match the shipped surrogate."""

from ejecta.constants import BENNU
from ejecta.guidance import DomainConfig, load_default_surrogate
from ejecta.guidance.closed_loop import paper_case


def test_default_mu_is_the_cited_gm_the_surrogate_was_trained_with():
    assert DomainConfig().mu == BENNU.gm
    assert load_default_surrogate().mu == BENNU.gm
    case = paper_case()
    assert case["mu"] == BENNU.gm
    # the particle's launch carries the surface rotation at BENNU.spin_rate (not a literal)
    slow = paper_case(spin_rate=0.0)
    assert abs(case["v_p0"] - slow["v_p0"]).max() > 1e-3

"""Cited constants: internal consistency against the published figures (REFERENCES.md section 1)."""

import math

import pytest

from ejecta.constants import BENNU, BODIES, get_body_constants
from ejecta.constants.bennu import MASS_PUBLISHED


def test_bennu_mass_from_gm_matches_published_mass():
    # Scheeres et al. 2019: GM 4.892 +- 0.006, mass 7.329 +- 0.009 e10 kg
    assert BENNU.mass == pytest.approx(MASS_PUBLISHED, rel=1.5e-3)


def test_bennu_density_times_volume_is_the_mass():
    assert BENNU.density * BENNU.volume == pytest.approx(BENNU.mass, rel=0.01)


def test_bennu_volume_equivalent_radius():
    # The published volume is rounded to 0.0615 km^3 (R_eq 244.9 m); REFERENCES gives 245.03 m.
    r = (3 * BENNU.volume / (4 * math.pi)) ** (1 / 3)
    assert r == pytest.approx(BENNU.radius_vol_eq, abs=0.3)


def test_bennu_escape_speed_and_surface_speed():
    assert BENNU.escape_speed == pytest.approx(0.1998, abs=5e-4)
    assert BENNU.spin_rate * BENNU.radius_vol_eq == pytest.approx(0.0995, abs=1e-3)


def test_prime_meridian_rate_is_the_spin_period():
    period_from_w = 360.0 / BENNU.w_dot_deg_per_day * 86400.0
    assert period_from_w == pytest.approx(BENNU.spin_period, rel=1e-6)


@pytest.mark.parametrize("name", sorted(BODIES))
def test_every_body_is_self_consistent(name):
    c = get_body_constants(name)
    assert c.gm > 0 and c.spin_period > 0
    assert c.density * c.volume == pytest.approx(c.mass, rel=0.05)
    assert c.sources["gm"]


def test_unknown_body_names_the_known_ones():
    with pytest.raises(KeyError, match="bennu"):
        get_body_constants("vesta")

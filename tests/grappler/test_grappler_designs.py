"""Design family (issue 14): size rule, validity errors naming the parameter, small rocks
captured, rock strength, timestep and contact parameters from the geometry."""

import math

import numpy as np
import pytest

from ejecta.config import ConfigError
from ejecta.grappler import run_capture, scenario_with
from ejecta.grappler.contact import (
    effective_modulus,
    hertz_impact,
    hertz_peak_pressure,
    windowed_peak,
)
from ejecta.grappler.designs import FAMILY, default_design_for, design_mass, designs_for
from ejecta.grappler.model import contact_timeconst, geometric_timestep, sim_timestep


def test_family_ranges_tile_5mm_to_10cm_and_the_rule_picks_by_size():
    assert FAMILY[0].d_min == 0.005 and FAMILY[-1].d_max == 0.10
    for a, b in zip(FAMILY[:-1], FAMILY[1:], strict=True):
        assert a.d_max == b.d_min and a.scale < b.scale
    assert default_design_for(0.012).name == "s"
    assert default_design_for(0.010).name == "s"  # lower edge inclusive
    assert default_design_for(0.0099).name == "xs"
    assert default_design_for(0.10).name == "xl"
    assert list(designs_for(np.array([0.006, 0.015, 0.03, 0.05, 0.09]))) == [
        "xs",
        "s",
        "m",
        "l",
        "xl",
    ]
    with pytest.raises(ValueError, match="diameter_m"):
        default_design_for(0.2)


@pytest.mark.parametrize("des", FAMILY, ids=lambda d: d.name)
def test_every_member_validates_and_its_mass_is_stated(des):
    sc = scenario_with(**des.overrides())
    assert sc.arms.base_radius == pytest.approx(0.04 * des.scale)
    m = des.mass_kg()
    assert 0.0 < m < 1.0
    assert m == pytest.approx(design_mass(des.overrides()))


@pytest.mark.parametrize(
    "kw,key",
    [
        # arms too short to reach the axis
        ({"arms.n_links": 2, "arms.link_length": 0.02, "arms.base_radius": 0.04}, "too short"),
        # links colliding at rest: 8 arms of 6 mm links on a 4 mm ring
        ({"arms.n_arms": 8, "arms.base_radius": 0.004}, "arms.base_radius"),
        # joints that cannot curl the arm over the rock
        ({"arms.n_links": 2, "arms.q_max": 1.0, "arms.link_length": 0.05}, "arms.q_max"),
    ],
)
def test_a_design_that_cannot_close_is_rejected_naming_the_parameter(kw, key):
    with pytest.raises(ConfigError, match=key):
        scenario_with(**kw)


def test_timestep_and_contact_parameters_follow_the_geometry():
    tiny = scenario_with(rock_size=0.006, spin=3.5, design="xs")
    small = scenario_with(rock_size=0.012, spin=3.5, design="s")
    h_t, h_s = geometric_timestep(tiny), geometric_timestep(small)
    assert h_t < h_s <= 0.002
    # The control period is a whole number of steps.
    n = small.controller.control_dt / h_s
    assert n == pytest.approx(round(n), abs=1e-9)
    # tc = half the Hertz impact of the rock on the padded link, and the step resolves it.
    sc = small
    mass = sc.rock.density * math.pi / 6.0 * sc.rock.diameter**3
    e = effective_modulus(
        sc.arms.pad_modulus, sc.arms.pad_poisson, sc.rock.youngs_modulus, sc.rock.poisson
    )
    dur, _ = hertz_impact(mass, 0.5 * sc.arms.link_width, 0.5 * sc.rock.diameter, e, 0.01)
    assert dur > 0 and contact_timeconst(small) > 0
    assert h_s <= 0.5 * contact_timeconst(small) + 1e-12
    assert contact_timeconst(tiny) < contact_timeconst(small)
    # An explicit step overrides the step, not the contact physics.
    half = scenario_with(small, **{"sim.timestep": h_s / 2})
    assert sim_timestep(half) == pytest.approx(h_s / 2)
    assert contact_timeconst(half) == contact_timeconst(small)


def test_hertz_impact_conserves_energy_at_peak_compression():
    # Johnson 1985, 11.4: at the largest compression d the kinetic energy 1/2 m v^2 is stored in
    # the Hertz spring, W = (8/15) E* R*^(1/2) d^(5/2); the duration scales as v^(-1/5).
    m, r1, r2, e, v = 2.0e-3, 0.001, 0.006, 3.0e6, 0.02
    dur, d = hertz_impact(m, r1, r2, e, v)
    rs = 1.0 / (1.0 / r1 + 1.0 / r2)
    assert 8.0 / 15.0 * e * math.sqrt(rs) * d**2.5 == pytest.approx(0.5 * m * v**2, rel=1e-12)
    dur2, _ = hertz_impact(m, r1, r2, e, 32 * v)
    assert dur2 == pytest.approx(dur / 2.0, rel=1e-12)
    with pytest.raises(ValueError, match="speed_m_s"):
        hertz_impact(m, r1, r2, e, 0.0)


def test_hertz_pressure_matches_the_closed_form():
    e = effective_modulus(0.5e6, 0.45, 1e9, 0.25)
    assert e == pytest.approx(1.0 / ((1 - 0.45**2) / 0.5e6 + (1 - 0.25**2) / 1e9))
    f, r1, r2 = 0.1, 0.001, 0.006
    rs = 1.0 / (1.0 / r1 + 1.0 / r2)
    a = (3 * f * rs / (4 * e)) ** (1 / 3)
    assert hertz_peak_pressure(f, r1, r2, e) == pytest.approx(3 * f / (2 * math.pi * a**2))
    # p0 ~ F^(1/3)
    assert hertz_peak_pressure(8 * f, r1, r2, e) == pytest.approx(
        2 * hertz_peak_pressure(f, r1, r2, e)
    )
    t = np.arange(0, 0.1, 0.004)
    v = np.zeros_like(t)
    v[10] = 5.0  # one-sample spike: averaged over 20 ms (5 samples)
    assert windowed_peak(t, v) == pytest.approx(1.0)


@pytest.fixture(scope="module")
def small_rock_runs():
    # The check: a 1.2 cm rock at 3 mm offset spinning 3.5 rad/s, mission design.
    return [
        run_capture(rock_size=0.012, offset=0.003, spin=3.5, rel_speed=0.005, seed=s)
        for s in range(3)
    ]


def test_small_rock_is_captured_by_the_design_the_mission_sends(small_rock_runs):
    assert all(r["design"] == "s" for r in small_rock_runs)
    n_ok = sum(r["captured"] for r in small_rock_runs)
    assert n_ok >= 2, [r["reason"] for r in small_rock_runs]
    for r in small_rock_runs:
        assert r["touch_without_contact"] == 0
        assert 0.0 < r["peak_contact_pressure_pa"] < r["rock_strength_pa"]
        assert not r["crushed"]


def test_a_rock_weaker_than_the_contact_pressure_is_crushed(small_rock_runs):
    r0 = small_rock_runs[0]
    # Same capture, a rock 100x weaker than its measured peak pressure: counted as failed.
    weak = run_capture(
        rock_size=0.012,
        offset=0.003,
        spin=3.5,
        rel_speed=0.005,
        seed=0,
        **{"rock.strength": 0.01 * r0["peak_contact_pressure_pa"]},
    )
    assert weak["crushed"] and not weak["captured"]
    assert weak["reason"] == "crushed"
    assert weak["peak_contact_pressure_pa"] == pytest.approx(r0["peak_contact_pressure_pa"])

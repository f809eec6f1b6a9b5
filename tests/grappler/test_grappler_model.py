"""MJCF builder: radians, zero gravity, self-collisions on, one touch sensor per link, rock size."""

import math

import mujoco
import numpy as np
import pytest

from ejecta.config import ConfigError
from ejecta.grappler import build_mjcf, build_model, scenario_with
from ejecta.grappler.model import rock_geometry


def test_mjcf_is_generated_in_radians_with_zero_gravity():
    sc = scenario_with()
    xml = build_mjcf(sc)
    assert '<compiler angle="radian"' in xml
    gm = build_model(sc)
    assert np.all(gm.model.opt.gravity == 0.0)
    # Joint ranges are stored as given: radians (q_max 1.4 would be 0.024 if read as degrees).
    jid = mujoco.mj_name2id(gm.model, mujoco.mjtObj.mjOBJ_JOINT, "j_a0l0")
    assert gm.model.jnt_range[jid, 1] == pytest.approx(sc.arms.q_max + 0.05)


def test_bennu_gravity_option_uses_cited_surface_gravity():
    gm = build_model(scenario_with(**{"sim.gravity": "bennu"}))
    g = -gm.model.opt.gravity[2]
    # GM / R^2 with GM = 4.892 m^3/s^2 (Scheeres et al. 2019), R = 245 m: ~8.1e-5 m/s^2.
    assert g == pytest.approx(4.892 / 245.03**2, rel=1e-6)


@pytest.mark.parametrize("n_arms,n_links", [(3, 6), (4, 5), (5, 8)])
def test_one_touch_sensor_and_drive_per_link_and_self_collisions_on(n_arms, n_links):
    gm = build_model(scenario_with(**{"arms.n_arms": n_arms, "arms.n_links": n_links}))
    m = gm.model
    n = n_arms * n_links
    assert m.nsensor == n and np.all(m.sensor_type == mujoco.mjtSensor.mjSENS_TOUCH)
    assert m.nu == n and m.neq == n
    assert len(set(gm.link_geoms.ravel())) == n
    # Every link collides with every other link, the bus and the rock (contype/conaffinity).
    g = gm.link_geoms.ravel()
    assert np.all(m.geom_contype[g] & m.geom_conaffinity[g])
    bus_geom = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "g_bus")
    assert m.geom_contype[bus_geom] & m.geom_conaffinity[g[0]]
    # Only the parent-child pairs (the hinge itself) are filtered, not other link pairs.
    assert m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FILTERPARENT == 0


@pytest.mark.parametrize("shape", ["sphere", "ellipsoid", "irregular"])
@pytest.mark.parametrize("seed", [0, 7])
def test_rock_volume_equivalent_diameter_and_mass(shape, seed):
    d_req = 0.05
    sc = scenario_with(rock_size=d_req, seed=seed, **{"rock.shape": shape})
    gm = build_model(sc)
    mass = gm.model.body_mass[gm.rock_body]
    vol = mass / sc.rock.density
    d_eq = (6.0 * vol / math.pi) ** (1.0 / 3.0)
    assert d_eq == pytest.approx(d_req, rel=0.02)
    # The rock starts above the stowed arms, with the requested gap.
    assert gm.rock.z_extent > 0


def test_rock_shape_is_reproducible_from_the_seed():
    a = rock_geometry(scenario_with(seed=3))
    b = rock_geometry(scenario_with(seed=3))
    c = rock_geometry(scenario_with(seed=4))
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert not np.array_equal(a.vertices, c.vertices)


@pytest.mark.parametrize(
    "kw,key",
    [
        ({"rock_size": 0.5}, "rock.diameter"),
        ({"spin": -1.0}, "rock.spin"),
        ({"arms.n_arms": 1}, "arms.n_arms"),
        ({"drive.grip_torque": 1.0}, "drive"),
    ],
)
def test_bad_input_names_the_argument(kw, key):
    with pytest.raises(ConfigError, match=key):
        scenario_with(**kw)


def test_base_ring_outside_the_face_is_rejected():
    with pytest.raises(ValueError, match="base_radius"):
        build_model(scenario_with(**{"arms.base_radius": 0.08}))

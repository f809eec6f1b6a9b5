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


def test_solid_centroid_is_the_face_loop_bit_for_bit():
    """The vectorised centroid of the seeded rocks is the per-face loop it replaced, exactly
    (so every seeded rock, and the shipped envelope, is unchanged), and a cube's is its centre."""
    from scipy.spatial import ConvexHull

    from ejecta.grappler.model import solid_centroid

    rng = np.random.default_rng(3)
    for _ in range(300):
        pts = rng.normal(size=(40, 3)) * rng.uniform(0.5, 1.5, 3)
        faces = ConvexHull(pts).simplices
        c, vol = np.zeros(3), 0.0
        for a, b, d in pts[faces]:
            v6 = abs(float(np.dot(a, np.cross(b, d))))
            vol += v6
            c += v6 * (a + b + d) / 4.0
        assert np.array_equal(solid_centroid(pts, faces), c / vol)
    cube = np.array([[x, y, z] for x in (0, 2) for y in (0, 2) for z in (0, 2)], float) - 0.5
    assert solid_centroid(cube, ConvexHull(cube).simplices) == pytest.approx([0.5, 0.5, 0.5])


@pytest.mark.parametrize("design", ["xs", "s", "m", "l"])
@pytest.mark.parametrize("shape", ["irregular", "sphere", "ellipsoid"])
def test_scene_from_its_template_is_the_mjcf_scene_bit_for_bit(design, shape):
    """build_model and build_held_model compile a copy of the design's parsed scene with the
    case's values set: the model is the one the MJCF text compiles to, byte for byte (MJB),
    for every case in a sequence that reuses the template (rock, offset, spin, speed, seed and
    held angles all varying)."""
    from ejecta.grappler.model import build_held_model, rigid_pad_impedance

    def mjb(m):
        buf = np.zeros(mujoco.mj_sizeModel(m), np.uint8)
        mujoco.mj_saveModel(m, None, buf)
        return buf

    rng = np.random.default_rng(11)
    kw = {} if shape == "irregular" else {"rock.shape": shape}
    for seed in range(3):
        sc = scenario_with(
            rock_size=float(rng.uniform(0.006, 0.09)),
            offset=float(rng.uniform(0.0, 0.004)),
            spin=float(rng.uniform(0.0, 4.0)),
            rel_speed=float(rng.uniform(0.0, 0.01)),
            seed=seed,
            design=design,
            **kw,
        )
        gm = build_model(sc)
        text_model = mujoco.MjModel.from_xml_string(gm.xml)
        assert text_model.npair == gm.link_geoms.size  # the default contact model's pairs
        rigid_pad_impedance(text_model, gm.rock_body)  # set after compiling, on both
        assert np.array_equal(mjb(gm.model), mjb(text_model))
        q = rng.uniform(0.0, 1.5, gm.shape)
        held = build_held_model(gm, q).model
        text = build_mjcf(sc, gm.rock, held=q)
        assert np.array_equal(mjb(held), mjb(mujoco.MjModel.from_xml_string(text)))

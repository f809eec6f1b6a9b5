"""Launch model: Poisson rates, bursts, sites, local solar time, launch-velocity frames."""

import math

import numpy as np
import pytest

from ejecta.environment import (
    PRESETS,
    DynamicsConfig,
    SunConfig,
    cone_directions,
    default_body,
    get_preset,
    propagate_launches,
    sample_launches,
)
from ejecta.environment.geometry import local_solar_time_h, subsolar_lon_deg, sun_direction_N
from ejecta.environment.launch import vectors
from ejecta.environment.population import resolve_launch_model


@pytest.fixture(scope="module")
def body():
    return default_body()


def test_poisson_rate_and_burst_mean_recovered(body):
    days = 200
    df = sample_launches("literature", days, 11, body=body)
    model = PRESETS["literature"]
    n_events = df["event_id"].nunique()
    lam = model.event_rate_per_day * days
    assert abs(n_events - lam) < 4 * math.sqrt(lam)
    # burst sizes: floor of a power-law draw on [1, 201) with index 2
    bursts = df.groupby("event_id")["burst_size"].first().to_numpy()
    ks = np.arange(1, 201)
    p = 1 / ks - 1 / (ks + 1)
    p /= p.sum()
    mean, sd = (ks * p).sum(), math.sqrt(((ks - (ks * p).sum()) ** 2 * p).sum())
    assert abs(bursts.mean() - mean) < 5 * sd / math.sqrt(len(bursts))
    # every particle of an event shares its time and site
    g = df.groupby("event_id")
    assert (g["launch_time_s"].nunique() == 1).all() and (g["lat_deg"].nunique() == 1).all()
    assert (g.size() == g["burst_size"].first()).all()


def test_paper_preset_rate_speed_size(body):
    df = sample_launches("paper", 45, 1, body=body)
    assert abs(len(df) / 45 - 26.0) < 4 * math.sqrt(26 * 45) / 45
    v = df["speed_rel_m_s"]
    assert abs(v.mean() - 0.095) < 5 * v.std() / math.sqrt(len(v))
    assert v.min() >= 0.06 and v.max() <= 3.3
    assert df["diameter_m"].between(0.01, 0.10).all()
    assert (df["preset"] == "paper").all()


def test_literature_sites_and_local_solar_time(body):
    df = sample_launches("literature", 60, 2, body=body)
    lst = df["local_solar_time_h"]
    assert lst.min() >= 12 + 44 / 60 - 1e-9 and lst.max() <= 19.0 + 1e-9
    mid = df["lat_deg"].abs().between(30, 75)
    ev = df.groupby("event_id").first()
    assert ev["lat_deg"].abs().between(30, 75).mean() > 0.75
    assert mid.any()
    # LST recomputed from the site's longitude and the Sun at the launch time
    sun = SunConfig()
    again = local_solar_time_h(df["lon_deg"].to_numpy(), df["launch_time_s"].to_numpy(), body, sun)
    assert np.allclose(again, lst, atol=1e-6)


def test_local_solar_time_is_noon_under_the_sun(body):
    sun = SunConfig()
    t = np.array([0.0, 5000.0, 86400.0 * 3])
    lon = subsolar_lon_deg(t, body, sun)
    assert np.allclose(local_solar_time_h(lon, t, body, sun), 12.0)
    # the subsolar direction, rotated into B, has that longitude
    s_B = np.einsum("nji,nj->ni", body.dcm_NB(t), sun_direction_N(t, body, sun))
    assert np.allclose(np.degrees(np.arctan2(s_B[:, 1], s_B[:, 0])), lon, atol=1e-9)
    # one solar day later, the same longitude has the same LST (within the orbital drift)
    day = 2 * math.pi / body.spin_rate
    l0 = local_solar_time_h(0.0, 0.0, body, sun)
    l1 = local_solar_time_h(0.0, day, body, sun)
    assert abs(l1 - l0) < 0.03  # the Sun drifts ~0.2 deg per rotation near perihelion


def test_cone_directions_stay_in_cone():
    rng = np.random.default_rng(5)
    n = rng.normal(size=(5000, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    for law in ("uniform", "cosine"):
        d, th = cone_directions(n, 30.0, law, rng)
        assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
        ang = np.degrees(np.arccos(np.clip(np.sum(d * n, axis=1), -1, 1)))
        assert np.allclose(ang, th, atol=1e-6) and ang.max() <= 30.0 + 1e-9
    # uniform in solid angle: cos(theta) uniform on [cos 30, 1]
    d, th = cone_directions(n, 30.0, "uniform", rng)
    c = np.cos(np.radians(th))
    c0 = math.cos(math.radians(30.0))
    assert abs(c.mean() - 0.5 * (1 + c0)) < 5 * (1 - c0) / math.sqrt(12 * len(c))
    with pytest.raises(ValueError, match="half_angle_deg"):
        cone_directions(n, 95.0, "uniform", rng)


def test_launch_velocity_adds_spin_in_inertial_frame(body):
    df = sample_launches("paper", 2, 3, body=body)
    r_B, v_rel = vectors(df, "r0_B"), vectors(df, "v_rel_B")
    t = df["launch_time_s"].to_numpy()
    r_N, v_N = body.to_inertial(t, r_B, v_rel)
    assert np.allclose(vectors(df, "r0_N"), r_N, atol=1e-9)
    assert np.allclose(vectors(df, "v0_N"), v_N, atol=1e-12)
    # launch points are on the surface, velocities leave it (inside the cone about the normal)
    n_B = vectors(df, "normal_B")
    assert np.all(np.sum(v_rel * n_B, axis=1) > 0)
    assert np.allclose(np.linalg.norm(v_rel, axis=1), df["speed_rel_m_s"])


def test_zero_relative_speed_stays_on_the_surface(body):
    model = resolve_launch_model(
        "paper", {"speed_m_s": {"kind": "fixed", "value": 0.0}, "event_rate_per_day": 20.0}
    )
    df = sample_launches(model, 1, 4, body=body)
    res = propagate_launches(
        df, body, DynamicsConfig(gravity="polyhedron", t_max_s=3600.0), SunConfig(), None
    )
    # at rest on the rotating surface: it never leaves (lands at once where it stood)
    assert (res["outcome"] == "reimpact").all()
    assert res["flight_time_s"].max() < 60.0
    assert res["max_altitude_m"].max() < 0.5
    assert np.allclose(res["land_lat_deg"], df["lat_deg"], atol=0.5)
    dlon = (res["land_lon_deg"] - df["lon_deg"] + 180) % 360 - 180
    assert np.abs(dlon).max() < 0.5


def test_same_seed_same_launches_and_prefix(body):
    a = sample_launches("literature", 3, 9, body=body)
    b = sample_launches("literature", 3, 9, body=body)
    c = sample_launches("literature", 5, 9, body=body)
    d = sample_launches("literature", 3, 10, body=body)
    assert a.equals(b)
    assert a.equals(c.iloc[: len(a)].reset_index(drop=True)) or a.drop(
        columns=["particle_id"]
    ).equals(c.iloc[: len(a)].drop(columns=["particle_id"]).reset_index(drop=True))
    assert not a["speed_rel_m_s"].equals(d["speed_rel_m_s"])


def test_bad_arguments(body):
    with pytest.raises(ValueError, match="days"):
        sample_launches("paper", 0, 1, body=body)
    with pytest.raises(KeyError, match="preset"):
        get_preset("nope")


def test_a_window_without_launches_gives_an_empty_table():
    # Regression: a short window with no Poisson event used to crash in the Sun ephemeris
    # (reduction over an empty epoch array), aborting whole mission campaigns.
    from ejecta.body import Body
    from ejecta.environment import sample_launches

    body = Body.default("bennu")
    sizes = [len(sample_launches("paper", 0.01, s, body=body)) for s in range(40)]
    assert 0 in sizes  # 0.26 expected launches per window: most windows are empty
    assert any(n > 0 for n in sizes)

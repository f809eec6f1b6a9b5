"""Observation model against hand-built geometry: eclipse, occultation, field of view, phase,
detection limit, track length, and the mothership's orbit."""

import math

import numpy as np
import pytest

from ejecta.config import apply_overrides
from ejecta.environment import (
    Camera,
    CameraConfig,
    Mothership,
    ObservationConfig,
    OrbitConfig,
    SunConfig,
    default_body,
    observe,
)
from ejecta.environment.geometry import sun_direction_N
from ejecta.environment.observation import (
    eclipsed,
    in_field_of_view,
    lambert_phase,
    longest_run,
    occulted,
)

S = np.array([1.0, 0.0, 0.0])  # Sun along +x
R = 250.0


def test_eclipse_cylinder():
    pts = np.array(
        [
            [-500.0, 0.0, 0.0],  # straight behind: shadow
            [-500.0, 249.0, 0.0],  # just inside the cylinder
            [-500.0, 251.0, 0.0],  # just outside
            [500.0, 0.0, 0.0],  # day side
            [-10.0, 0.0, 260.0],  # above the terminator, outside the cylinder
        ]
    )
    assert eclipsed(pts, S, R).tolist() == [True, True, False, False, False]


def test_occultation_by_the_body():
    cam = np.array([1000.0, 0.0, 0.0])
    pts = np.array(
        [
            [-1000.0, 0.0, 0.0],  # directly behind the body
            [-1000.0, 600.0, 0.0],  # behind, but the sight line passes beside it
            [500.0, 0.0, 0.0],  # in front of the body
            [0.0, 0.0, 300.0],  # above the limb: line of sight clears it
            [0.0, 0.0, 240.0],  # inside the sphere radius, on the line: hidden
        ]
    )
    assert occulted(cam, pts, R).tolist() == [True, False, False, False, True]


def test_field_of_view_rectangle():
    b = np.array([0.0, 0.0, -1.0])
    up = np.array([0.0, 1.0, 0.0])
    fov = (40.0, 20.0)  # full angles; the horizontal axis is b x up = +x
    th, tv = math.tan(math.radians(20.0)), math.tan(math.radians(10.0))
    d = np.array(
        [
            [0.0, 0.0, -1.0],
            [0.99 * th, 0.0, -1.0],
            [1.01 * th, 0.0, -1.0],
            [0.0, 0.99 * tv, -1.0],
            [0.0, 1.01 * tv, -1.0],
            [0.0, 0.0, 1.0],  # behind the camera
        ]
    )
    assert in_field_of_view(d, b, up, fov).tolist() == [True, True, False, True, False, False]


def test_lambert_phase_function():
    # Russell 1916: Phi(0) = 1, Phi(90 deg) = 1/pi, Phi(180 deg) = 0
    assert lambert_phase(np.array([0.0, math.pi / 2, math.pi])) == pytest.approx(
        [1.0, 1.0 / math.pi, 0.0], abs=1e-15
    )
    a = np.linspace(0, math.pi, 50)
    assert np.all(np.diff(lambert_phase(a)) < 0)


def test_detection_limit_scales_with_range_and_phase():
    cam = Camera(CameraConfig(min_diameter_at_ref_m=0.01, ref_range_m=1000.0))
    assert cam.bright_enough(0.01, 1000.0, 0.0)
    assert not cam.bright_enough(0.0099, 1000.0, 0.0)
    assert cam.bright_enough(0.02, 2000.0, 0.0) and not cam.bright_enough(0.02, 2010.0, 0.0)
    # at 90 deg phase the flux drops by pi: the diameter must grow by sqrt(pi)
    assert cam.bright_enough(0.01 * math.sqrt(math.pi) * 1.001, 1000.0, math.pi / 2)
    assert not cam.bright_enough(0.01 * math.sqrt(math.pi) * 0.999, 1000.0, math.pi / 2)


def test_longest_run():
    m = np.array([[1, 1, 0, 1, 1, 1, 0], [0, 0, 0, 0, 0, 0, 0], [1, 1, 1, 1, 1, 1, 1]], bool)
    assert longest_run(m).tolist() == [3, 0, 7]


def test_mothership_orbit_is_circular_and_faces_the_sun():
    body = default_body()
    sun = SunConfig()
    ship = Mothership(body, OrbitConfig(radius_m=1500.0), sun)
    t = np.linspace(0, 86400.0, 97)
    r = ship.position_N(t)
    assert np.allclose(np.linalg.norm(r, axis=1), 1500.0)
    s = sun_direction_N(t, body, sun)
    # terminator orbit: the position is always perpendicular to the Sun direction
    assert np.abs(np.sum(r * s, axis=1)).max() < 1e-9 * 1500.0
    # period 2 pi sqrt(R^3 / mu)
    period = 2 * math.pi * math.sqrt(1500.0**3 / body.mu)
    r2 = ship.position_N(np.array([0.0, period]))
    s2 = sun_direction_N(np.array([0.0, period]), body, sun)
    drift = math.acos(float(np.clip(s2[0] @ s2[1], -1, 1)))  # the plane follows the Sun
    assert np.linalg.norm(r2[0] - r2[1]) < 1500.0 * (1.5 * drift + 1e-6)
    assert np.linalg.norm(r2[0] - r2[1]) < 1500.0 * 0.05


def test_observe_hand_built_particles():
    """Particles placed by hand relative to the camera: in view and lit, in shadow, hidden."""
    body = default_body()
    sun = SunConfig()
    cfg = ObservationConfig(
        orbit=OrbitConfig(radius_m=1500.0),
        camera=CameraConfig(min_diameter_at_ref_m=0.001, min_track_frames=2),
    )
    t = np.array([0.0, 300.0, 600.0])
    ship = Mothership(body, cfg.orbit, sun)
    r_c = ship.position_N(t)
    s = sun_direction_N(t, body, sun)
    u = r_c / np.linalg.norm(r_c, axis=1, keepdims=True)
    side = np.cross(s, u)
    # 1: beside the body, on the camera's side of the limb, lit (terminator plane, off-centre)
    p1 = 400.0 * side + 0.0 * u
    # 2: directly behind the body as seen from the camera
    p2 = -800.0 * u
    # 3: in the shadow (anti-Sun side, within the shadow cylinder), slightly towards the camera
    p3 = -500.0 * s + 50.0 * u
    traj = np.stack([p1, p2, p3])
    valid = np.ones((3, 3), bool)
    ob = observe(traj, t, valid, np.full(3, 0.05), body, cfg, sun)
    assert ob["in_view"].all()
    assert ob["lit"][0].all() and ob["visible"][0].all()
    assert not ob["visible"][1].any()
    assert not ob["lit"][2].any()
    assert ob["observed"].tolist() == [True, False, False]
    # the same particle, too small to see
    ob2 = observe(traj[:1], t, valid[:1], np.array([1e-5]), body, cfg, sun)
    assert not ob2["observed"][0]
    # a one-frame track is too short
    v1 = np.array([[True, False, False]])
    assert not observe(traj[:1], t, v1, np.array([0.05]), body, cfg, sun)["observed"][0]


def test_monitoring_windows_gate_the_frames():
    """Windows of 3 frames every 10 frames: only those frames image; a track cannot span a
    gap; inconsistent windows are refused with a message that names them."""
    cam = CameraConfig(
        cadence_s=300.0, min_track_frames=2, monitoring_window_s=900.0, monitoring_period_s=3000.0
    )
    t = 300.0 * np.arange(30)
    on = cam.imaging(t)
    assert on.sum() == 9
    np.testing.assert_array_equal(np.flatnonzero(on), [0, 1, 2, 10, 11, 12, 20, 21, 22])
    shifted = apply_overrides(cam, {"monitoring_phase_s": 600.0}).imaging(t)
    np.testing.assert_array_equal(np.flatnonzero(shifted)[:3], [2, 3, 4])
    assert CameraConfig().imaging(t).all()
    # a particle held in view through all 30 frames: its longest track is one window
    body = default_body()
    sun = SunConfig()
    cfg = ObservationConfig(orbit=OrbitConfig(radius_m=1500.0), camera=cam)
    ship = Mothership(body, cfg.orbit, sun)
    r_c = ship.position_N(t)
    s = sun_direction_N(t, body, sun)
    u = r_c / np.linalg.norm(r_c, axis=1, keepdims=True)
    traj = (400.0 * np.cross(s, u))[None]
    ob = observe(traj, t, np.ones((1, 30), bool), np.array([0.05]), body, cfg, sun)
    assert ob["frames_detected"][0] == 9 and ob["longest_track"][0] == 3 and ob["observed"][0]
    with pytest.raises(ValueError, match="give both"):
        CameraConfig(monitoring_window_s=900.0)
    with pytest.raises(ValueError, match="exceeds"):
        CameraConfig(monitoring_window_s=900.0, monitoring_period_s=600.0)
    with pytest.raises(ValueError, match="nothing could be observed"):
        CameraConfig(min_track_frames=6, monitoring_window_s=900.0, monitoring_period_s=3000.0)

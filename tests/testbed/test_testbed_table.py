"""Table design: exact-slope inversion, slope integration, exports, breakdown metrics."""

import numpy as np
import pytest

from ejecta.testbed import (
    TableDesign,
    design_table,
    exact_slope,
    integrate_slope,
    static_acceleration,
    write_stl,
)


def test_inclined_plane_textbook():
    """A frictionless block on an incline of angle theta: a = g sin(theta) cos(theta) along the
    horizontal (textbook result), which is eq. (1) with a constant slope tan(theta)."""
    g = 9.80665
    for theta in np.radians([1.0, 10.0, 30.0, 44.0]):
        s = np.array([[np.tan(theta), 0.0]])
        a = static_acceleration(s, g)[0]
        assert a[0] == pytest.approx(-g * np.sin(theta) * np.cos(theta), rel=1e-12)
        assert exact_slope(np.array([abs(a[0])]), g)[0] == pytest.approx(np.tan(theta), rel=1e-9)


def test_exact_slope_limits():
    g = 9.8
    a = np.array([0.0, 1e-6, 1.0, 4.9, 5.0])
    k = exact_slope(a, g)
    assert k[0] == 0.0
    assert k[1] == pytest.approx(1e-6 / g, rel=1e-6)  # small-slope limit
    assert k[3] == pytest.approx(1.0)  # 45 degrees is the largest attainable
    assert np.isnan(k[4])


def test_integrate_slope_recovers_smooth_surface():
    x = np.linspace(-1, 1, 81)
    X, Y = np.meshgrid(x, x)
    h = 0.01 * (X**2 + 0.5 * X * Y - Y**3)
    sx = 0.01 * (2 * X + 0.5 * Y)
    sy = 0.01 * (0.5 * X - 3 * Y**2)
    rec = integrate_slope(sx, sy, x[1] - x[0])
    rec += h[40, 40] - rec[40, 40]
    assert np.max(np.abs(rec - h)) < 1e-5


def test_point_mass_design_accuracy_and_small_slope_comparison():
    d = design_table(
        "bennu", scale=500, time_scale=4000, size_m=1.6, resolution_m=0.02, machining_m=0.0
    )
    m = d.metrics
    assert m["max_slope_deg"] > 5.0
    assert m["static_rel_err_p95"] < 5e-3
    # The exact-slope design beats the small-slope approximation once slopes are not tiny.
    assert m["small_slope_design_rel_err_p95"] > 2 * m["static_rel_err_p95"]
    assert 0 < m["inside_fraction"] < 0.5


def test_machining_and_clip_reported():
    d = design_table(
        "bennu", scale=500, time_scale=1500, size_m=1.6, resolution_m=0.02, machining_m=2e-5
    )
    assert d.metrics["static_rel_err_p95"] > d.metrics["static_rel_err_p95_before_machining"]
    assert np.allclose(d.h / 2e-5, np.round(d.h / 2e-5))
    c = design_table(
        "bennu", scale=500, time_scale=20000, size_m=1.6, resolution_m=0.02, max_slope_deg=10.0
    )
    assert c.metrics["clipped_fraction"] > 0
    assert c.metrics["max_slope_deg"] <= 10.0 + 1e-9


def test_bad_arguments():
    with pytest.raises(ValueError, match="scale"):
        design_table(scale=-1)
    with pytest.raises(ValueError, match="max_slope_deg"):
        design_table(max_slope_deg=60)
    with pytest.raises(ValueError, match="gravity"):
        design_table(gravity="magic", resolution_m=0.1)


def test_stl_is_watertight(tmp_path):
    x = np.linspace(0, 1, 6)
    y = np.linspace(0, 1, 5)
    h = 0.01 * np.add.outer(y, x)
    p = write_stl(tmp_path / "t.stl", x, y, h, base_m=0.01)
    data = p.read_bytes()
    n = int.from_bytes(data[80:84], "little")
    assert len(data) == 84 + 50 * n
    rec = np.frombuffer(data[84:], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    edges = {}
    for tri in rec["v"]:
        keys = [tuple(np.round(v, 4)) for v in tri]
        for a, b in ((0, 1), (1, 2), (2, 0)):
            e = (keys[a], keys[b])
            edges[e] = edges.get(e, 0) + 1
    # Closed and consistently oriented: every directed edge appears once, its reverse once.
    assert all(c == 1 for c in edges.values())
    assert all((b, a) in edges for (a, b) in edges)


def test_save_load_roundtrip(tmp_path):
    d = design_table("bennu", size_m=1.0, resolution_m=0.05)
    paths = d.save(tmp_path)
    for k in ("npy", "csv", "stl", "json"):
        assert paths[k].is_file()
    back = TableDesign.load(tmp_path)
    np.testing.assert_allclose(back.h, d.h)
    assert back.params == d.params


@pytest.mark.slow
def test_polyhedron_slice_design():
    d = design_table("bennu", gravity="polyhedron", size_m=1.6, resolution_m=0.04)
    assert d.metrics["static_rel_err_p95"] < 0.05
    assert d.params["gravity"] == "polyhedron"

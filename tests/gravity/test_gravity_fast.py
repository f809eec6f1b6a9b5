"""Fast field model (B-spline grid + harmonics) against the exact polyhedron.

The test grid is coarse (h = R_B/16, lower harmonic degrees) so that it precomputes in seconds;
the default resolution is checked by the slow test and benchmarks/bench_gravity.py.
"""

import numpy as np
import pytest
from numba import njit

from ejecta.body import Body
from ejecta.gravity import FastGravity
from ejecta.gravity.fast import cache_key

# The coarse grid keeps the former, wider near-surface windows (kappa 3.5, beta 1.0): at
# h = 17.7 m the default 3.0 / 0.5 gives 1.1e-3 at 30 m (the default h = 7.1 m gives <= 6.5e-4,
# tests/gravity/test_gravity_near_surface.py).
COARSE = {
    "degree": 12,
    "node_degree": 16,
    "r_in": 1.3,
    "r_out": 1.4,
    "poly_radius": 1.2,
    "near_kappa": 3.5,
    "near_beta": 1.0,
}


@pytest.fixture(scope="module")
def body():
    return Body.default("bennu")


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("ejecta_cache")


@pytest.fixture(scope="module")
def fast(body, cache):
    mp = pytest.MonkeyPatch()
    mp.setenv("EJECTA_CACHE_DIR", str(cache))
    h = body.shape.max_radius / 16
    g = FastGravity(body.shape, spacing=h, exact_below=8.0, **COARSE)
    yield g
    mp.undo()


def _surface_offsets(body, rng, n, alt):
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, n)))
    lon = rng.uniform(-180, 180, n)
    r, _, nrm = body.surface_point(lat, lon)
    return r + alt * nrm


def test_error_against_polyhedron(body, fast):
    poly = body.gravity_model("polyhedron")
    rng = np.random.default_rng(30)

    def err(p):
        return fast.error_stats(p, poly)["max"]

    # Within exact_below of the surface the polyhedron itself is used.
    p = _surface_offsets(body, rng, 300, 2.0)
    assert err(p) == 0.0
    # Coarse grid (h = 17.7 m): error bound 3e-3 above 8 m, 1e-3 above 30 m (measured 2.1e-3,
    # 4e-4); harmonics region < 1e-5.
    assert err(_surface_offsets(body, rng, 300, 10.0)) < 3e-3
    assert err(_surface_offsets(body, rng, 300, 30.0)) < 1e-3
    u = rng.normal(size=(300, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    far = u * rng.uniform(1.5, 10.0, 300)[:, None] * body.shape.max_radius
    assert err(far) < 1e-5
    blend = u * rng.uniform(1.2, 1.5, 300)[:, None] * body.shape.max_radius
    assert err(blend) < 1e-3


def test_field_is_conservative(body, fast):
    # a = grad U exactly (B-spline gradient, blended by the gradient of the blend).
    rng = np.random.default_rng(31)
    u = rng.normal(size=(40, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    p = u * rng.uniform(1.05, 1.6, 40)[:, None] * body.shape.max_radius
    # ... and through the exact -> grid hand-over layer (4 to 8 m above the surface here).
    p = np.vstack([p, _surface_offsets(body, rng, 40, 4.5), _surface_offsets(body, rng, 40, 7.0)])
    h = 1e-3
    fd = np.stack(
        [(fast.potential(p + h * e) - fast.potential(p - h * e)) / (2 * h) for e in np.eye(3)],
        axis=1,
    )
    a = fast.acceleration(p)
    np.testing.assert_allclose(a, fd, rtol=1e-5, atol=1e-6 * np.abs(a).max())


def test_hand_over_is_continuous(body, fast):
    rng = np.random.default_rng(34)
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, 50)))
    r, _, n = body.surface_point(lat, rng.uniform(-180, 180, 50))
    for alt in (4.0, 8.0):  # both ends of the blend zone (exact_below = 8 m)
        a_lo = fast.acceleration(r + (alt - 1e-6) * n)
        a_hi = fast.acceleration(r + (alt + 1e-6) * n)
        jump = np.linalg.norm(a_hi - a_lo, axis=1) / np.linalg.norm(a_lo, axis=1)
        assert jump.max() < 1e-6


def test_cache_round_trip(body, fast, cache, monkeypatch):
    monkeypatch.setenv("EJECTA_CACHE_DIR", str(cache))
    assert fast.cache_path.is_file() and fast.cache_path.parent == cache
    again = FastGravity(body.shape, spacing=fast.spacing, exact_below=8.0, **COARSE)
    assert again.from_cache and again.cache_path == fast.cache_path
    np.testing.assert_array_equal(again.kernel_data[0], fast.kernel_data[0])
    key = cache_key(body.shape, body.density, fast.options)
    assert key in fast.cache_path.name
    assert cache_key(body.shape, body.density, {**fast.options, "degree": 10}) != key
    assert cache_key(body.shape, body.density, {**fast.options, "tol": 1e-4}) == key
    assert cache_key(body.shape, 1.01 * body.density, fast.options) != key


@njit(cache=True)
def _kernel_loop(kernel, data, pts):
    out = np.empty_like(pts)
    for i in range(pts.shape[0]):
        kernel(pts[i], data, out[i])
    return out


def test_kernel_convention_in_jitted_code(body, fast):
    rng = np.random.default_rng(32)
    pts = _surface_offsets(body, rng, 50, 15.0)
    np.testing.assert_allclose(
        _kernel_loop(fast.kernel, fast.kernel_data, pts), fast.acceleration(pts), rtol=1e-14
    )
    poly = body.gravity_model("polyhedron")
    np.testing.assert_allclose(
        _kernel_loop(poly.kernel, poly.kernel_data, pts), poly.acceleration(pts), rtol=1e-14
    )


def test_bad_options(body):
    with pytest.raises(ValueError, match="spacing"):
        FastGravity(body.shape, spacing=1000.0, use_cache=False)
    with pytest.raises(ValueError, match="r_in"):
        FastGravity(body.shape, r_in=1.5, r_out=1.4, use_cache=False)


@pytest.mark.slow
def test_default_resolution_meets_1e3_from_surface_to_10_radii(body, tmp_path, monkeypatch):
    monkeypatch.setenv("EJECTA_CACHE_DIR", str(tmp_path))
    fast = body.gravity_model("fast")
    poly = body.gravity_model("polyhedron")
    rng = np.random.default_rng(33)
    worst = 0.0
    for alt in (0.0, 0.5, 1, 2, 4, 6, 10, 20, 50, 100):
        worst = max(worst, fast.error_stats(_surface_offsets(body, rng, 500, alt), poly)["max"])
    u = rng.normal(size=(2000, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    p = u * rng.uniform(1.0, 10.0, 2000)[:, None] * body.shape.max_radius
    worst = max(worst, fast.error_stats(p, poly)["max"])
    assert worst < 1e-3


@pytest.mark.parametrize("n", [40, 177, 300])
def test_locality_order_is_the_stable_argsort_of_the_cell_index(n):
    # O(N) radix sort used to evaluate batches in grid-cell order: it must equal numpy's stable
    # argsort of the row-major cell index, for grids needing two (n <= 256) and three passes,
    # with points beyond the grid (clipped to the edge cells) and repeated cells.
    from ejecta.core.field_grid import locality_order

    rng = np.random.default_rng(n)
    lo = np.array([-3.0, -2.0, -1.0])
    inv_h = 2.0
    p = lo + rng.uniform(-1.0, n / inv_h + 1.0, size=(5000, 3))
    p[::7] = p[3]  # shared cells keep the caller's order
    ijk = np.clip(np.floor((p - lo) * inv_h).astype(np.int64), 0, n - 1)
    ref = np.argsort((ijk[:, 0] * n + ijk[:, 1]) * n + ijk[:, 2], kind="stable")
    np.testing.assert_array_equal(locality_order(p, lo, inv_h, n), ref)

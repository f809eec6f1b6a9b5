"""The default fast field (grid + near-surface facet correction) against the exact polyhedron.

The default-resolution field of the built-in shape is built once per machine (about a minute of
CPU) and cached under ``$EJECTA_CACHE_DIR`` like every fast field; these tests reuse that cache.
The v20 field is checked only when its cache already exists (its build takes several minutes):
``python benchmarks/bench_near_surface.py --shape v20`` builds it.
"""

import numpy as np
import pytest

from ejecta.body import Body
from ejecta.core import near_surface as ns
from ejecta.gravity import FastGravity

ALTITUDES = (0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)


@pytest.fixture(scope="module")
def body():
    return Body.default("bennu")


@pytest.fixture(scope="module")
def fast(body):
    return body.gravity_model("fast")


@pytest.fixture(scope="module")
def poly(body):
    return body.gravity_model("polyhedron")


def _surface_offsets(body, rng, n, alt):
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, n)))
    lon = rng.uniform(-180, 180, n)
    r, _, nrm = body.surface_point(lat, lon)
    return r + alt * nrm


def _worst_by_altitude(body, fast, poly, seed, n):
    rng = np.random.default_rng(seed)
    out = {}
    for alt in ALTITUDES:
        out[alt] = fast.error_stats(_surface_offsets(body, rng, n, alt), poly)["max"]
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    far = u * rng.uniform(1.0, 10.0, n)[:, None] * body.shape.max_radius
    out["1-10 R_B"] = fast.error_stats(far, poly)["max"]
    return out


def test_default_fast_is_the_near_surface_field_without_exact_shell(fast):
    assert fast.options.get("near_field") is not None
    assert fast.options["near_field"]["refine"] > 1.0  # the fine layer is on by default
    assert fast.options["exact_below"] == 0.0
    assert fast.kernel_data[15] == 0.0  # exact_below^2: no exact-polyhedron branch
    assert fast.kernel_data[23].shape[0] > 1  # near-surface cell lists present


def test_builtin_error_below_1e3_from_surface_to_10_radii(body, fast, poly):
    worst = _worst_by_altitude(body, fast, poly, seed=2020, n=400)
    assert max(worst.values()) < 1e-3, worst


def test_inside_the_surface_is_the_interior_field(body, fast, poly):
    # Just below the surface (where impact events locate crossings) the field approximates the
    # exact interior polyhedron field, not a continuation; the surface is the mesh itself.
    rng = np.random.default_rng(2021)
    p = _surface_offsets(body, rng, 300, -0.5)
    assert body.is_inside(p).all()
    assert fast.error_stats(p, poly)["max"] < 1e-3


def test_continuous_through_the_surface_and_window_edges(body, fast):
    rng = np.random.default_rng(2022)
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, 60)))
    r, _, n = body.surface_point(lat, rng.uniform(-180, 180, 60))
    for alt in (0.0, 3.0, 12.0, 25.0):
        a_lo = fast.acceleration(r + (alt - 1e-6) * n)
        a_hi = fast.acceleration(r + (alt + 1e-6) * n)
        jump = np.linalg.norm(a_hi - a_lo, axis=1) / np.linalg.norm(a_lo, axis=1)
        assert jump.max() < 1e-5


def test_field_is_conservative_near_the_surface(body, fast):
    rng = np.random.default_rng(2023)
    p = np.vstack([_surface_offsets(body, rng, 30, alt) for alt in (0.3, 4.0, 15.0)])
    h = 1e-3
    fd = np.stack(
        [(fast.potential(p + h * e) - fast.potential(p - h * e)) / (2 * h) for e in np.eye(3)],
        axis=1,
    )
    a = fast.acceleration(p)
    np.testing.assert_allclose(a, fd, rtol=1e-5, atol=1e-6 * np.abs(a).max())


def _records(shape):
    v = np.ascontiguousarray(shape.vertices, dtype=np.float64)
    f = np.ascontiguousarray(shape.faces, dtype=np.int64)
    fn = np.ascontiguousarray(shape.facet_normals)
    cent, _, emn, elen, quad, area = ns.facet_geometry(v, f, fn)
    ones = np.ones(len(f))
    return cent, fn, ns.pack_facets(v, f, fn, cent, ones, 2.0 * ones, emn, elen, quad, area)


def test_facet_terms_sum_to_the_polyhedron(body, poly):
    _, _, rec = _records(body.shape)
    rng = np.random.default_rng(2024)
    p = np.vstack(
        [
            _surface_offsets(body, rng, 4, 3.0),
            _surface_offsets(body, rng, 4, -3.0),
            2.0 * _surface_offsets(body, rng, 2, 0.0),
        ]
    )
    uu = np.zeros(len(p))
    aa = np.zeros((len(p), 3))
    u = np.empty(len(p))
    g = np.empty((len(p), 3))
    for k in range(len(rec)):
        ns.facet_terms_batch(p, k, rec, u, g)
        uu += u
        aa += g
    a0, u0 = poly.acceleration_potential(p)
    grho = poly.kernel_data[0]
    np.testing.assert_allclose(grho * uu, u0, rtol=1e-12)
    np.testing.assert_allclose(grho * aa, a0, rtol=1e-10, atol=1e-12 * np.abs(a0).max())


def test_facet_term_and_proxy_gradients_match_finite_differences(body):
    cent, fn, rec = _records(body.shape)
    k = 7
    rng = np.random.default_rng(2025)
    p = cent[k] + rng.normal(size=(20, 3)) * 15.0
    g = np.empty(3)
    h = 1e-4
    for q in p:
        for fun, args in (
            (ns.facet_term, ()),
            (ns.proxy_term, (1.0 / 20.0,)),
        ):
            fun(q, k, rec, *args, g)
            fd = [
                (
                    fun(q + h * e, k, rec, *args, np.empty(3))
                    - fun(q - h * e, k, rec, *args, np.empty(3))
                )
                / (2 * h)
                for e in np.eye(3)
            ]
            np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-7 * max(1.0, np.abs(g).max()))
    # Far from the facet the proxy equals the facet term to quadrupole order.
    far = cent[k] + 300.0 * fn[k]
    ue = ns.facet_term(far, k, rec, g)
    up = ns.proxy_term(far, k, rec, 1.0 / 20.0, g)
    assert abs(up / ue - 1.0) < 1e-5


def test_window_lists_match_brute_force():
    rng = np.random.default_rng(2027)
    cent = rng.uniform(-50.0, 50.0, size=(300, 3))
    b = rng.uniform(2.0, 9.0, 300)
    q = rng.uniform(-60.0, 60.0, size=(200, 3))
    start, facets = ns.window_lists(q, 1.5, cent, b)
    d = np.linalg.norm(q[:, None, :] - cent[None, :, :], axis=2)
    for k in range(len(q)):
        want = np.flatnonzero(d[k] < b + 1.5)
        np.testing.assert_array_equal(facets[start[k] : start[k + 1]], want)


def test_morton_order_is_a_permutation_that_keeps_neighbours_close():
    rng = np.random.default_rng(2028)
    p = rng.uniform(0.0, 1.0, size=(4096, 3))
    o = ns.morton_order(p)
    np.testing.assert_array_equal(np.sort(o), np.arange(len(p)))
    step = np.linalg.norm(np.diff(p[o], axis=0), axis=1)
    assert np.median(step) < 0.25 * np.median(np.linalg.norm(np.diff(p, axis=0), axis=1))


def test_fine_layer_vanishes_at_its_box_and_the_field_is_continuous_there(body, fast):
    fcoef, flo, finv = fast.kernel_data[28], fast.kernel_data[29], fast.kernel_data[30]
    assert fcoef.shape[0] > 1 and fcoef.dtype == np.float32
    assert finv == pytest.approx(fast.options["near_field"]["refine"] / fast.spacing)
    for axis in range(3):
        edge = np.take(fcoef, np.r_[0:3, -3:0], axis=axis)
        assert not edge.any()
    assert np.abs(fcoef).max() > 0.0
    # Across each face of the box (the fine spline's support ends there) nothing jumps.
    hi = flo + (np.array(fcoef.shape) - 1) / finv
    rng = np.random.default_rng(2029)
    for axis in range(3):
        for face in (flo[axis], hi[axis]):
            p = rng.uniform(flo, hi, size=(40, 3))
            p[:, axis] = face
            e = np.zeros(3)
            e[axis] = 1e-6
            a_lo, a_hi = fast.acceleration(p - e), fast.acceleration(p + e)
            jump = np.linalg.norm(a_hi - a_lo, axis=1) / np.linalg.norm(a_lo, axis=1)
            assert jump.max() < 1e-7


def test_batch_order_does_not_change_results(body, fast):
    from ejecta.core import field_grid as fg

    rng = np.random.default_rng(2030)
    p = np.vstack([_surface_offsets(body, rng, 400, alt) for alt in (0.0, 3.0)])
    a = fast.acceleration(p)  # evaluated in grid-cell order (>= LOCALITY_SORT_MIN points)
    a0 = np.empty_like(p)
    u0 = np.empty(len(p))
    fg.accel_potential_batch(p, fast.kernel_data, a0, u0)
    np.testing.assert_array_equal(a, a0)
    np.testing.assert_array_equal(fast.potential(p), u0)


def test_bad_near_options(body):
    with pytest.raises(ValueError, match="near_kappa"):
        FastGravity(body.shape, near_kappa=0.1, use_cache=False)
    with pytest.raises(ValueError, match="near_beta"):
        FastGravity(body.shape, near_beta=-1.0, use_cache=False)
    with pytest.raises(ValueError, match="near_field"):
        FastGravity(body.shape, near_field="yes", use_cache=False)
    with pytest.raises(ValueError, match="near_refine"):
        FastGravity(body.shape, near_refine=0.5, use_cache=False)
    with pytest.raises(ValueError, match="near_coarse_kappa"):
        FastGravity(body.shape, near_coarse_kappa=float("nan"), use_cache=False)
    with pytest.raises(ValueError, match="near_gamma"):
        FastGravity(body.shape, near_gamma=-1.0, use_cache=False)


def test_v20_error_below_1e3_when_cached(v20_obj_path):
    body = Body.from_obj(v20_obj_path)
    try:
        fast = FastGravity(body.shape, cache_only=True)
    except FileNotFoundError as exc:
        pytest.skip(f"{exc}; build it with: python benchmarks/bench_near_surface.py --shape v20")
    poly = body.gravity_model("polyhedron")
    worst = _worst_by_altitude(body, fast, poly, seed=2026, n=60)
    assert max(worst.values()) < 1e-3, worst

"""Error-map figures build and report the error they plot (checked against an independent
computation of the same relative errors, on two different models)."""

import re

import numpy as np
from matplotlib.figure import Figure

from ejecta.body import Body
from ejecta.plotting.gravity import error_map, error_profile


def _independent_map_errors(body, model, reference, altitude, n_lat, n_lon):
    """|a - a_ref| / |a_ref| at the cell centres of the map, computed here from scratch."""
    lat_c = -90.0 + (np.arange(n_lat) + 0.5) * 180.0 / n_lat
    lon_c = -180.0 + (np.arange(n_lon) + 0.5) * 360.0 / n_lon
    la, lo = np.meshgrid(lat_c, lon_c, indexing="ij")
    r, _, nrm = body.surface_point(la.ravel(), lo.ravel())
    p = r + altitude * nrm
    a, a0 = model.acceleration(p), reference.acceleration(p)
    return (np.linalg.norm(a - a0, axis=1) / np.linalg.norm(a0, axis=1)).reshape(la.shape)


def test_error_map_plots_the_error_of_the_model_against_the_reference():
    body = Body.default("bennu")
    poly = body.gravity_model("polyhedron")
    pm = body.gravity_model("point_mass")
    n_lat, n_lon, alt = 4, 8, 10.0
    fig = error_map(body, pm, poly, altitude=alt, n_lat=n_lat, n_lon=n_lon)
    assert isinstance(fig, Figure)
    want = _independent_map_errors(body, pm, poly, alt, n_lat, n_lon)
    # A point mass 10 m above a top-shaped body is off by percents: a non-trivial error to plot.
    assert want.max() > 1e-2
    # The title reports the maximum, the mesh holds log10 of every cell's error.
    title = fig.axes[0].get_title()
    m = re.search(r"max ([0-9.e+-]+)$", title)
    assert m is not None, title
    assert float(m.group(1)) == float(f"{want.max():.2e}")
    mesh = fig.axes[0].collections[0].get_array()
    np.testing.assert_allclose(np.asarray(mesh).reshape(n_lat, n_lon), np.log10(want), rtol=1e-9)


def test_error_profile_falls_with_radius():
    body = Body.default("bennu")
    harm = body.gravity_model("harmonics", degree=6)
    poly = body.gravity_model("polyhedron")
    fig = error_profile(body, harm, poly, altitudes=(60.0,), radii=(1.5, 3.0), n=20)
    maxima = fig.axes[1].lines[0].get_ydata()
    assert np.all(maxima > 0) and maxima[0] > maxima[1]  # error falls with radius

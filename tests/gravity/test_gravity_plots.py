"""Error-map figures build and report the error they plot."""

import numpy as np
from matplotlib.figure import Figure

from ejecta.body import Body
from ejecta.plotting.gravity import error_map, error_profile


def test_error_figures():
    body = Body.default("bennu")
    harm = body.gravity_model("harmonics", degree=6)
    poly = body.gravity_model("polyhedron")
    fig = error_map(body, poly, poly, altitude=10.0, n_lat=4, n_lon=8)
    assert isinstance(fig, Figure)
    assert "max 0.00e+00" in fig.axes[0].get_title()
    fig = error_profile(body, harm, poly, altitudes=(60.0,), radii=(1.5, 3.0), n=20)
    maxima = fig.axes[1].lines[0].get_ydata()
    assert np.all(maxima > 0) and maxima[0] > maxima[1]  # error falls with radius

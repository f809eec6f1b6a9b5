"""Figures of gravity-model accuracy (matplotlib, Agg; functions return a Figure)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def _rel_error(model: Any, reference: Any, p: np.ndarray) -> np.ndarray:
    a = model.acceleration(p)
    a0 = reference.acceleration(p)
    return np.linalg.norm(a - a0, axis=1) / np.linalg.norm(a0, axis=1)


def error_map(
    body: Any,
    model: Any,
    reference: Any,
    altitude: float = 5.0,
    n_lat: int = 36,
    n_lon: int = 72,
) -> Figure:
    """Latitude-longitude map of log10 |a - a_ref| / |a_ref| at an altitude above the surface.

    Points are the surface points of :meth:`ejecta.body.Body.surface_point` moved ``altitude``
    [m] along their facet normals.

    Parameters
    ----------
    body : Body
    model, reference : GravityModel
        E.g. ``body.gravity_model("fast")`` and ``body.gravity_model("polyhedron")``.
    altitude : float [m]
    n_lat, n_lon : int
        Map resolution (cell centres).
    """
    lat = np.linspace(-90, 90, n_lat + 1)
    lon = np.linspace(-180, 180, n_lon + 1)
    lc = 0.5 * (lat[1:] + lat[:-1])
    oc = 0.5 * (lon[1:] + lon[:-1])
    la, lo = np.meshgrid(lc, oc, indexing="ij")
    r, _, nrm = body.surface_point(la.ravel(), lo.ravel())
    err = _rel_error(model, reference, r + altitude * nrm).reshape(la.shape)
    fig, ax = plt.subplots(figsize=(8, 4), constrained_layout=True)
    im = ax.pcolormesh(lon, lat, np.log10(np.maximum(err, 1e-16)), cmap="viridis", shading="flat")
    fig.colorbar(im, ax=ax, label="log10 relative acceleration error")
    ax.set_xlabel("east longitude [deg]")
    ax.set_ylabel("latitude [deg]")
    ax.set_title(
        f"{getattr(model, 'name', 'model')} vs {getattr(reference, 'name', 'reference')}"
        f", {altitude:g} m above the surface; max {err.max():.2e}"
    )
    return fig


def error_profile(
    body: Any,
    model: Any,
    reference: Any,
    altitudes: Sequence[float] = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0),
    radii: Sequence[float] = (1.1, 1.3, 1.5, 2.0, 3.0, 5.0, 10.0),
    n: int = 500,
    seed: int = 0,
) -> Figure:
    """Max and median relative acceleration error vs altitude [m] and vs radius [R_B].

    Random surface points (uniform on the sphere of directions) moved along their normals, and
    random points on spheres of the given multiples of the Brillouin radius.
    """
    rng = np.random.default_rng(seed)
    lat = np.degrees(np.arcsin(rng.uniform(-1, 1, n)))
    lon = rng.uniform(-180, 180, n)
    rs, _, nrm = body.surface_point(lat, lon)
    alt_stats = []
    for h in altitudes:
        p = rs + h * nrm
        p = p[~body.is_inside(p)]
        e = _rel_error(model, reference, p)
        alt_stats.append((e.max(), np.median(e)))
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    rad_stats = []
    for f in radii:
        e = _rel_error(model, reference, u * f * body.shape.max_radius)
        rad_stats.append((e.max(), np.median(e)))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for ax, x, st, lab in (
        (
            a1,
            np.maximum(np.asarray(altitudes, float), 0.1),
            alt_stats,
            "altitude [m] (0 shown at 0.1)",
        ),
        (a2, np.asarray(radii, float), rad_stats, "radius [Brillouin radii]"),
    ):
        st = np.maximum(np.asarray(st), 1e-16)
        ax.loglog(x, st[:, 0], "o-", label="max")
        ax.loglog(x, st[:, 1], "s--", label="median")
        ax.axhline(1e-3, color="k", lw=0.8, ls=":", label="1e-3 target")
        ax.set_xlabel(lab)
        ax.set_ylabel("relative acceleration error")
        ax.legend()
    fig.suptitle(f"{getattr(model, 'name', 'model')} vs {getattr(reference, 'name', 'reference')}")
    return fig

"""Exact constant-density polyhedron gravity (Werner & Scheeres 1997, CMDA 65:313)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ejecta.constants import G
from ejecta.core import polyhedron as _k
from ejecta.gravity.base import BatchKernelGravity, as_points, register_gravity_model
from ejecta.shape import Shape


def polyhedron_kernel_data(shape: Shape, density: float | None = None) -> tuple:
    """Kernel data ``(G rho, verts, faces, fnormals, edges, edge_dyads, edge_lengths)``.

    See :mod:`ejecta.core.polyhedron` for the layout.
    """
    rho = shape.density if density is None else float(density)
    edges, edge_faces = shape.edges
    fn = np.ascontiguousarray(shape.facet_normals)
    ed = _k.edge_dyads(shape.vertices, shape.faces, fn, edges, edge_faces)
    verts = np.ascontiguousarray(shape.vertices, dtype=np.float64)
    faces = np.ascontiguousarray(shape.faces, dtype=np.int64)
    elen = np.linalg.norm(verts[edges[:, 1]] - verts[edges[:, 0]], axis=1)
    return (G * rho, verts, faces, fn, np.ascontiguousarray(edges), ed, elen)


class PolyhedronGravity(BatchKernelGravity):
    """Exact gravity of a constant-density polyhedron, valid inside and outside the body.

    Potential, acceleration, gravity-gradient tensor and Laplacian from Werner & Scheeres
    (1997), eqs. (12)-(16), evaluated in numba in parallel over points. The Laplacian
    ``-G rho sum_f w_f`` is 0 outside and ``-4 pi G rho`` inside, which also tells inside from
    outside. Cost is O(F) per point (~F + E + V terms).

    Parameters
    ----------
    shape : Shape
        Closed outward mesh in body-fixed metres.
    density : float, optional
        [kg/m^3]; default ``shape.density``.
    """

    batch_kernel = staticmethod(_k.accel_potential_batch)

    name = "polyhedron"

    def __init__(self, shape: Shape, density: float | None = None) -> None:
        self.shape = shape
        self.density = shape.density if density is None else float(density)
        if not (np.isfinite(self.density) and self.density > 0):
            raise ValueError(f"density must be positive [kg/m^3], got {density!r}")
        self.mu = G * self.density * shape.volume
        self.kernel = _k.accel_into
        self.potential_kernel = _k.potential_at
        self.kernel_data = polyhedron_kernel_data(shape, self.density)

    def field(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(U (N,), a (N,3), gradient tensor grad grad U (N,3,3) [1/s^2])``."""
        p = as_points(points)
        a = np.empty_like(p)
        g = np.empty((len(p), 3, 3))
        u = np.empty(len(p))
        _k.field_batch(p, self.kernel_data, a, g, u)
        return u, a, g

    def gradient_tensor(self, points: np.ndarray) -> np.ndarray:
        """Gravity-gradient tensor grad grad U (N, 3, 3) [1/s^2]."""
        return self.field(points)[2]

    def laplacian(self, points: np.ndarray) -> np.ndarray:
        """Laplacian of U (N,) [1/s^2]: 0 outside, -4 pi G rho inside, -2 pi G rho on a face."""
        p = as_points(points)
        s = _k.solid_angle_batch(p, self.shape.vertices, self.shape.faces)
        return -(G * self.density) * s

    def __repr__(self) -> str:
        return f"PolyhedronGravity({self.shape.n_faces} facets, mu={self.mu:.6g} m^3/s^2)"


@register_gravity_model("polyhedron")
def _make_polyhedron(body: Any, **options: Any) -> PolyhedronGravity:
    allowed = {"density"}
    if set(options) - allowed:
        raise TypeError(f"polyhedron options are {sorted(allowed)}, got {sorted(options)}")
    return PolyhedronGravity(body.shape, **options)

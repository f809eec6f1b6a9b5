"""Exterior spherical-harmonic gravity with coefficients computed from the shape."""

from __future__ import annotations

from typing import Any

import numpy as np

from ejecta.constants import G
from ejecta.core import harmonics as _k
from ejecta.gravity.base import BatchKernelGravity, as_points, register_gravity_model
from ejecta.shape import Shape

#: Largest supported degree (unnormalised recursions stay well inside float64 range).
MAX_DEGREE = 60


class HarmonicsGravity(BatchKernelGravity):
    """Spherical-harmonic expansion of a constant-density polyhedron's exterior field.

    Coefficients are integrated exactly over the polyhedron's tetrahedra (see
    :mod:`ejecta.core.harmonics`); the field uses Cunningham's Cartesian recursions (Montenbruck &
    Gill 2000, sec. 3.2). The series converges only outside the Brillouin sphere
    (``shape.max_radius``); :meth:`acceleration` and :meth:`potential` reject points inside it
    (the numba kernels do not check: they are for integrators that already know where they are).

    Parameters
    ----------
    shape : Shape
        Constant-density shape, body-fixed, centred on its centre of mass.
    degree : int
        Maximum degree and order N, 0 <= N <= 60 (default 8).
    r_ref : float, optional
        Reference radius [m]; default the volume-equivalent radius. Only scales the coefficients.
    density : float, optional
        [kg/m^3]; default ``shape.density``.

    Attributes
    ----------
    C, S : (N+1, N+1) ndarray
        Unnormalised coefficients (C[0, 0] = 1).
    C_bar, S_bar : (N+1, N+1) ndarray
        Fully normalised coefficients (Kaula 1966).
    """

    batch_kernel = staticmethod(_k.accel_potential_batch)

    name = "harmonics"

    def __init__(
        self,
        shape: Shape,
        degree: int = 8,
        r_ref: float | None = None,
        density: float | None = None,
    ) -> None:
        if not (isinstance(degree, int | np.integer) and 0 <= degree <= MAX_DEGREE):
            raise ValueError(f"degree must be an int in [0, {MAX_DEGREE}], got {degree!r}")
        self.shape = shape
        self.degree = int(degree)
        self.r_ref = float(shape.radius_vol_eq if r_ref is None else r_ref)
        if not (np.isfinite(self.r_ref) and self.r_ref > 0):
            raise ValueError(f"r_ref must be positive [m], got {r_ref!r}")
        self.density = shape.density if density is None else float(density)
        if not (np.isfinite(self.density) and self.density > 0):
            raise ValueError(f"density must be positive [kg/m^3], got {density!r}")
        self.mu = G * self.density * shape.volume
        self.C, self.S = _k.polyhedron_coefficients(
            shape.vertices, shape.faces, self.degree, self.r_ref
        )
        norm = _k.normalisation(self.degree)
        self.C_bar = self.C / norm
        self.S_bar = self.S / norm
        self.brillouin_radius = shape.max_radius
        self.kernel = _k.accel_into
        self.potential_kernel = _k.potential_at
        self.kernel_data = (self.mu, self.r_ref, self.C, self.S)

    def _points(self, points: Any) -> np.ndarray:
        """Validated points [m], all outside the Brillouin sphere (where the series converges)."""
        p = as_points(points)
        r = np.linalg.norm(p, axis=1)
        if np.any(r < self.brillouin_radius):
            k = int(np.argmin(r))
            raise ValueError(
                "harmonics diverge inside the Brillouin sphere "
                f"(r < {self.brillouin_radius:.1f} m); point {k} has r = {r[k]:.1f} m: "
                "use the 'polyhedron' or 'fast' model there"
            )
        return p

    def __repr__(self) -> str:
        return f"HarmonicsGravity(degree {self.degree}, r_ref {self.r_ref:.2f} m, mu={self.mu:.6g})"


@register_gravity_model("harmonics")
def _make_harmonics(body: Any, **options: Any) -> HarmonicsGravity:
    allowed = {"degree", "r_ref", "density"}
    if set(options) - allowed:
        raise TypeError(f"harmonics options are {sorted(allowed)}, got {sorted(options)}")
    return HarmonicsGravity(body.shape, **options)

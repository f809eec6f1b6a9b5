"""The gravity-model interface and registry."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

import numpy as np

#: name -> factory ``f(body, **options) -> GravityModel``; filled by ``register_gravity_model``.
GRAVITY_MODELS: dict[str, Callable[..., GravityModel]] = {}


def register_gravity_model(name: str) -> Callable[[Callable[..., GravityModel]], Callable]:
    """Class/function decorator adding a gravity-model factory to ``GRAVITY_MODELS``."""

    def deco(factory: Callable[..., GravityModel]) -> Callable[..., GravityModel]:
        GRAVITY_MODELS[name] = factory
        return factory

    return deco


def as_points(points: Any) -> np.ndarray:
    """Validate positions: an (N, 3) or (3,) finite float64 array [m] -> (N, 3)."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1:
        p = p.reshape(1, -1)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3) or (3,), got {np.shape(points)}")
    if not np.all(np.isfinite(p)):
        raise ValueError("points contain NaN or infinite values")
    return np.ascontiguousarray(p)


class GravityModel(ABC):
    """A gravity field in body-fixed axes.

    Attributes
    ----------
    name : str
        Registry name.
    mu : float
        Gravitational parameter of the body [m^3/s^2].
    kernel : numba dispatcher
        ``accel_into(r, data, out)``, see :mod:`ejecta.core`.
    potential_kernel : numba dispatcher
        ``potential_at(r, data) -> float``.
    kernel_data : tuple
        The ``data`` argument of both kernels.
    """

    name: str = "abstract"
    mu: float
    kernel: Any
    potential_kernel: Any
    kernel_data: tuple

    @abstractmethod
    def acceleration(self, points: np.ndarray) -> np.ndarray:
        """Accelerations at (N, 3) body-fixed positions [m] -> (N, 3) [m/s^2]."""

    @abstractmethod
    def potential(self, points: np.ndarray) -> np.ndarray:
        """Potential U (a = grad U) at (N, 3) positions [m] -> (N,) [m^2/s^2]."""

    def __repr__(self) -> str:
        return f"{type(self).__name__}(mu={self.mu:.6g} m^3/s^2)"


class BatchKernelGravity(GravityModel):
    """A gravity model evaluated over many points by one jitted batch kernel.

    Subclasses set ``batch_kernel`` to their core module's
    ``accel_potential_batch(points (N,3), data, a_out (N,3), u_out (N,))`` (as a
    ``staticmethod``) and may override :meth:`_points` to validate positions further (e.g. a
    domain of validity). ``acceleration`` and ``potential`` are the two halves of one call.
    """

    batch_kernel: Any

    def _points(self, points: Any) -> np.ndarray:
        """Validated (N, 3) float64 body-fixed positions [m]; see :func:`as_points`."""
        return as_points(points)

    def acceleration_potential(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(a (N,3) [m/s^2], U (N,) [m^2/s^2])`` at (N, 3) body-fixed points [m]."""
        p = self._points(points)
        a = np.empty_like(p)
        u = np.empty(len(p))
        self.batch_kernel(p, self.kernel_data, a, u)
        return a, u

    def acceleration(self, points: np.ndarray) -> np.ndarray:
        """Accelerations (N, 3) [m/s^2] at (N, 3) body-fixed points [m]."""
        return self.acceleration_potential(points)[0]

    def potential(self, points: np.ndarray) -> np.ndarray:
        """Potential U (a = grad U, U > 0) (N,) [m^2/s^2] at (N, 3) body-fixed points [m]."""
        return self.acceleration_potential(points)[1]

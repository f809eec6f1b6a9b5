"""Stand-in bodies for the dynamics tests: an icosphere with point-mass gravity.

They need only what ``ejecta.dynamics`` uses of a Body (mu, spin, shape, gravity_model, constants),
so the propagation tests do not depend on the gravity room's models.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from ejecta.constants import BENNU
from ejecta.gravity import PointMassGravity


def icosphere(radius: float, level: int) -> tuple[np.ndarray, np.ndarray]:
    """Closed, outward CCW icosphere with 20 * 4**level facets."""
    p = (1.0 + 5.0**0.5) / 2.0
    v = [(-1, p, 0), (1, p, 0), (-1, -p, 0), (1, -p, 0), (0, -1, p), (0, 1, p),
         (0, -1, -p), (0, 1, -p), (p, 0, -1), (p, 0, 1), (-p, 0, -1), (-p, 0, 1)]  # fmt: skip
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]  # fmt: skip
    verts = [np.array(x, float) / np.linalg.norm(x) for x in v]
    faces = list(f)
    for _ in range(level):
        cache: dict = {}

        def mid(a: int, b: int, cache: dict = cache) -> int:
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return radius * np.array(verts), np.array(faces, dtype=np.int64)


@dataclass
class StandInShape:
    vertices: np.ndarray
    faces: np.ndarray

    @property
    def max_radius(self) -> float:
        return float(np.linalg.norm(self.vertices, axis=1).max())

    @property
    def min_radius(self) -> float:
        return float(np.linalg.norm(self.vertices, axis=1).min())

    @property
    def facet_normals(self) -> np.ndarray:
        v = self.vertices[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        return n / np.linalg.norm(n, axis=1)[:, None]

    @property
    def facet_centers(self) -> np.ndarray:
        return self.vertices[self.faces].mean(axis=1)


@dataclass
class StandInBody:
    """A sphere-like Bennu: Bennu's GM and spin, an icosphere surface, point-mass gravity."""

    shape: StandInShape
    mu: float = BENNU.gm
    spin_rate: float = BENNU.spin_rate
    spin_accel: float = 0.0
    constants: object = BENNU
    name: str = "standin"
    _models: dict = field(default_factory=dict)

    def gravity_model(self, name: str = "point_mass"):
        if name != "point_mass":
            raise KeyError(f"stand-in body has only point_mass gravity, not {name!r}")
        if name not in self._models:
            self._models[name] = PointMassGravity(self.mu)
        return self._models[name]


@pytest.fixture(scope="session")
def sphere_body() -> StandInBody:
    v, f = icosphere(245.0, 3)
    return StandInBody(StandInShape(v, f))


@pytest.fixture(scope="session")
def still_body() -> StandInBody:
    """Same, not spinning (for closed-form radial drops)."""
    v, f = icosphere(245.0, 3)
    return StandInBody(StandInShape(v, f), spin_rate=0.0)

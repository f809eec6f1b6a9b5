"""A small body: shape, constant-density gravity models, uniform spin and surface queries.

Frames (see :mod:`ejecta.constants`): ``B`` is body-fixed (origin at the constant-density centre
of mass, z along the IAU positive pole); ``N`` is inertial, coincident with ``B`` at t = 0 and
related by a rotation about z through ``theta(t) = w t + 0.5 wdot t^2``.

Example
-------
>>> from ejecta.body import Body
>>> body = Body.default("bennu")               # synthetic top shape, cited constants
>>> g = body.gravity_model("polyhedron")
>>> a = g.acceleration([[300.0, 0.0, 0.0]])    # body-fixed [m] -> [m/s^2]
"""

from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np

from ejecta.config import UnknownNameError
from ejecta.constants import BodyConstants, G, get_body_constants
from ejecta.core import polyhedron as _poly
from ejecta.core.rotation import rot_z_matrix, rotate_z
from ejecta.gravity.base import GRAVITY_MODELS, GravityModel, as_points
from ejecta.shape import Shape, synthetic_top_shape

__all__ = ["Body", "Shape"]


def _as_time(t: Any) -> np.ndarray:
    tt = np.asarray(t, dtype=np.float64)
    if not np.all(np.isfinite(tt)):
        raise ValueError("t contains NaN or infinite values")
    return tt


#: Origins of the body-fixed frame that :meth:`Body.from_obj` offers.
BODY_FRAMES = ("com", "file")


class Body:
    """A rigid, uniformly rotating, constant-density small body.

    Parameters
    ----------
    shape : Shape
        Closed outward mesh in body-fixed metres, recentred on its centre of mass.
    constants : BodyConstants
        Cited constants (spin period, pole, ...). ``mu`` is *not* taken from them: it is
        ``G * density * volume`` of the shape, so that all gravity models of one body agree.
    name : str, optional
        Defaults to ``constants.name``.
    spin_rate : float, optional
        Spin rate about +z_B [rad/s]; default ``constants.spin_rate``.
    spin_accel : float
        Spin acceleration [rad/s^2] (YORP); default 0 (uniform spin, so the Jacobi integral is
        conserved in the rotating frame). Pass ``constants.spin_accel`` to include spin-up.
    """

    def __init__(
        self,
        shape: Shape,
        constants: BodyConstants,
        *,
        name: str | None = None,
        spin_rate: float | None = None,
        spin_accel: float = 0.0,
    ) -> None:
        if not isinstance(shape, Shape):
            raise TypeError(f"shape must be a Shape, got {type(shape).__name__}")
        if not isinstance(constants, BodyConstants):
            raise TypeError(f"constants must be a BodyConstants, got {type(constants).__name__}")
        w = constants.spin_rate if spin_rate is None else float(spin_rate)
        if not math.isfinite(w):
            raise ValueError(f"spin_rate must be finite [rad/s], got {spin_rate!r}")
        if not math.isfinite(spin_accel):
            raise ValueError(f"spin_accel must be finite [rad/s^2], got {spin_accel!r}")
        self.shape = shape
        self.constants = constants
        self.name = constants.name if name is None else name
        self.spin_rate = w
        self.spin_accel = float(spin_accel)
        self._models: dict[Any, GravityModel] = {}
        self._poly_kernel_data: tuple | None = None

    # -- constructors -------------------------------------------------------------------------

    @classmethod
    def from_obj(
        cls,
        path: str | Path,
        units: str = "km",
        density: float | None = None,
        constants: BodyConstants | str | None = None,
        *,
        spin_accel: float = 0.0,
        frame: str = "com",
    ) -> Body:
        """Body from a Wavefront OBJ shape model.

        Parameters
        ----------
        path : str or Path
            OBJ file (triangles, outward CCW). Unused vertices are dropped; the mesh is checked
            (closed, consistently oriented, outward).
        frame : {"com", "file"}
            Origin of the body-fixed frame B. ``"com"`` (default): the constant-density centre
            of mass, so the body spins about its centre of mass; a point given in the file's
            coordinates is ``r_B = r_file - body.shape.com_offset`` (for the OSIRIS-REx v20
            shape and its SPICE frame the offset is ~1.6 m). ``"file"``: the file's own origin
            (the SPICE body-fixed frame), with ``com_offset`` zero; the centre of mass then
            sits off the origin and the spin axis passes through the file's origin.
        units : {"km", "m"}
            Length unit of the file's vertices.
        density : float, optional
            Bulk density [kg/m^3]; default ``constants.density``.
        constants : BodyConstants or str, optional
            The body's cited constants (or a registry name); default Bennu's.
        spin_accel : float
            Spin acceleration [rad/s^2], default 0.
        """
        c = _resolve_constants(constants)
        rho = c.density if density is None else density
        if frame not in BODY_FRAMES:
            raise ValueError(f"frame must be one of {BODY_FRAMES}, got {frame!r}")
        shape = Shape.from_obj(path, units=units, density=rho, recenter=frame == "com")
        return cls(shape, c, spin_accel=spin_accel)

    @classmethod
    def default(cls, name: str = "bennu", *, subdivisions: int = 16) -> Body:
        """Built-in body: a synthetic top-shaped polyhedron with the body's cited extents and
        volume (see :func:`ejecta.shape.synthetic_top_shape`) and its cited density and spin.

        Cached: repeated calls return the same object. Use :meth:`from_obj` for a real shape
        model, e.g. the OSIRIS-REx SPC v20 Bennu shape (vertices in km).

        Parameters
        ----------
        name : str
            A body in :data:`ejecta.constants.BODIES`.
        subdivisions : int
            Octahedron subdivisions n (8 n^2 facets; default 16 -> 2048 facets).
        """
        return _default_body(name.strip().lower(), subdivisions)

    # -- mass ----------------------------------------------------------------------------------

    @property
    def density(self) -> float:
        """Bulk density [kg/m^3]."""
        return self.shape.density

    @property
    def mass(self) -> float:
        """Mass of the constant-density shape [kg]."""
        return self.shape.mass

    @property
    def mu(self) -> float:
        """G * mass [m^3/s^2] of the constant-density shape."""
        return G * self.shape.mass

    # -- rotation ------------------------------------------------------------------------------

    def rotation_angle(self, t: Any) -> np.ndarray | float:
        """theta(t) = w t + 0.5 wdot t^2 [rad] at time(s) t [s] since the epoch where N = B."""
        tt = _as_time(t)
        th = self.spin_rate * tt + 0.5 * self.spin_accel * tt * tt
        return float(th) if th.ndim == 0 else th

    def spin_rate_at(self, t: Any) -> np.ndarray | float:
        """Instantaneous spin rate w + wdot t [rad/s]."""
        tt = _as_time(t)
        w = self.spin_rate + self.spin_accel * tt
        return float(w) if w.ndim == 0 else w

    def dcm_NB(self, t: Any) -> np.ndarray:  # noqa: N802 (frame names are upper case)
        """Direction-cosine matrix C_NB(t), r_N = C_NB r_B: (3, 3) for scalar t, (T, 3, 3)."""
        return rot_z_matrix(self.rotation_angle(t))

    def _rotate(self, t: Any, r: np.ndarray, sign: float) -> np.ndarray:
        th = sign * np.asarray(self.rotation_angle(t))
        if th.ndim == 1 and r.ndim == 2 and len(th) != len(r):
            raise ValueError(f"t has {len(th)} entries but there are {len(r)} vectors")
        return rotate_z(th, r)

    def to_inertial(
        self, t: Any, r_B: Any, v_B: Any = None
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Body-fixed -> inertial: r_N = C r_B; v_N = C (v_B + w x r_B).

        Parameters
        ----------
        t : float or (N,) array [s]
        r_B : (3,) or (N, 3) [m]
        v_B : (3,) or (N, 3) [m/s], optional
            Velocity relative to the rotating frame.
        """
        r = np.asarray(r_B, dtype=np.float64)
        r_N = self._rotate(t, r, 1.0)
        if v_B is None:
            return r_N
        v = np.asarray(v_B, dtype=np.float64)
        w = np.asarray(self.spin_rate_at(t))
        v_in_B = np.array(np.broadcast_to(v, np.broadcast_shapes(v.shape, r.shape)))
        v_in_B[..., 0] -= w * r[..., 1]
        v_in_B[..., 1] += w * r[..., 0]
        return r_N, self._rotate(t, v_in_B, 1.0)

    def to_body_fixed(
        self, t: Any, r_N: Any, v_N: Any = None
    ) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Inertial -> body-fixed: r_B = C^T r_N; v_B = C^T v_N - w x r_B."""
        r = np.asarray(r_N, dtype=np.float64)
        r_B = self._rotate(t, r, -1.0)
        if v_N is None:
            return r_B
        v_B = self._rotate(t, np.asarray(v_N, dtype=np.float64), -1.0)
        w = np.asarray(self.spin_rate_at(t))
        v_B = np.array(np.broadcast_to(v_B, np.broadcast_shapes(v_B.shape, r_B.shape)))
        v_B[..., 0] += w * r_B[..., 1]
        v_B[..., 1] -= w * r_B[..., 0]
        return r_B, v_B

    # -- gravity -------------------------------------------------------------------------------

    def gravity_model(self, name: str = "polyhedron", **options: Any) -> GravityModel:
        """The gravity model ``name`` from :data:`ejecta.gravity.GRAVITY_MODELS` (cached).

        Parameters
        ----------
        name : str
            ``"point_mass"``, ``"polyhedron"``, ``"harmonics"`` or ``"fast"``.
        **options
            Passed to the model's factory (e.g. ``degree=`` for harmonics).
        """
        # Import here so that registering the models never depends on import order.
        import ejecta.gravity  # noqa: F401

        if name not in GRAVITY_MODELS:
            raise UnknownNameError(
                f"unknown gravity model {name!r}; known: {sorted(GRAVITY_MODELS)}"
            )
        key = (name, tuple(sorted((k, repr(v)) for k, v in options.items())))
        if key not in self._models:
            self._models[key] = GRAVITY_MODELS[name](self, **options)
        return self._models[key]

    # -- surface -------------------------------------------------------------------------------

    def surface_point(
        self, lat_deg: Any, lon_deg: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Surface point hit by the ray from the origin at planetocentric latitude/longitude.

        Where a ray crosses the surface more than once (overhangs), the outermost hit is taken.

        Parameters
        ----------
        lat_deg : float or array, in [-90, 90]
        lon_deg : float or array (east longitude, any range)

        Returns
        -------
        r_B : (N, 3) [m], facet : (N,) int64, normal_B : (N, 3) outward unit facet normals
        """
        lat = np.atleast_1d(np.asarray(lat_deg, dtype=np.float64))
        lon = np.atleast_1d(np.asarray(lon_deg, dtype=np.float64))
        lat, lon = np.broadcast_arrays(lat, lon)
        lat, lon = lat.reshape(-1), lon.reshape(-1)
        if not (np.all(np.isfinite(lat)) and np.all(np.isfinite(lon))):
            raise ValueError("lat_deg and lon_deg must be finite")
        if np.any(np.abs(lat) > 90.0):
            raise ValueError("lat_deg must lie in [-90, 90]")
        la, lo = np.radians(lat), np.radians(lon)
        d = np.ascontiguousarray(
            np.stack([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)], axis=1)
        )
        t = np.empty(len(d))
        facet = np.empty(len(d), dtype=np.int64)
        _poly.ray_cast_batch(d, self.shape.vertices, self.shape.faces, t, facet)
        if np.any(facet < 0):  # cannot happen for a closed mesh around the origin
            raise RuntimeError("ray from the origin missed the surface (is the origin inside?)")
        return d * t[:, None], facet, self.shape.facet_normals[facet]

    @staticmethod
    def lat_lon(points_B: Any) -> tuple[np.ndarray, np.ndarray]:
        """Planetocentric latitude and east longitude (-180, 180] [deg] of body-fixed points."""
        p = as_points(points_B)
        rho = np.hypot(p[:, 0], p[:, 1])
        return np.degrees(np.arctan2(p[:, 2], rho)), np.degrees(np.arctan2(p[:, 1], p[:, 0]))

    def is_inside(self, points_B: Any) -> np.ndarray:
        """True where a body-fixed point [m] lies inside the polyhedron (solid-angle test).

        Uses the sum of facet solid angles (4 pi inside, 0 outside; W&S 1997 eq. 16); points
        outside the Brillouin sphere are classified without evaluating it.
        """
        p = as_points(points_B)
        out = np.zeros(len(p), dtype=bool)
        near = np.einsum("ij,ij->i", p, p) <= self.shape.max_radius**2 * (1.0 + 1e-12)
        if np.any(near):
            s = _poly.solid_angle_batch(
                np.ascontiguousarray(p[near]), self.shape.vertices, self.shape.faces
            )
            out[near] = s > 2.0 * np.pi
        return out

    def __repr__(self) -> str:
        return (
            f"Body({self.name!r}, mu={self.mu:.5g} m^3/s^2, density={self.density:g} kg/m^3, "
            f"{self.shape.n_faces} facets, spin period {2 * math.pi / self.spin_rate / 3600:.4f} h)"
        )


def _resolve_constants(constants: BodyConstants | str | None) -> BodyConstants:
    if constants is None:
        return get_body_constants("bennu")
    if isinstance(constants, str):
        return get_body_constants(constants)
    if isinstance(constants, BodyConstants):
        return constants
    raise TypeError(f"constants must be a BodyConstants, a body name or None, got {constants!r}")


@functools.lru_cache(maxsize=16)
def _default_body(name: str, subdivisions: int) -> Body:
    c = get_body_constants(name)
    shape = synthetic_top_shape(
        c.dimensions, c.volume, c.density, subdivisions=subdivisions, name=f"{c.name}_synthetic_top"
    )
    return Body(shape, c)

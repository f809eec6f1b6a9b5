"""Thruster-set model: positions, thrust directions, limits, bus geometry and plume constraint.

Convention (paper, Section "Thruster Configuration Optimizations", eq. for ``T``): thruster i at
``r_i`` (body frame, origin at the centre of mass) pushes the bus along the unit vector ``u_i``
with thrust ``F_i in [0, F_max,i]``; its exhaust leaves along ``-u_i``. The wrench matrix
``T = [u_i ; r_i x u_i]`` maps thrusts [N] to body force [N] and torque [N m].

Normalised analysis uses ``A = (F_max,i / F_ref) [u_i ; (r_i x u_i) / R]`` with thrust fractions in
[0, 1], where ``F_ref = max_i F_max,i`` (one thruster's maximum) and ``R`` the bus radius, so force
is in units of ``F_ref`` and torque in units of ``F_ref R``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ejecta.config import UnknownNameError
from ejecta.core.thrusters import layout_columns

BUS_SHAPES = ("sphere", "box")


@dataclass(frozen=True)
class ThrusterSet:
    """A rigid set of unilateral thrusters on a bus.

    Parameters
    ----------
    positions : (N, 3) array_like [m]
        Thruster locations in the body frame (origin at the centre of mass).
    directions : (N, 3) array_like
        Direction of the force each thruster applies on the bus (normalised on construction).
    max_thrust : float or (N,) array_like [N]
        Maximum thrust of each thruster.
    bus_radius : float [m]
        Torque scale ``R``; the sphere radius for a spherical bus.
    min_impulse_bit : float or (N,) array_like [N s]
        Smallest impulse a valve can deliver (0 = ideal throttling).
    bus : {"sphere", "box"}
        Bus geometry for the plume constraint.
    box_size : (3,) [m], optional
        Edge lengths of a box bus (CubeSat: 0.1 x 0.1 x 0.34 for 3U).
    plume_half_angle_deg : float [deg]
        Half-angle of the exhaust cone that must clear the bus (0: the exhaust axis must not point
        into the bus; tangent exhaust is allowed).
    name : str
    """

    positions: np.ndarray
    directions: np.ndarray
    max_thrust: np.ndarray
    bus_radius: float
    min_impulse_bit: np.ndarray = field(default_factory=lambda: np.zeros(0))
    bus: str = "sphere"
    box_size: tuple[float, float, float] | None = None
    plume_half_angle_deg: float = 0.0
    name: str = "layout"

    def __post_init__(self) -> None:
        pos = np.atleast_2d(np.asarray(self.positions, dtype=float))
        dirs = np.atleast_2d(np.asarray(self.directions, dtype=float))
        if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] < 1:
            raise ValueError(f"positions must be an (N, 3) array with N >= 1, got {pos.shape}")
        if dirs.shape != pos.shape:
            raise ValueError(
                f"directions must have the shape of positions {pos.shape}, got {dirs.shape}"
            )
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(dirs))):
            raise ValueError("positions and directions must be finite")
        norms = np.linalg.norm(dirs, axis=1)
        if np.any(norms < 1e-12):
            raise ValueError(f"directions must be non-zero; rows {np.where(norms < 1e-12)[0]}")
        dirs = dirs / norms[:, None]
        n = pos.shape[0]
        fmax = np.broadcast_to(np.asarray(self.max_thrust, dtype=float), (n,)).copy()
        if np.any(~np.isfinite(fmax)) or np.any(fmax <= 0.0):
            raise ValueError(f"max_thrust must be finite and > 0 N, got {fmax}")
        mib_in = np.asarray(self.min_impulse_bit, dtype=float)
        mib = np.zeros(n) if mib_in.size == 0 else np.broadcast_to(mib_in, (n,)).copy()
        if np.any(mib < 0.0) or np.any(~np.isfinite(mib)):
            raise ValueError(f"min_impulse_bit must be finite and >= 0 N s, got {mib}")
        if not (np.isfinite(self.bus_radius) and self.bus_radius > 0.0):
            raise ValueError(f"bus_radius must be > 0 m, got {self.bus_radius}")
        if self.bus not in BUS_SHAPES:
            raise ValueError(f"bus must be one of {BUS_SHAPES}, got {self.bus!r}")
        if self.bus == "box":
            if self.box_size is None or len(self.box_size) != 3 or min(self.box_size) <= 0:
                raise ValueError(f"box_size must be three edge lengths > 0 m, got {self.box_size}")
        if not 0.0 <= self.plume_half_angle_deg < 90.0:
            raise ValueError(
                f"plume_half_angle_deg must be in [0, 90) deg, got {self.plume_half_angle_deg}"
            )
        object.__setattr__(self, "positions", pos)
        object.__setattr__(self, "directions", dirs)
        object.__setattr__(self, "max_thrust", fmax)
        object.__setattr__(self, "min_impulse_bit", mib)
        object.__setattr__(self, "bus_radius", float(self.bus_radius))

    # ------------------------------------------------------------------ basic quantities
    @property
    def n(self) -> int:
        """Number of thrusters."""
        return self.positions.shape[0]

    @property
    def f_ref(self) -> float:
        """Reference thrust ``F_ref = max_i F_max,i`` [N] (the analysis unit of force)."""
        return float(np.max(self.max_thrust))

    def wrench_matrix(self) -> np.ndarray:
        """The paper's ``T`` (6, N): thrust [N] -> [force N; torque N m] in the body frame."""
        torque = np.cross(self.positions, self.directions)
        return np.vstack([self.directions.T, torque.T])

    def normalized_columns(self) -> np.ndarray:
        """``A`` (6, N): thrust fraction -> [force / F_ref; torque / (F_ref R)]."""
        return layout_columns(
            self.positions, self.directions, self.max_thrust, self.f_ref, self.bus_radius
        )

    def without(self, failed: int | list[int] | tuple[int, ...] | None) -> ThrusterSet:
        """The set with the listed thrusters removed (indices of this set)."""
        idx = _failed_indices(failed, self.n)
        keep = np.setdiff1d(np.arange(self.n), idx)
        return ThrusterSet(
            self.positions[keep],
            self.directions[keep],
            self.max_thrust[keep],
            self.bus_radius,
            self.min_impulse_bit[keep],
            self.bus,
            self.box_size,
            self.plume_half_angle_deg,
            f"{self.name} without {list(idx)}",
        )

    # ------------------------------------------------------------------ plume constraint
    def outward_normals(self) -> np.ndarray:
        """Outward bus normal at each thruster (N, 3): radial (sphere) or the face normal (box)."""
        if self.bus == "sphere":
            nr = np.linalg.norm(self.positions, axis=1)
            safe = np.where(nr > 0, nr, 1.0)
            return self.positions / safe[:, None]
        half = 0.5 * np.asarray(self.box_size, dtype=float)
        rel = np.abs(self.positions) / half
        axis = np.argmax(rel, axis=1)
        out = np.zeros_like(self.positions)
        out[np.arange(self.n), axis] = np.sign(self.positions[np.arange(self.n), axis])
        return out

    def plume_clearance_deg(self) -> np.ndarray:
        """Angle [deg] between each exhaust axis (-u_i) and the local tangent plane of the bus.

        For a convex bus, the exhaust ray leaves the bus iff this is >= 0; a plume cone of
        half-angle theta clears it iff this is >= theta.
        """
        c = np.einsum("ij,ij->i", -self.directions, self.outward_normals())
        return np.degrees(np.arcsin(np.clip(c, -1.0, 1.0)))

    def plume_ok(self, tol_deg: float = 1e-6) -> np.ndarray:
        """Bool (N,): exhaust of thruster i clears the bus (plume constraint)."""
        return self.plume_clearance_deg() >= self.plume_half_angle_deg - tol_deg

    # ------------------------------------------------------------------ I/O
    def to_dict(self) -> dict[str, Any]:
        """The acceptance JSON format (plus optional fields)."""
        same = np.allclose(self.max_thrust, self.max_thrust[0])
        d: dict[str, Any] = {
            "name": self.name,
            "positions": np.round(self.positions, 12).tolist(),
            "directions": np.round(self.directions, 12).tolist(),
            "max_thrust": float(self.max_thrust[0]) if same else self.max_thrust.tolist(),
            "bus_radius": self.bus_radius,
            "min_impulse_bit": float(self.min_impulse_bit[0])
            if np.allclose(self.min_impulse_bit, self.min_impulse_bit[0])
            else self.min_impulse_bit.tolist(),
            "bus": self.bus,
            "plume_half_angle_deg": self.plume_half_angle_deg,
        }
        if self.box_size is not None:
            d["box_size"] = list(self.box_size)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any], name: str | None = None) -> ThrusterSet:
        """Build from the acceptance JSON mapping; unknown keys are errors."""
        allowed = {
            "name",
            "positions",
            "directions",
            "max_thrust",
            "bus_radius",
            "min_impulse_bit",
            "bus",
            "box_size",
            "plume_half_angle_deg",
            "notes",
            "metrics",
        }
        unknown = set(d) - allowed
        if unknown:
            raise ValueError(f"unknown layout keys {sorted(unknown)}; allowed: {sorted(allowed)}")
        for key in ("positions", "directions", "max_thrust", "bus_radius"):
            if key not in d:
                raise ValueError(f"layout is missing the required key {key!r}")
        box = d.get("box_size")
        return cls(
            positions=np.asarray(d["positions"], dtype=float),
            directions=np.asarray(d["directions"], dtype=float),
            max_thrust=np.asarray(d["max_thrust"], dtype=float),
            bus_radius=float(d["bus_radius"]),
            min_impulse_bit=np.asarray(d.get("min_impulse_bit", 0.0), dtype=float),
            bus=d.get("bus", "sphere"),
            box_size=tuple(float(b) for b in box) if box is not None else None,
            plume_half_angle_deg=float(d.get("plume_half_angle_deg", 0.0)),
            name=name or d.get("name", "layout"),
        )

    def to_toml(self, path: str | Path) -> Path:
        """Write the layout as TOML (same keys as the JSON format)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        lines = []
        # JSON scalars, strings and nested lists are valid TOML values.
        for key, val in self.to_dict().items():
            lines.append(f"{key} = {json.dumps(val)}")
        path.write_text("\n".join(lines) + "\n")
        return path

    @classmethod
    def from_toml(cls, path: str | Path) -> ThrusterSet:
        """Read a layout TOML file written by :meth:`to_toml` (or by hand, same keys)."""
        import tomllib

        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"layout file not found: {path}")
        data = tomllib.loads(path.read_text())
        return cls.from_dict(data, name=data.get("name", path.stem))

    @classmethod
    def from_json(cls, path: str | Path) -> ThrusterSet:
        """Read a layout JSON file (acceptance format)."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"layout file not found: {path}")
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"layout file {path} is not valid JSON: {err}") from None
        if not isinstance(data, dict):
            raise ValueError(
                f"layout file {path} must hold a JSON object with positions, directions, "
                f"max_thrust and bus_radius, got a JSON {type(data).__name__}"
            )
        return cls.from_dict(data, name=data.get("name", path.stem))

    def to_json(self, path: str | Path, metrics: dict[str, Any] | None = None) -> Path:
        """Write the layout as JSON (acceptance format; ``metrics`` stored alongside)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        d = self.to_dict()
        if metrics:
            d["metrics"] = metrics
        path.write_text(json.dumps(d, indent=2))
        return path


def _failed_indices(failed: int | list[int] | tuple[int, ...] | None, n: int) -> np.ndarray:
    if failed is None:
        return np.zeros(0, dtype=np.int64)
    idx = np.atleast_1d(np.asarray(failed, dtype=np.int64))
    if np.any(idx < 0) or np.any(idx >= n):
        raise ValueError(f"failed thruster indices must be in [0, {n - 1}], got {idx.tolist()}")
    return np.unique(idx)


# ---------------------------------------------------------------------- shipped layouts
def pure_couple_12(radius: float = 0.1, max_thrust: float = 1.0) -> ThrusterSet:
    """The classic 12-thruster pure-couple layout on a sphere of radius ``radius``.

    For each body axis a (with b, c the next two in cyclic order) four thrusters sit at
    ``+-R e_b`` pushing along ``+-e_c``: pairs produce pure torques about ``e_a`` or pure forces
    along ``e_c``. It positively spans R^6 (controllable) but is not positively 2-spanning: each
    thruster is the only one on the positive side of some hyperplane, so a single failure loses
    control authority in some direction.
    """
    eye = np.eye(3)
    pos, dirs = [], []
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        for sb in (1.0, -1.0):
            for sc in (1.0, -1.0):
                pos.append(sb * radius * eye[b])
                dirs.append(sc * eye[c])
    return ThrusterSet(np.array(pos), np.array(dirs), max_thrust, radius, name="pure_couple_12")


LAYOUT_DIR = "layouts"


def available_layouts() -> list[str]:
    """Names of the layouts shipped in ``ejecta/data/layouts``."""
    root = resources.files("ejecta") / "data" / LAYOUT_DIR
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".json"))


#: The 26 unit directions towards the faces, edges and corners of a cube: the candidate force
#: directions that layout searches (best burn axis, worst-direction capability) try.
CUBE_DIRECTIONS = np.array(
    [
        (i, j, k)
        for i in (-1, 0, 1)
        for j in (-1, 0, 1)
        for k in (-1, 0, 1)
        if (i, j, k) != (0, 0, 0)
    ],
    dtype=float,
)
CUBE_DIRECTIONS /= np.linalg.norm(CUBE_DIRECTIONS, axis=1, keepdims=True)
CUBE_DIRECTIONS.setflags(write=False)


def load_layout(name: str) -> ThrusterSet:
    """Load a shipped layout by name (see :func:`available_layouts`) or a .json / .toml path."""
    p = Path(name)
    if p.suffix == ".json" and p.is_file():
        return ThrusterSet.from_json(p)
    if p.suffix == ".toml" and p.is_file():
        return ThrusterSet.from_toml(p)
    names = available_layouts()
    if name not in names:
        raise UnknownNameError(f"unknown layout {name!r}; shipped layouts: {names}")
    root = resources.files("ejecta") / "data" / LAYOUT_DIR / f"{name}.json"
    data = json.loads(root.read_text())
    return ThrusterSet.from_dict(data, name=name)


DEFAULT_LAYOUT = "ft9_best"


def load_default_layout() -> ThrusterSet:
    """The default single-failure-tolerant layout (9 thrusters on a 0.1 m sphere, 1 N each)."""
    return load_layout(DEFAULT_LAYOUT)

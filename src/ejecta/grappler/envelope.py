"""Capture studies: envelope sweeps on dask, and the measured envelope shipped with the package.

A sweep runs :func:`ejecta.grappler.run_capture` over the Cartesian product of rock states
(lateral offset, closing speed, spin, spin-axis tilt, size, shape) and design variants (arm count,
links per arm, drive speed, deployment strategy), with ``repeats`` seeded rock shapes per point.
Case ``i`` gets the seed drawn from ``ejecta.seeding.case_rng(root_seed, i)``, so the table does
not depend on the number of workers or on the order in which they finish.

The shipped envelope (issue 14, :func:`measure_family_envelope`) is measured on the design
family (:mod:`ejecta.grappler.designs`): every cell of the (diameter, offset, closing speed,
spin, misalignment) grid :data:`FAMILY_GRID` is run on :data:`ROCKS_PER_CELL` seeded rocks
(shape, attitude, offset and tilt azimuths), each with the member the mission sends for the
cell's diameter; the table stores k, n, the capture fraction and its Wilson 95 % interval, the
crush count and peak pressures. :class:`CaptureEnvelope` interpolates the fraction
multilinearly and refuses (raises, or NaN) outside the grid. Regenerate the shipped file with::

    ejecta grapple envelope --design default --out src/ejecta/data/capture_envelope.csv --workers 2
"""

from __future__ import annotations

import io
import itertools
import json
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy.interpolate import RegularGridInterpolator

from ejecta.grappler.capture import run_capture
from ejecta.grappler.config import EnvelopeConfig
from ejecta.parallel import dask_client
from ejecta.seeding import case_rng
from ejecta.stats import wilson_interval

#: Columns of a sweep table that :func:`run_capture` fills (plus the case inputs).
SUMMARY_COLUMNS = (
    "captured",
    "caged",
    "damped",
    "reason",
    "peak_contact_force_n",
    "holding_force_n",
    "time_to_capture_s",
    "deploy_time_s",
    "drive_energy_j",
    "peak_drive_torque_nm",
    "sweep_beyond_m",
    "final_rate_rad_s",
    "sim_time_s",
    "wall_time_s",
)

ENVELOPE_AXES = ("offset_m", "rel_speed_m_s", "spin_rad_s", "diameter_m")
DEFAULT_ENVELOPE_FILE = "capture_envelope.csv"


def envelope_cases(cfg: EnvelopeConfig, root_seed: int) -> list[dict[str, Any]]:
    """The sweep's cases, each a dict of run_capture overrides plus its case index and seed."""
    cases = []
    grid = itertools.product(
        cfg.strategies,
        cfg.n_arms,
        cfg.n_links,
        cfg.speeds,
        cfg.shapes,
        cfg.diameters,
        cfg.tilts,
        cfg.rel_speeds,
        cfg.spins,
        cfg.offsets,
        range(cfg.repeats),
    )
    for i, (strat, na, nl, spd, shape, dia, tilt, vrel, spin, off, rep) in enumerate(grid):
        seed = int(case_rng(root_seed, i).integers(0, 2**31 - 1))
        cases.append(
            {
                "case": i,
                "repeat": rep,
                "seed": seed,
                "strategy": strat,
                "n_arms": na,
                "n_links": nl,
                "drive_speed_rad_s": spd,
                "shape": shape,
                "diameter_m": dia,
                "tilt_rad": tilt,
                "rel_speed_m_s": vrel,
                "spin_rad_s": spin,
                "offset_m": off,
            }
        )
    return cases


def _rock_inputs(case: dict[str, Any]) -> dict[str, Any]:
    """The :func:`run_capture` keywords of a case's rock state."""
    return {
        "rock_size": case["diameter_m"],
        "offset": case["offset_m"],
        "spin": case["spin_rad_s"],
        "rel_speed": case["rel_speed_m_s"],
        "seed": case["seed"],
    }


def _result_row(
    case: dict[str, Any], res: dict[str, Any], columns: tuple[str, ...]
) -> dict[str, Any]:
    """The case's inputs and the result's ``columns`` (None stored as NaN)."""
    row = dict(case)
    for k in columns:
        v = res[k]
        row[k] = np.nan if v is None else v
    return row


def run_case(base: dict[str, Any], case: dict[str, Any]) -> dict[str, Any]:
    """Run one sweep case (picklable: what the dask workers execute)."""
    from ejecta.config import validate_config
    from ejecta.grappler.config import GrappleScenario

    sc = validate_config(GrappleScenario, base, source="envelope base")
    try:
        res = run_capture(
            sc,
            strategy=case["strategy"],
            **_rock_inputs(case),
            **{
                "arms.n_arms": case["n_arms"],
                "arms.n_links": case["n_links"],
                "drive.speed": case["drive_speed_rad_s"],
                "rock.spin_tilt": case["tilt_rad"],
                "rock.shape": case.get("shape", "irregular"),
            },
        )
    except ValueError as err:  # a design the builder rejects (geometry): record, do not crash
        return {**case, "captured": False, "reason": f"invalid: {err}"}
    return _result_row(case, res, SUMMARY_COLUMNS)


def sweep(
    cfg: EnvelopeConfig,
    *,
    seed: int = 0,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> pd.DataFrame:
    """Run a capture-envelope sweep.

    Parameters
    ----------
    cfg : EnvelopeConfig
        Grid and base scenario.
    seed : int
        Root seed; case ``i`` uses a seed drawn from ``case_rng(seed, i)``.
    workers : int
        Local dask workers (1: run in this process, no cluster).
    scheduler : str, optional
        Address of an existing dask scheduler.
    progress : callable, optional
        Called as ``progress(done, total)``.

    Returns
    -------
    DataFrame
        One row per case, sorted by case index.
    """
    base = cfg.base.model_dump(mode="json")
    cases = envelope_cases(cfg, seed)
    rows: list[dict[str, Any]] = []
    if workers <= 1 and scheduler is None:
        for j, c in enumerate(cases):
            rows.append(run_case(base, c))
            if progress:
                progress(j + 1, len(cases))
    else:
        from dask.distributed import as_completed

        with dask_client(workers, scheduler) as client:
            futures = client.map(run_case, [base] * len(cases), cases, pure=False)
            for j, fut in enumerate(as_completed(futures)):
                rows.append(fut.result())
                if progress:
                    progress(j + 1, len(cases))
    return pd.DataFrame(rows).sort_values("case").reset_index(drop=True)


def envelope_table(df: pd.DataFrame) -> pd.DataFrame:
    """Capture fraction per (offset, closing speed, spin, diameter) grid point."""
    g = df.groupby(list(ENVELOPE_AXES), as_index=False)
    out = g.agg(p_capture=("captured", "mean"), n=("captured", "size"))
    return out


DESIGN_COLUMNS = ("strategy", "n_arms", "n_links", "drive_speed_rad_s")


def contiguous_offset(sub: pd.DataFrame) -> float:
    """Largest offset [m] up to which every grid offset is captured at every other grid value.

    The measure the issue's baseline is quoted in ("captured at 0-10 mm offset for 0.5-5 rad/s
    spin, lost at 15 mm"); NaN if even the smallest offset fails somewhere.
    """
    by_off = sub.groupby("offset_m")["captured"].all().sort_index()
    best = np.nan
    for off, ok in by_off.items():
        if not ok:
            break
        best = float(off)
    return best


def summarise_designs(df: pd.DataFrame) -> pd.DataFrame:
    """One row per design (strategy, arms, links, speed): capture fraction and capture costs.

    Columns: ``capture_fraction``, ``contiguous_offset_m`` (see :func:`contiguous_offset`),
    and over captured cases the mean ``time_to_capture_s``, ``peak_contact_force_n``,
    ``drive_energy_j`` and ``sweep_beyond_m``.
    """
    rows = []
    for key, sub in df.groupby(list(DESIGN_COLUMNS)):
        ok = sub[sub["captured"].astype(bool)]
        rows.append(
            {
                **dict(zip(DESIGN_COLUMNS, key, strict=True)),
                "cases": len(sub),
                "capture_fraction": float(sub["captured"].mean()),
                "contiguous_offset_m": contiguous_offset(sub),
                "time_to_capture_s": float(ok["time_to_capture_s"].mean()) if len(ok) else np.nan,
                "peak_contact_force_n": float(sub["peak_contact_force_n"].mean()),
                "drive_energy_j": float(sub["drive_energy_j"].mean()),
                "sweep_beyond_m": float(sub["sweep_beyond_m"].mean()),
            }
        )
    out = pd.DataFrame(rows)
    return out.sort_values("capture_fraction", ascending=False).reset_index(drop=True)


#: Axes of the new (5-D) envelope; the old 4-D table has no ``misalign_deg`` column.
ENVELOPE_AXES5 = (*ENVELOPE_AXES, "misalign_deg")


def _prep_inputs(
    offset_m: Any, rel_speed_m_s: Any, spin_rad_s: Any, diameter_m: Any, misalign_deg: Any
) -> tuple[tuple[int, ...], np.ndarray]:
    """Broadcast the five inputs to a (N, 5) point array (abs of offset/spin/misalignment,
    receding speeds counted as 0); raises ValueError on non-finite input."""
    arrays = np.broadcast_arrays(
        np.abs(np.asarray(offset_m, float)),
        np.maximum(np.asarray(rel_speed_m_s, float), 0.0),
        np.abs(np.asarray(spin_rad_s, float)),
        np.asarray(diameter_m, float),
        np.abs(np.asarray(misalign_deg, float)),
    )
    pts = np.stack([a.ravel() for a in arrays], axis=-1)
    if not np.all(np.isfinite(pts)):
        raise ValueError(
            "envelope inputs must be finite (offset_m, rel_speed_m_s, spin_rad_s, diameter_m, "
            "misalign_deg)"
        )
    return arrays[0].shape, pts


@dataclass
class CaptureEnvelope:
    """Measured capture probability on a regular grid of contact states.

    Axes: lateral offset [m], closing speed [m/s], spin rate [rad/s], diameter [m] and (tables
    written since issue 14) spin-axis misalignment [deg]. Interpolation is multilinear on the
    measured capture fraction (``p_capture``, crushing counted as failure) between grid nodes.
    Outside the measured box nothing is promised: :meth:`probability` raises (``"raise"``) or
    returns NaN (``"nan"``); it never clamps to the nearest edge. A table without a
    ``misalign_deg`` column (the pre-issue-14 table) accepts and ignores the misalignment.

    Parameters
    ----------
    table : DataFrame
        Columns ``offset_m, rel_speed_m_s, spin_rad_s, diameter_m[, misalign_deg], p_capture``
        covering the full Cartesian grid (optionally ``n``, ``p_lo``, ``p_hi`` ...).
    meta : dict
        The design and settings the table was measured with (``design``, ``mass_kg`` ...).
    """

    table: pd.DataFrame
    meta: dict[str, Any]

    def __post_init__(self) -> None:
        self.axis_names = tuple(a for a in ENVELOPE_AXES5 if a in self.table.columns)
        missing = [a for a in ENVELOPE_AXES if a not in self.axis_names]
        if missing:
            raise ValueError(f"envelope table lacks the axis column(s) {missing}")
        self.axes = tuple(np.unique(self.table[a].to_numpy(float)) for a in self.axis_names)
        shape = tuple(len(a) for a in self.axes)
        if int(np.prod(shape)) != len(self.table):
            raise ValueError(
                f"envelope table must cover the full grid {shape} ({np.prod(shape)} rows), "
                f"got {len(self.table)} rows"
            )
        t = self.table.sort_values(list(self.axis_names))
        values = t["p_capture"].to_numpy(float).reshape(shape)
        # Axes with a single value are widened so the interpolator accepts them (the range
        # check below still admits only that value).
        axes = []
        for a in self.axes:
            axes.append(np.array([a[0], a[0] + 1.0]) if a.size == 1 else a)
            if a.size == 1:
                values = np.concatenate([values, values], axis=len(axes) - 1)
        self._interp = RegularGridInterpolator(tuple(axes), values, bounds_error=False)
        self._lo = np.array([a[0] for a in self.axes])
        self._hi = np.array([a[-1] for a in self.axes])
        self.meta = dict(self.meta)
        if "mass_kg" not in self.meta and isinstance(self.meta.get("design"), dict):
            from ejecta.grappler.config import legacy_design_mass

            self.meta["mass_kg"] = legacy_design_mass(self.meta["design"])
        if isinstance(self.meta.get("design"), dict):
            self.meta.setdefault("design_parameters", self.meta["design"])
            self.meta["design"] = str(self.meta["design"].get("name", "legacy-6x6"))

    def _points(self, *inputs: Any) -> tuple[tuple[int, ...], np.ndarray]:
        shape, pts = _prep_inputs(*inputs)
        return shape, pts[:, [ENVELOPE_AXES5.index(a) for a in self.axis_names]]

    def _inside(self, pts: np.ndarray) -> np.ndarray:
        tol = 1e-9 * np.maximum(1.0, np.abs(self._hi))
        return (pts >= self._lo - tol) & (pts <= self._hi + tol)

    def in_range(
        self,
        offset_m: np.ndarray | float,
        rel_speed_m_s: np.ndarray | float,
        spin_rad_s: np.ndarray | float,
        diameter_m: np.ndarray | float,
        misalign_deg: np.ndarray | float = 0.0,
    ) -> np.ndarray:
        """True where the contact state lies inside the measured grid (see :meth:`probability`).

        Returns
        -------
        ndarray of bool, broadcast shape of the inputs.
        """
        shape, pts = self._points(offset_m, rel_speed_m_s, spin_rad_s, diameter_m, misalign_deg)
        return self._inside(pts).all(axis=1).reshape(shape)

    def probability(
        self,
        offset_m: np.ndarray | float,
        rel_speed_m_s: np.ndarray | float,
        spin_rad_s: np.ndarray | float,
        diameter_m: np.ndarray | float,
        misalign_deg: np.ndarray | float = 0.0,
        *,
        out_of_range: str = "raise",
    ) -> np.ndarray:
        """Capture probability (measured fraction, multilinear interpolation) per contact state.

        Parameters
        ----------
        offset_m : array_like
            Lateral offset of the rock centre from the grappler axis at contact [m] (abs used).
        rel_speed_m_s : array_like
            Closing speed along the axis [m/s]; a receding rock (negative) counts as 0.
        spin_rad_s : array_like
            Spin rate relative to the bus [rad/s] (abs used).
        diameter_m : array_like
            Rock (volume-equivalent) diameter [m].
        misalign_deg : array_like
            Angle between the grappler axis and the rock's spin axis [deg] (abs used); ignored
            by a table without that axis.
        out_of_range : {"raise", "nan"}
            Outside the measured grid: raise ValueError naming the axis, or return NaN there.

        Returns
        -------
        ndarray
            Capture probability in [0, 1] (NaN outside the grid with ``"nan"``).
        """
        if out_of_range not in ("raise", "nan"):
            raise ValueError(f"out_of_range must be 'raise' or 'nan', got {out_of_range!r}")
        shape, pts = self._points(offset_m, rel_speed_m_s, spin_rad_s, diameter_m, misalign_deg)
        inside = self._inside(pts)
        ok = inside.all(axis=1)
        if out_of_range == "raise" and not ok.all():
            j = int(np.flatnonzero(~inside.all(axis=0))[0])
            bad = pts[~inside[:, j], j]
            raise ValueError(
                f"{self.axis_names[j]} = {bad[0]:.6g} outside the measured envelope range "
                f"[{self._lo[j]:.6g}, {self._hi[j]:.6g}] ({int((~ok).sum())} point(s) outside)"
            )
        p = np.full(len(pts), np.nan)
        if ok.any():
            p[ok] = np.clip(self._interp(pts[ok]), 0.0, 1.0)
        return p.reshape(shape)

    def captured(
        self,
        offset_m: np.ndarray | float,
        rel_speed_m_s: np.ndarray | float,
        spin_rad_s: np.ndarray | float,
        diameter_m: np.ndarray | float,
        misalign_deg: np.ndarray | float = 0.0,
    ) -> np.ndarray:
        """True where the capture probability is at least 0.5 (False outside the grid)."""
        p = self.probability(
            offset_m, rel_speed_m_s, spin_rad_s, diameter_m, misalign_deg, out_of_range="nan"
        )
        return np.nan_to_num(p, nan=0.0) >= 0.5

    def to_csv(self, path: str | Path) -> Path:
        """Write the table with its metadata as a ``# meta: {json}`` header line."""
        path = Path(path)
        buf = io.StringIO()
        buf.write(f"# meta: {json.dumps(self.meta, sort_keys=True)}\n")
        self.table.to_csv(buf, index=False, float_format="%.6g")
        path.write_text(buf.getvalue())
        return path

    @classmethod
    def from_sweep(cls, df: pd.DataFrame, meta: dict[str, Any]) -> CaptureEnvelope:
        """Envelope from a sweep table (one design; repeats and tilts averaged)."""
        return cls(envelope_table(df), meta)

    @classmethod
    def from_csv(cls, text_or_path: str | Path) -> CaptureEnvelope:
        """Read a table written by :meth:`to_csv` (a path, or the CSV text itself)."""
        text = str(text_or_path)
        if "\n" not in text:
            text = Path(text).read_text()
        meta: dict[str, Any] = {}
        first = text.split("\n", 1)[0]
        if first.startswith("# meta:"):
            meta = json.loads(first[len("# meta:") :])
        table = pd.read_csv(io.StringIO(text), comment="#")
        return cls(table, meta)


def load_default_envelope() -> CaptureEnvelope:
    """The capture envelope measured for the default design, shipped in ``ejecta/data``."""
    text = resources.files("ejecta").joinpath("data", DEFAULT_ENVELOPE_FILE).read_text()
    return CaptureEnvelope.from_csv(text)


# ----------------------------------------------------------------------------- issue 14
#: The shipped envelope's grid (ejecta grapple envelope --design default).
FAMILY_GRID: dict[str, tuple[float, ...]] = {
    "diameter_m": (0.005, 0.01, 0.015, 0.02, 0.04, 0.1),
    "offset_m": (0.0, 0.004, 0.008),
    "rel_speed_m_s": (0.0, 0.02),
    "spin_rad_s": (0.0, 5.0),
    "misalign_deg": (0.0, 10.0),
}

#: Seeded rocks per envelope cell.
ROCKS_PER_CELL = 8


def family_cases(
    grid: dict[str, tuple[float, ...]] | None = None,
    *,
    rocks: int = ROCKS_PER_CELL,
    root_seed: int = 0,
) -> list[dict[str, Any]]:
    """Cases of a family envelope: every grid cell times ``rocks`` seeded rocks.

    Each rock has its own seed (shape, axis ratios, attitude) and a seeded azimuth of the
    offset and of the spin-axis tilt; the tilt is the cell's misalignment. The design of each
    case is the family member the mission sends for the cell's diameter.
    """
    from ejecta.grappler.designs import default_design_for

    g = grid or FAMILY_GRID
    cases = []
    cells = itertools.product(
        g["diameter_m"], g["offset_m"], g["rel_speed_m_s"], g["spin_rad_s"], g["misalign_deg"]
    )
    for i, (dia, off, vrel, spin, mis) in enumerate(cells):
        for j in range(rocks):
            rng = case_rng(root_seed, i, j)
            cases.append(
                {
                    "cell": i,
                    "rock": j,
                    "seed": int(rng.integers(0, 2**31 - 1)),
                    "azimuth_rad": float(rng.uniform(0.0, 2.0 * np.pi)),
                    "design": default_design_for(dia).name,
                    "diameter_m": float(dia),
                    "offset_m": float(off),
                    "rel_speed_m_s": float(vrel),
                    "spin_rad_s": float(spin),
                    "misalign_deg": float(mis),
                }
            )
    return cases


FAMILY_COLUMNS = (
    "captured",
    "crushed",
    "reason",
    "peak_contact_force_n",
    "peak_single_contact_force_n",
    "peak_contact_pressure_pa",
    "holding_force_n",
    "time_to_capture_s",
    "timestep_s",
    "sim_time_s",
    "wall_time_s",
)


def run_family_case(case: dict[str, Any]) -> dict[str, Any]:
    """One family-envelope case (picklable; what the dask workers execute)."""
    res = run_capture(
        design=case["design"],
        **_rock_inputs(case),
        **{
            "rock.spin_tilt": float(np.radians(case["misalign_deg"])),
            "rock.offset_azimuth": case["azimuth_rad"],
        },
    )
    return _result_row(case, res, FAMILY_COLUMNS)


def run_cases(
    fn: Callable[[dict[str, Any]], dict[str, Any]],
    cases: list[dict[str, Any]],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict[str, Any]]:
    """Map ``fn`` over ``cases`` in process or on dask; results in case order."""
    rows: list[dict[str, Any]] = []
    if workers <= 1 and scheduler is None:
        for j, c in enumerate(cases):
            rows.append(fn(c))
            if progress:
                progress(j + 1, len(cases))
        return rows
    from dask.distributed import as_completed

    with dask_client(workers, scheduler) as client:
        futures = client.map(fn, cases, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[Any] = [None] * len(cases)
        for j, fut in enumerate(as_completed(futures)):
            out[index[fut.key]] = fut.result()
            if progress:
                progress(j + 1, len(cases))
    return out


def family_table(df: pd.DataFrame) -> pd.DataFrame:
    """Per-cell capture fraction with n, Wilson 95 % interval, crush count and pressures."""
    g = df.groupby(["design", *ENVELOPE_AXES5], as_index=False)
    t = g.agg(
        k=("captured", "sum"),
        n=("captured", "size"),
        n_crushed=("crushed", "sum"),
        peak_pressure_pa_median=("peak_contact_pressure_pa", "median"),
        peak_pressure_pa_max=("peak_contact_pressure_pa", "max"),
        peak_force_n_median=("peak_contact_force_n", "median"),
    )
    t["k"] = t["k"].astype(int)
    t["p_capture"] = t["k"] / t["n"]
    lo, hi = wilson_interval(t["k"].to_numpy(), t["n"].to_numpy())
    t["p_lo"] = lo
    t["p_hi"] = hi
    return t


def family_meta(grid: dict[str, tuple[float, ...]], rocks: int, root_seed: int) -> dict[str, Any]:
    """Metadata of the family envelope (designs, masses, method, command)."""
    from ejecta import __version__
    from ejecta.grappler.config import GrappleScenario
    from ejecta.grappler.designs import FAMILY, FAMILY_NAME

    designs = {d.name: d.as_dict() for d in FAMILY}
    return {
        "design": FAMILY_NAME,
        "designs": designs,
        "mass_kg": max(d["mass_kg"] for d in designs.values()),
        "mass_note": "each daughter carries one member; mass_kg is the heaviest member's",
        "grid": {k: list(v) for k, v in grid.items()},
        "rocks_per_cell": rocks,
        "root_seed": root_seed,
        "interpolation": "multilinear on the measured capture fraction between grid nodes; "
        "outside the grid: raise or NaN (never clamped)",
        "cell_design": "each diameter node measured with default_design_for(diameter)",
        "interval": "Wilson score 95 %",
        "success": "caged (9 pulls) and damped and not crushed (Hertz peak pressure <= strength)",
        "contact_model": f"sim.contact_model = {GrappleScenario().sim.contact_model!r} "
        "(ejecta.grappler.model, 'Contact model')",
        "rock": "irregular hull, seeded shape/attitude, offset and tilt azimuths seeded; "
        "tilt = misalign_deg",
        "command": "ejecta grapple envelope --design default --out "
        "src/ejecta/data/capture_envelope.csv --workers 2",
        "ejecta_version": __version__,
    }


def measure_family_envelope(
    *,
    grid: dict[str, tuple[float, ...]] | None = None,
    rocks: int = ROCKS_PER_CELL,
    root_seed: int = 0,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[CaptureEnvelope, pd.DataFrame]:
    """Measure the family envelope; returns the envelope and the per-case table."""
    g = grid or FAMILY_GRID
    cases = family_cases(g, rocks=rocks, root_seed=root_seed)
    rows = run_cases(
        run_family_case, cases, workers=workers, scheduler=scheduler, progress=progress
    )
    df = pd.DataFrame(rows)
    return envelope_from_cases(df, g, rocks, root_seed), df


def envelope_from_cases(
    df: pd.DataFrame, grid: dict[str, tuple[float, ...]], rocks: int, root_seed: int
) -> CaptureEnvelope:
    """The family envelope from its per-case table (:func:`run_family_case` rows)."""
    return CaptureEnvelope(family_table(df), family_meta(grid, rocks, root_seed))


def write_envelope(env: CaptureEnvelope, path: str | Path) -> tuple[Path, Path]:
    """Write the envelope CSV (``# meta`` header) and its metadata as JSON beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    env.to_csv(path)
    meta_path = path.with_suffix(".json")
    meta_path.write_text(json.dumps(env.meta, indent=2, sort_keys=True, default=float))
    return path, meta_path

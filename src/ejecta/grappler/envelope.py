"""Capture studies: envelope sweeps on dask, and the measured envelope shipped with the package.

A sweep runs :func:`ejecta.grappler.run_capture` over the Cartesian product of rock states
(lateral offset, closing speed, spin, spin-axis tilt, size, shape) and design variants (arm count,
links per arm, drive speed, deployment strategy), with ``repeats`` seeded rock shapes per point.
Case ``i`` gets the seed drawn from ``ejecta.seeding.case_rng(root_seed, i)``, so the table does
not depend on the number of workers or on the order in which they finish.

:class:`CaptureEnvelope` turns such a table into a vectorised success predicate by multilinear
interpolation of the capture fraction on the (offset, closing speed, spin, diameter) grid; the
mission uses :func:`load_default_envelope` to decide capture from the relative state at contact.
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


def run_case(base: dict[str, Any], case: dict[str, Any]) -> dict[str, Any]:
    """Run one sweep case (picklable: what the dask workers execute)."""
    from ejecta.config import validate_config
    from ejecta.grappler.config import GrappleScenario

    sc = validate_config(GrappleScenario, base, source="envelope base")
    try:
        res = run_capture(
            sc,
            rock_size=case["diameter_m"],
            offset=case["offset_m"],
            spin=case["spin_rad_s"],
            rel_speed=case["rel_speed_m_s"],
            seed=case["seed"],
            strategy=case["strategy"],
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
    row = dict(case)
    for k in SUMMARY_COLUMNS:
        v = res[k]
        row[k] = np.nan if v is None else v
    return row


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


@dataclass
class CaptureEnvelope:
    """Measured capture probability on a regular (offset, closing speed, spin, diameter) grid.

    Parameters
    ----------
    table : DataFrame
        Columns ``offset_m, rel_speed_m_s, spin_rad_s, diameter_m, p_capture`` covering the full
        Cartesian grid.
    meta : dict
        The design and settings the table was measured with.
    """

    table: pd.DataFrame
    meta: dict[str, Any]

    def __post_init__(self) -> None:
        self.axes = tuple(np.unique(self.table[a].to_numpy(float)) for a in ENVELOPE_AXES)
        shape = tuple(len(a) for a in self.axes)
        if int(np.prod(shape)) != len(self.table):
            raise ValueError(
                f"envelope table must cover the full grid {shape} ({np.prod(shape)} rows), "
                f"got {len(self.table)} rows"
            )
        t = self.table.sort_values(list(ENVELOPE_AXES))
        values = t["p_capture"].to_numpy(float).reshape(shape)
        # Axes with a single value are widened so the interpolator accepts them.
        axes = []
        for a in self.axes:
            axes.append(np.array([a[0], a[0] + 1.0]) if a.size == 1 else a)
            if a.size == 1:
                values = np.concatenate([values, values], axis=len(axes) - 1)
        self._interp = RegularGridInterpolator(tuple(axes), values, bounds_error=False)
        self._lo = np.array([a[0] for a in self.axes])
        self._hi = np.array([a[-1] for a in self.axes])

    def probability(
        self,
        offset_m: np.ndarray | float,
        rel_speed_m_s: np.ndarray | float,
        spin_rad_s: np.ndarray | float,
        diameter_m: np.ndarray | float,
    ) -> np.ndarray:
        """Capture probability (measured fraction, interpolated) for each relative state.

        Parameters
        ----------
        offset_m : array_like
            Lateral offset of the rock centre from the grappler axis at contact [m] (>= 0;
            its absolute value is used).
        rel_speed_m_s : array_like
            Closing speed along the axis [m/s]; a receding rock (negative) counts as 0.
        spin_rad_s : array_like
            Spin rate relative to the bus [rad/s] (absolute value used).
        diameter_m : array_like
            Rock diameter [m].

        Returns
        -------
        ndarray
            In [0, 1]. Beyond the measured offset, speed or spin range the answer is 0
            (not measured, so not promised); size is clamped to the measured range.
        """
        arrays = np.broadcast_arrays(
            np.abs(np.asarray(offset_m, float)),
            np.maximum(np.asarray(rel_speed_m_s, float), 0.0),
            np.abs(np.asarray(spin_rad_s, float)),
            np.asarray(diameter_m, float),
        )
        pts = np.stack([a.ravel() for a in arrays], axis=-1)
        if not np.all(np.isfinite(pts)):
            raise ValueError("envelope inputs must be finite (offset, speed, spin, diameter)")
        outside = np.any(pts[:, :3] > self._hi[:3] + 1e-12, axis=1)
        clipped = np.clip(pts, self._lo, self._hi)
        p = self._interp(clipped)
        p[outside] = 0.0
        return p.reshape(arrays[0].shape)

    def captured(
        self,
        offset_m: np.ndarray | float,
        rel_speed_m_s: np.ndarray | float,
        spin_rad_s: np.ndarray | float,
        diameter_m: np.ndarray | float,
    ) -> np.ndarray:
        """True where the capture probability is at least 0.5 (vectorised; see probability)."""
        return self.probability(offset_m, rel_speed_m_s, spin_rad_s, diameter_m) >= 0.5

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

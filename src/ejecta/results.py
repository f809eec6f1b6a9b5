"""Results store: Parquet tables plus a JSON manifest (seed, resolved config, package version).

Writes go to a temporary name first and are renamed into place, so an interrupted run never
leaves a half-written table and never destroys an earlier complete one.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ejecta import __version__

MANIFEST_NAME = "manifest.json"


def _jsonable(obj: Any) -> Any:
    if hasattr(obj, "model_dump"):
        return _jsonable(obj.model_dump(mode="json"))
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_table(table: pd.DataFrame | pa.Table | dict[str, Any], path: str | Path) -> Path:
    """Write a table as Parquet atomically (temporary file, then rename).

    Parameters
    ----------
    table : DataFrame, pyarrow Table or dict of equal-length columns
    path : str or Path
        Destination ``.parquet`` file; parent folders are created.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(table, dict):
        table = pd.DataFrame(table)
    if isinstance(table, pd.DataFrame):
        table = pa.Table.from_pandas(table, preserve_index=False)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)
    return path


def read_table(path: str | Path) -> pd.DataFrame:
    """Read a Parquet file or dataset folder into a DataFrame."""
    return pq.read_table(Path(path)).to_pandas()


def write_manifest(
    out_dir: str | Path,
    *,
    seed: int | None,
    config: Any,
    command: str,
    extra: dict[str, Any] | None = None,
) -> Path:
    """Write ``manifest.json`` describing how a result was produced.

    Parameters
    ----------
    out_dir : str or Path
        Result folder.
    seed : int or None
        Root seed of the run.
    config : pydantic model or dict
        The fully resolved configuration (defaults filled in).
    command : str
        What produced it (for example ``"environment run"``).
    extra : dict, optional
        Further fields (timings, counts, preset name ...).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    manifest = {
        "command": command,
        "seed": seed,
        "config": _jsonable(config),
        "ejecta_version": __version__,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    if extra:
        manifest.update(_jsonable(extra))
    path = out_dir / MANIFEST_NAME
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(manifest, indent=2, sort_keys=False))
    os.replace(tmp, path)
    return path


def read_manifest(out_dir: str | Path) -> dict[str, Any]:
    """Read ``manifest.json`` from a result folder."""
    return json.loads((Path(out_dir) / MANIFEST_NAME).read_text())

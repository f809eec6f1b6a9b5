"""Results store: Parquet tables plus a JSON manifest (seed, resolved config, package version).

Writes go to a temporary name first and are renamed into place, so an interrupted run never
leaves a half-written table and never destroys an earlier complete one. A whole result folder is
written the same way by :func:`staged_output`: into a hidden sibling folder, moved into place
when the command completes, removed when it fails, after :func:`check_out_dir` has refused an
output that is a file or that holds another command's results.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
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


def check_out_dir(out: str | Path, command: str, option: str = "--out") -> Path:
    """Check an output folder before any work starts; create nothing.

    Parameters
    ----------
    out : str or Path
        The folder a command will write.
    command : str
        The command that will write it (as in its manifest, e.g. ``"nav run"``).
    option : str
        The option's name, for the message.

    Raises
    ------
    NotADirectoryError
        If ``out`` (or one of its parents) is an existing file.
    FileExistsError
        If ``out`` holds the manifest of another command, or an unreadable manifest (its results
        would be overwritten without a word).
    """
    out = Path(out)
    for p in (out, *out.parents):
        if p.exists() and not p.is_dir():
            raise NotADirectoryError(f"{option} {out}: {p} is a file, not a folder")
    man = out / MANIFEST_NAME
    if man.is_file():
        try:
            other = json.loads(man.read_text()).get("command")
        except (OSError, ValueError, AttributeError):
            raise FileExistsError(
                f"{option} {out}: {man} is not a readable manifest; choose another folder"
            ) from None
        if other != command:
            raise FileExistsError(
                f"{option} {out} holds the results of '{other}'; writing '{command}' there would "
                "overwrite them: choose another folder"
            )
    return out


@contextmanager
def staged_output(out: str | Path, command: str, option: str = "--out") -> Iterator[Path]:
    """Write a result folder in full or not at all.

    Yields a hidden sibling folder to write into. When the block completes, each entry is moved
    into ``out`` (created then; the manifest last, so a folder with a manifest is complete);
    entries of ``out`` that the command did not write are kept. When the block raises (or is
    interrupted), the staging folder is removed and ``out`` is left exactly as it was.
    """
    out = check_out_dir(out, command, option)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.partial-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    out.mkdir(parents=True, exist_ok=True)
    entries = sorted(tmp.iterdir(), key=lambda p: p.name == MANIFEST_NAME)
    for src in entries:
        dst = out / src.name
        if dst.is_dir() and not dst.is_symlink():
            shutil.rmtree(dst)
        os.replace(src, dst)
    tmp.rmdir()

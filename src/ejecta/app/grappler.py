"""Grappler studies: the design search with its plot of capture probability against mass.

The application side of ``ejecta grapple design``: :func:`ejecta.grappler.search.run_search`
evaluates designs and writes the table; this module adds ``capture_vs_mass.png``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from ejecta.grappler.search import run_search

__all__ = ["run_design_search", "write_capture"]


def write_capture(
    out: Path,
    summary: dict[str, Any],
    model: Any,
    log: Any,
    *,
    figures: bool = True,
    animation: bool = False,
) -> Path:
    """Write one capture's ``summary.json``, figures (and animation) and manifest into ``out``,
    in full or not at all."""
    from ejecta.plotting.grappler import save_capture_figures
    from ejecta.results import staged_output, write_manifest

    with staged_output(out, "grapple run") as tmp:
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2))
        files = (
            save_capture_figures(
                model, log, tmp, animation=animation, sim_time_s=summary.get("sim_time_s")
            )
            if figures
            else []
        )
        write_manifest(
            tmp,
            seed=model.scenario.seed,
            config=model.scenario,
            command="grapple run",
            extra={"files": [Path(f).name for f in files]},
        )
    return Path(out)


def run_design_search(out: Path, **options: Any) -> pd.DataFrame:
    """:func:`~ejecta.grappler.search.run_search` into ``out``, then the capture-mass plot."""
    from ejecta.plotting.grappler import capture_vs_mass

    table = run_search(out, **options)
    meta = json.loads((Path(out) / "search.json").read_text())
    fig = capture_vs_mass(table, shipped_mass_kg=meta["shipped_member"]["mass_kg"])
    fig.savefig(Path(out) / "capture_vs_mass.png", dpi=120)
    return table

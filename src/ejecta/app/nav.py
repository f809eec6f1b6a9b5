"""Navigation studies: a filter's Monte Carlo or the observability study, written to a folder.

The application side of ``ejecta nav run`` / ``study``: :mod:`ejecta.nav` runs the filters;
this module writes ``summary.json``, ``history.parquet``, ``truth.parquet``, the figures (the
paper's Figures 5-6 and the NEES/NIS consistency plot) and ``manifest.json``, in full or not at
all.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ejecta.nav.config import NavRunConfig
from ejecta.nav.study import STUDY_POINTS, observability_study
from ejecta.results import staged_output, write_manifest, write_table

__all__ = ["run_and_write", "run_study"]


def run_and_write(cfg: NavRunConfig, out: Path, *, figures: bool) -> dict:
    """Run the filter's Monte Carlo and write the results folder; returns the summary."""
    from ejecta.nav import run_tracking

    res = run_tracking(cfg)
    with staged_output(out, "nav run") as tmp:
        return _write(cfg, res, tmp, figures=figures)


def _write(cfg: NavRunConfig, res: dict, out: Path, *, figures: bool) -> dict:
    summary, truth = res["summary"], res["truth"]
    write_table(res["history"], out / "history.parquet")
    cols = {"t_s": truth.times}
    for name, x in (("sc", truth.x_s), ("p", truth.x_p)):
        for i, c in enumerate(("rx", "ry", "rz", "vx", "vy", "vz")):
            cols[f"{name}_{c}"] = x[:, i]
    write_table(pd.DataFrame(cols), out / "truth.parquet")
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    write_manifest(out, seed=cfg.seed, config=cfg, command="nav run", extra={"summary": summary})
    if figures:
        import matplotlib.pyplot as plt

        from ejecta.plotting.nav import plot_consistency, plot_errors, plot_trajectories

        kw = {}
        if truth.body is not None:
            kw = {"vertices": truth.body.shape.vertices, "faces": truth.body.shape.faces}
        for name, fig in (
            (
                "fig5_trajectories.png",
                plot_trajectories(
                    truth.x_s[:, :3], truth.x_p[:, :3], radius=truth.surface_radius, **kw
                ),
            ),
            ("fig6_errors.png", plot_errors(res["history"], 0)),
            ("consistency.png", plot_consistency(res["history"], summary)),
        ):
            fig.savefig(out / name, dpi=110)
            plt.close(fig)
    return summary


def run_study(
    out: str | Path, *, runs: int = 10, seed: int = 0, filter_name: str | None = None
) -> pd.DataFrame:
    """Run :func:`ejecta.nav.study.observability_study`; write ``study.parquet``, ``study.json``
    and ``manifest.json`` into ``out``."""
    from ejecta.nav import DEFAULT_FILTER

    with staged_output(out, "nav study") as tmp:
        df = observability_study(runs=runs, seed=seed, filter=filter_name)
        write_table(df, tmp / "study.parquet")
        (tmp / "study.json").write_text(df.to_json(orient="records", indent=2))
        write_manifest(
            tmp,
            seed=seed,
            config={
                "runs": runs,
                "filter": filter_name or DEFAULT_FILTER,
                "points": [(g, lab, str(c)) for g, lab, c in STUDY_POINTS],
            },
            command="nav study",
        )
    return df

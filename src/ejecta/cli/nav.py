"""``ejecta nav``: line-of-sight navigation Monte Carlo and observability study."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from ejecta.config import ConfigError, load_toml

app = typer.Typer(help="Line-of-sight navigation of spacecraft and particle.", no_args_is_help=True)

#: built-in scenarios for --scenario
PRESETS = ("paper",)


def _load(scenario_file: Path | None, scenario: str) -> object:
    from ejecta.nav.config import NavRunConfig

    if scenario_file is not None:
        return load_toml(scenario_file, NavRunConfig, section="nav")
    if scenario not in PRESETS:
        raise typer.BadParameter(f"--scenario must be one of {PRESETS}, got {scenario!r}")
    return NavRunConfig()


def _run_and_write(cfg: object, out: Path, *, figures: bool) -> dict:
    import pandas as pd

    from ejecta.nav import run_tracking
    from ejecta.results import write_manifest, write_table

    res = run_tracking(cfg)
    summary, truth = res["summary"], res["truth"]
    out.mkdir(parents=True, exist_ok=True)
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


@app.command("run")
def run_cmd(
    scenario_file: Path | None = typer.Argument(None, help="Scenario TOML with a [nav] table."),
    scenario: str = typer.Option(
        "paper", "--scenario", help=f"Built-in scenario: {', '.join(PRESETS)}."
    ),
    filter_name: str | None = typer.Option(
        None, "--filter", help="Filter name (see `ejecta nav filters`)."
    ),
    runs: int | None = typer.Option(None, "--runs", min=1, help="Monte Carlo runs (default 50)."),
    seed: int | None = typer.Option(None, "--seed", min=0, help="Root seed."),
    out: Path = typer.Option(Path("results/nav"), "--out", help="Output folder."),
    workers: int | None = typer.Option(None, "--workers", min=1, help="Dask workers."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write PNG figures."),
) -> None:
    """Monte Carlo of one filter: summary.json, history.parquet, truth.parquet, figures."""
    from ejecta.nav import FILTERS

    try:
        cfg = _load(scenario_file, scenario)
    except ConfigError as err:
        raise typer.BadParameter(str(err)) from None
    changes = {
        k: v
        for k, v in (("filter", filter_name), ("runs", runs), ("seed", seed), ("workers", workers))
        if v is not None
    }
    if filter_name is not None and filter_name not in FILTERS:
        raise typer.BadParameter(f"--filter must be one of {sorted(FILTERS)}, got {filter_name!r}")
    cfg = cfg.model_copy(update=changes)
    summary = _run_and_write(cfg, out, figures=figures)
    keys = (
        "filter",
        "anees",
        "anees_band",
        "anis",
        "anis_band",
        "final_position_error_m",
        "track_hours",
    )
    typer.echo(json.dumps({k: summary[k] for k in keys}, indent=2))


@app.command("filters")
def filters_cmd() -> None:
    """List the registered filters."""
    from ejecta.nav import DEFAULT_FILTER, FILTERS

    for name, spec in FILTERS.items():
        mark = " (default)" if name == DEFAULT_FILTER else ""
        typer.echo(f"{name:12s} {spec.description}{mark}")


@app.command("study")
def study_cmd(
    out: Path = typer.Option(Path("results/nav_study"), "--out", help="Output folder."),
    runs: int = typer.Option(10, "--runs", min=1, help="Runs per study point."),
    seed: int = typer.Option(0, "--seed", min=0, help="Root seed."),
    filter_name: str | None = typer.Option(
        None, "--filter", help="Filter (default: the consistent one)."
    ),
) -> None:
    """Observability study: convergence time and final error vs noise, frame rate, orbit,
    Bennu-centre line of sight and one small manoeuvre (writes study.parquet and study.json)."""
    from ejecta.nav.study import observability_study

    df = observability_study(runs=runs, seed=seed, filter=filter_name, out=out)
    typer.echo(df.to_string(index=False))

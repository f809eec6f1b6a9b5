"""``ejecta nav``: line-of-sight navigation Monte Carlo and observability study."""

from __future__ import annotations

from pathlib import Path

import typer

from ejecta.cli._common import (
    deprecated_option,
    emit_summary,
    figures_option,
    json_option,
    out_option,
    scenario_argument,
    seed_option,
    take_deprecated,
    workers_option,
)
from ejecta.config import apply_overrides, load_toml

app = typer.Typer(help="Line-of-sight navigation of spacecraft and particle.", no_args_is_help=True)

#: built-in scenarios for --scenario
PRESETS = ("paper",)


def _load(scenario_file: Path | None, preset: str) -> object:
    from ejecta.nav.config import NavRunConfig

    if scenario_file is not None:
        return load_toml(scenario_file, NavRunConfig, section="nav")
    if preset not in PRESETS:
        raise typer.BadParameter(f"must be one of {PRESETS}, got {preset!r}", param_hint="--preset")
    return NavRunConfig()


@app.command("run")
def run_cmd(
    scenario_file: Path | None = scenario_argument("Scenario TOML with a [nav] table."),
    preset: str = typer.Option(
        "paper", "--preset", help=f"Built-in scenario when no file is given: {', '.join(PRESETS)}."
    ),
    scenario: str | None = deprecated_option("--scenario", "--preset"),
    filter_name: str | None = typer.Option(
        None, "--filter", help="Filter name (see `ejecta nav filters`)."
    ),
    runs: int | None = typer.Option(None, "--runs", min=1, help="Monte Carlo runs (default 50)."),
    seed: int | None = seed_option(),
    out: Path = out_option(Path("results/nav")),
    workers: int | None = workers_option(),
    figures: bool = figures_option(),
    as_json: bool = json_option(),
) -> None:
    """Monte Carlo of one filter: summary.json, history.parquet, truth.parquet, figures."""
    from ejecta.app.nav import run_and_write
    from ejecta.results import check_out_dir

    preset = take_deprecated(scenario, "--scenario", "--preset", preset)
    cfg = _load(scenario_file, preset)
    changes = {
        k: v
        for k, v in (("filter", filter_name), ("runs", runs), ("seed", seed), ("workers", workers))
        if v is not None
    }
    cfg = apply_overrides(cfg, changes, source="nav run options")
    check_out_dir(out, "nav run")
    summary = run_and_write(cfg, out, figures=figures)
    keys = (
        "filter",
        "anees",
        "anees_band",
        "anis",
        "anis_band",
        "final_position_error_m",
        "track_hours",
    )
    emit_summary({k: summary[k] for k in keys}, as_json)


@app.command("filters")
def filters_cmd() -> None:
    """List the registered filters."""
    from ejecta.nav import DEFAULT_FILTER, FILTERS

    for name, spec in FILTERS.items():
        text = spec.description.replace("(default)", "").replace(", default)", ")").strip()
        mark = " (default)" if name == DEFAULT_FILTER else ""
        typer.echo(f"{name:12s} {text}{mark}")


@app.command("study")
def study_cmd(
    out: Path = out_option(Path("results/nav_study")),
    runs: int = typer.Option(10, "--runs", min=1, help="Runs per study point."),
    seed: int = seed_option(0),
    filter_name: str | None = typer.Option(
        None, "--filter", help="Filter (default: the consistent one)."
    ),
) -> None:
    """Observability study: convergence time and final error vs noise, frame rate, orbit,
    Bennu-centre line of sight and one small manoeuvre (writes study.parquet and study.json)."""
    from ejecta.app.nav import run_study

    df = run_study(out, runs=runs, seed=seed, filter_name=filter_name)
    typer.echo(df.to_string(index=False))

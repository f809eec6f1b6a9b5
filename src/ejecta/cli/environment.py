"""``ejecta environment``: ejected-particle populations and what a camera sees."""

from __future__ import annotations

import json
from pathlib import Path

import typer

app = typer.Typer(
    help="Ejecta environment: launch model, particle populations, observation.",
    no_args_is_help=True,
)


def _progress_bar(total_label: str):  # noqa: ANN202 - rich objects
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    return Progress(
        f"[bold]{total_label}",
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        transient=False,
    )


@app.command("demo")
def demo_cmd(
    out: Path = typer.Option(Path("results/demo"), "--out", help="Output folder."),
    n: int = typer.Option(300, "--n", min=1, max=100_000, help="Approximate particle count."),
    seed: int = typer.Option(0, "--seed", min=0, help="Root seed."),
    hours: float = typer.Option(
        48.0, "--hours", min=0.1, max=720.0, help="Longest flight followed [h]."
    ),
) -> None:
    """Launch a few hundred particles from the default body with a simple speed distribution,
    propagate them to their outcome, write particles.parquet, manifest.json and figures."""
    from ejecta.environment.demo import run_demo

    with _progress_bar("propagating") as bar:
        task = bar.add_task("particles", total=None)

        def cb(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        summary = run_demo(out, n=n, seed=seed, t_max_h=hours, progress=cb)
    typer.echo(json.dumps(summary, indent=2, default=str))


@app.command("run")
def run_cmd(
    scenario: Path | None = typer.Argument(
        None, help="Scenario TOML with an environment table (optional)."
    ),
    preset: str | None = typer.Option(None, "--preset", help="paper | literature."),
    days: float | None = typer.Option(None, "--days", min=0.001, help="Days of launches."),
    seed: int | None = typer.Option(None, "--seed", min=0, help="Root seed."),
    workers: int | None = typer.Option(None, "--workers", min=1, help="Local dask workers."),
    scheduler: str | None = typer.Option(None, "--scheduler", help="Existing dask scheduler."),
    shape: Path | None = typer.Option(None, "--shape", help="OBJ shape file (km)."),
    out: Path = typer.Option(Path("results/environment"), "--out", help="Output folder."),
    figures: bool = typer.Option(True, "--figures/--no-figures", help="Write figures."),
) -> None:
    """Run a population: draw launches, propagate, observe; write particles.parquet,
    manifest.json, summary.json and figures."""
    from ejecta.config import ConfigError
    from ejecta.environment.runner import load_scenario, run_and_write

    if preset is not None and preset not in ("paper", "literature"):
        raise typer.BadParameter(f"--preset must be 'paper' or 'literature', got {preset!r}")
    try:
        sc = load_scenario(scenario)
    except ConfigError as err:
        raise typer.BadParameter(str(err)) from None
    overrides = {
        "preset": preset,
        "days": days,
        "seed": seed,
        "workers": workers,
        "scheduler": scheduler,
        "shape_path": str(shape) if shape else None,
    }
    with _progress_bar("propagating") as bar:
        task = bar.add_task("particles", total=None)

        def cb(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        summary = run_and_write(
            sc, out, overrides=overrides, figures=figures, progress=cb, command="environment run"
        )
    typer.echo(json.dumps(summary, indent=2, default=str))

"""``ejecta environment``: ejected-particle populations and what a camera sees."""

from __future__ import annotations

from pathlib import Path

import typer

from ejecta.cli._common import (
    emit_summary,
    figures_option,
    json_option,
    out_option,
    scenario_argument,
    scheduler_option,
    seed_option,
    workers_option,
)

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
    out: Path = out_option(Path("results/demo")),
    n: int = typer.Option(300, "--n", min=1, max=100_000, help="Approximate particle count."),
    seed: int = seed_option(0),
    hours: float = typer.Option(
        48.0, "--hours", min=0.1, max=720.0, help="Longest flight followed [h]."
    ),
    as_json: bool = json_option(),
) -> None:
    """Launch a few hundred particles from the default body with a simple speed distribution,
    propagate them to their outcome, write particles.parquet, manifest.json and figures."""
    from ejecta.app.environment import run_demo

    with _progress_bar("propagating") as bar:
        task = bar.add_task("particles", total=None)

        def cb(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        summary = run_demo(out, n=n, seed=seed, t_max_h=hours, progress=cb)
    emit_summary(summary, as_json)


@app.command("run")
def run_cmd(
    scenario: Path | None = scenario_argument("Scenario TOML with an [environment] table."),
    preset: str | None = typer.Option(None, "--preset", help="paper | literature."),
    days: float | None = typer.Option(None, "--days", min=0.001, help="Days of launches."),
    seed: int | None = seed_option(),
    workers: int | None = workers_option(),
    scheduler: str | None = scheduler_option(),
    shape: Path | None = typer.Option(None, "--shape", help="OBJ shape file (km)."),
    out: Path = out_option(Path("results/environment")),
    figures: bool = figures_option(),
    as_json: bool = json_option(),
) -> None:
    """Run a population: draw launches, propagate, observe; write particles.parquet,
    manifest.json, summary.json and figures."""
    from ejecta.app.environment import load_scenario, resolve_scenario, run_and_write
    from ejecta.results import check_out_dir

    if preset is not None and preset not in ("paper", "literature"):
        raise typer.BadParameter(f"--preset must be 'paper' or 'literature', got {preset!r}")
    sc = load_scenario(scenario)
    overrides = {
        "preset": preset,
        "days": days,
        "seed": seed,
        "workers": workers,
        "scheduler": scheduler,
        "shape_path": str(shape) if shape else None,
    }
    # Every input is checked before the progress bar starts or any folder is made.
    sc = resolve_scenario(sc, overrides)
    check_out_dir(out, "environment run")
    with _progress_bar("propagating") as bar:
        task = bar.add_task("particles", total=None)

        def cb(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        summary = run_and_write(sc, out, figures=figures, progress=cb, command="environment run")
    emit_summary(summary, as_json)

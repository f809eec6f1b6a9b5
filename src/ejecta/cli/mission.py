"""``ejecta mission``: capture campaigns (many attempts on Dask) and days of activity."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from ejecta.config import ConfigError

app = typer.Typer(
    help="Capture campaigns: attempts on Dask, days of activity.", no_args_is_help=True
)


def _fail(err: Exception) -> None:
    typer.echo(f"error: {err}", err=True)
    raise typer.Exit(code=2)


@app.command("run")
def run_cmd(
    scenario: Path | None = typer.Argument(
        None, help="Scenario TOML (default: built-in defaults)."
    ),
    events: int | None = typer.Option(None, "--events", "-n", help="Number of attempts."),
    seed: int | None = typer.Option(None, "--seed", "-s", help="Root seed."),
    workers: int = typer.Option(1, "--workers", "-w", help="Local dask worker processes."),
    scheduler: str | None = typer.Option(None, "--scheduler", help="Existing dask scheduler."),
    out: Path = typer.Option(Path("results/mission"), "--out", "-o", help="Campaign folder."),
    resume: Path | None = typer.Option(None, "--resume", help="Resume the campaign in DIR."),
    batch_size: int | None = typer.Option(None, "--batch-size", help="Attempts per task/file."),
    report: bool = typer.Option(False, "--report/--no-report", help="Write the HTML report."),
    progress: bool = typer.Option(True, "--progress/--no-progress", help="Progress bar."),
) -> None:
    """Run N capture attempts and stream them to DIR/attempts.parquet (+ manifest.json)."""
    from ejecta.mission.campaign import run_campaign
    from ejecta.mission.config import load_scenario

    try:
        if resume is not None:
            scen = None
            if scenario is not None or events is not None or seed is not None:
                scen = load_scenario(
                    scenario,
                    **{
                        "campaign.events": events,
                        "campaign.seed": seed,
                        "campaign.batch_size": batch_size,
                    },
                )
            out = resume
        else:
            scen = load_scenario(
                scenario,
                **{
                    "campaign.events": events,
                    "campaign.seed": seed,
                    "campaign.batch_size": batch_size,
                },
            )
        res = run_campaign(
            scen,
            out,
            workers=workers,
            scheduler=scheduler,
            resume=resume is not None,
            progress=progress,
        )
    except (ConfigError, ValueError) as err:
        _fail(err)
        return
    typer.echo(
        f"{res.n_attempts} attempts, {res.n_success} captured and returned "
        f"({100 * res.success_rate:.1f}%) -> {res.out_dir}"
    )
    if report:
        from ejecta.mission.report import write_report

        path = write_report(out)
        typer.echo(f"report: {path}")


@app.command("days")
def days_cmd(
    scenario: Path | None = typer.Argument(None, help="Scenario TOML (default: built-in)."),
    days: float | None = typer.Option(None, "--days", "-d", help="Days of activity."),
    replicates: int | None = typer.Option(None, "--replicates", "-r", help="Repeats per variant."),
    seed: int | None = typer.Option(None, "--seed", "-s", help="Root seed."),
    workers: int = typer.Option(1, "--workers", "-w", help="Local dask worker processes."),
    scheduler: str | None = typer.Option(None, "--scheduler", help="Existing dask scheduler."),
    out: Path = typer.Option(Path("results/mission_days"), "--out", "-o", help="Output folder."),
) -> None:
    """D days of Bennu activity with the whole fleet; samples returned per week per variant."""
    from ejecta.mission.config import load_scenario
    from ejecta.mission.days import run_days

    try:
        scen = load_scenario(
            scenario, **{"days.days": days, "days.replicates": replicates, "campaign.seed": seed}
        )
        summary = run_days(scen, out, workers=workers, scheduler=scheduler)
    except (ConfigError, ValueError) as err:
        _fail(err)
        return
    typer.echo(summary.to_string(index=False))
    typer.echo(f"-> {out}")


@app.command("attempt")
def attempt_cmd(
    scenario: Path | None = typer.Argument(None, help="Scenario TOML (default: built-in)."),
    index: int = typer.Option(0, "--index", "-i", help="Attempt number."),
    seed: int | None = typer.Option(None, "--seed", "-s", help="Root seed."),
) -> None:
    """Run one attempt in this process and print its row as JSON."""
    from ejecta.mission.attempt import run_attempt
    from ejecta.mission.config import load_scenario

    try:
        scen = load_scenario(scenario, **{"campaign.seed": seed})
        row = run_attempt(scen, index)
    except (ConfigError, ValueError) as err:
        _fail(err)
        return
    typer.echo(
        json.dumps({k: (None if v != v else v) for k, v in row.items()}, indent=1, default=float)
    )

"""``ejecta report DIR``: the HTML report (and PNG figures) of a campaign folder."""

from __future__ import annotations

from pathlib import Path

import typer


def report_cmd(
    directory: Path = typer.Argument(..., help="Campaign folder (from `ejecta mission run`)."),
    out: Path | None = typer.Option(
        None, "--out", "-o", help="Report folder (default DIR/report)."
    ),
    representative: int | None = typer.Option(
        None, "--attempt", help="Attempt shown in the timeline and 3D view (default: automatic)."
    ),
) -> None:
    """Write DIR/report/index.html with figures from a campaign folder."""
    from ejecta.mission.report import write_report

    try:
        path = write_report(directory, out, representative=representative)
    except (FileNotFoundError, ValueError) as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(code=2) from None
    typer.echo(f"report: {path}")

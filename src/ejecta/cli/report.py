"""``ejecta report DIR``: the HTML report (and PNG figures) of a campaign folder."""

from __future__ import annotations

from pathlib import Path

import typer

from ejecta.cli._common import out_option


def report_cmd(
    directory: Path = typer.Argument(..., help="Campaign folder (from `ejecta mission run`)."),
    out: Path | None = out_option(None, "Report folder (default DIR/report)."),
    representative: int | None = typer.Option(
        None, "--attempt", help="Attempt shown in the timeline and 3D view (default: automatic)."
    ),
) -> None:
    """Write DIR/report/index.html with figures from a campaign folder."""
    from ejecta.app.report import write_report

    path = write_report(directory, out, representative=representative)
    typer.echo(f"report: {path}")

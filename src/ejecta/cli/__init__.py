"""The ``ejecta`` command line: parses options, loads a config, calls the API. Nothing else.

Each room's sub-commands live in their own module here and are mounted below.
"""

from __future__ import annotations

import typer

from ejecta import __version__
from ejecta.cli._common import RoomGroup

app = typer.Typer(
    name="ejecta",
    help="Design and simulate missions that capture particles ejected by active asteroids.",
    no_args_is_help=True,
    add_completion=False,
    # Plain help text: rich markup would swallow every unit written in square brackets ("[m]").
    # Sub-apps inherit this setting from the root.
    rich_markup_mode=None,
    # One error style: user errors from any room print "error: ..." and exit 2.
    cls=RoomGroup,
)


def _version_callback(value: bool) -> None:
    if value:
        typer.echo(f"ejecta {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: bool = typer.Option(
        False, "--version", callback=_version_callback, is_eager=True, help="Print the version."
    ),
) -> None:
    """ejecta command line."""


# Sub-command groups, one module per room (each defines ``app = typer.Typer(...)``).
# Keep this list sorted; add one line per room.
from ejecta.cli import body as _body  # noqa: E402

app.add_typer(_body.app, name="body")
from ejecta.cli import cache as _cache  # noqa: E402

app.add_typer(_cache.app, name="cache")
from ejecta.cli import environment as _environment  # noqa: E402

app.add_typer(_environment.app, name="environment")
from ejecta.cli import mission as _mission  # noqa: E402
from ejecta.cli import report as _report  # noqa: E402

app.add_typer(_mission.app, name="mission")
app.command("report")(_report.report_cmd)
from ejecta.cli import lambert as _lambert  # noqa: E402

app.add_typer(_lambert.app, name="lambert")
from ejecta.cli import nav as _nav  # noqa: E402

app.add_typer(_nav.app, name="nav")
from ejecta.cli import thrusters as _thrusters  # noqa: E402

app.add_typer(_thrusters.app, name="thrusters")
from ejecta.cli import grapple as _grapple  # noqa: E402

app.add_typer(_grapple.app, name="grapple")
from ejecta.cli import guidance as _guidance  # noqa: E402

app.add_typer(_guidance.app, name="guidance")
from ejecta.cli import table as _table  # noqa: E402

app.add_typer(_table.app, name="table")

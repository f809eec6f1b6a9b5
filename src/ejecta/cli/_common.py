"""What every room of the command line shares: one error style and the user-error boundary.

A user error (a bad option value, a malformed scenario or shape file, a missing input file, an
impossible configuration) prints ONE line ``error: <what is wrong>`` on stderr and exits with
status 2, whatever room raised it. The rooms raise ordinary exceptions (``ValueError`` and its
subclasses ``ConfigError``, ``MeshError``, ``LambertError``, pydantic's ``ValidationError``;
``OSError`` for files); :class:`RoomGroup` turns them into that line at the top of the command
tree, so no room needs its own ``try``. Set ``EJECTA_DEBUG=1`` to get the Python traceback
instead (for a bug report).
"""

from __future__ import annotations

import os
import sys
import zipfile
from typing import Any

import typer
from typer.core import TyperGroup

#: Exceptions that a user can cause with input; anything else is a bug and keeps its traceback.
USER_ERRORS: tuple[type[BaseException], ...] = (
    ValueError,  # ConfigError, MeshError, LambertError, ValidationError, JSON/TOML decode errors
    FileNotFoundError,
    FileExistsError,
    IsADirectoryError,
    NotADirectoryError,
    PermissionError,
    zipfile.BadZipFile,  # a corrupt .npz
    EOFError,  # a truncated .npz / pickle
)

#: Exit status of every user error (the usage-error status of click and POSIX tools).
USER_ERROR_EXIT = 2


def one_line(message: str) -> str:
    """Fold a multi-line message (e.g. a scenario's list of bad keys) into one line."""
    parts = [p.strip() for p in str(message).splitlines() if p.strip()]
    text = "; ".join(parts) if parts else "invalid input"
    return text.replace(":;", ":")


class UserError(typer.Exit):
    """Raised to stop a command after printing its one-line error (exit status 2)."""

    def __init__(self, message: str) -> None:
        typer.echo(f"error: {one_line(message)}", err=True)
        super().__init__(code=USER_ERROR_EXIT)


class RoomGroup(TyperGroup):
    """Root command group: the user-error boundary of every sub-command.

    Usage errors (a bad option type, a missing argument) and room exceptions in
    :data:`USER_ERRORS` print ``error: ...`` on one line and exit with status 2.
    """

    def invoke(self, ctx: typer.Context) -> Any:  # noqa: D102
        try:
            return super().invoke(ctx)
        except typer.Exit:
            raise
        except Exception as err:  # noqa: BLE001 - filtered just below
            if os.environ.get("EJECTA_DEBUG"):
                raise
            usage, no_args_help = _usage_error_types()
            if isinstance(err, no_args_help):
                raise  # "ejecta ROOM" alone shows the room's help
            if isinstance(err, usage):
                where = err.ctx.command_path if getattr(err, "ctx", None) else ctx.command_path
                raise UserError(f"{where}: {err.format_message()}") from None
            if isinstance(err, USER_ERRORS):
                raise UserError(_message(err)) from None
            raise


def _message(err: BaseException) -> str:
    """The user-facing text of an error: pydantic's own text (with its URL) is replaced by the
    dotted keys and problems, as scenario files report them."""
    from pydantic import ValidationError

    from ejecta.config import format_validation_error

    if isinstance(err, ValidationError):
        return format_validation_error(err, err.title)
    return str(err) or type(err).__name__


def _usage_error_types() -> tuple[type[BaseException], type[BaseException]]:
    """click's usage-error classes (typer >= 0.20 vendors click as ``typer._click``)."""
    try:
        from typer._click import exceptions as exc
    except ImportError:  # older typer on the real click
        from click import exceptions as exc  # type: ignore[no-redef]
    return exc.UsageError, getattr(exc, "NoArgsIsHelpError", ())


def interrupted(done: int, total: int, resume: str) -> None:
    """Print what an interrupt left (attempts done of total) and the command that resumes it."""
    typer.echo(f"interrupted: {done} of {total} done; resume with: {resume}", err=True)
    sys.stderr.flush()


# ---------------------------------------------------------------------------------------------
# Option conventions shared by every room (issue 18): the same names, short flags and defaults.
# Each room builds its options from these factories instead of spelling them itself.

#: Default of --workers in every room when neither the option nor the scenario sets it.
DEFAULT_WORKERS = 1


def scenario_argument(help_text: str = "Scenario TOML file (optional).") -> Any:
    """The positional SCENARIO file every room takes first."""
    return typer.Argument(None, help=help_text, show_default=False)


def out_option(default: Any, help_text: str = "Output folder.") -> Any:
    """``--out/-o``: where a command writes."""
    return typer.Option(default, "--out", "-o", help=help_text)


def seed_option(default: int | None = None, help_text: str = "Root seed.") -> Any:
    """``--seed/-s``: the root seed (``None``: the scenario's)."""
    return typer.Option(default, "--seed", "-s", min=0, help=help_text)


def workers_option(help_text: str | None = None) -> Any:
    """``--workers/-w``: local dask worker processes (default: the scenario's, else 1)."""
    return typer.Option(
        None,
        "--workers",
        "-w",
        min=1,
        help=help_text
        or f"Local worker processes (default: the scenario's, else {DEFAULT_WORKERS}).",
    )


def scheduler_option() -> Any:
    """``--scheduler``: address of a running dask scheduler (``tcp://host:8786``)."""
    return typer.Option(
        None, "--scheduler", help="Address of a running dask scheduler (tcp://host:8786)."
    )


def json_option() -> Any:
    """``--json/-j``: print the summary as JSON (default: one ``key value`` line each)."""
    return typer.Option(False, "--json", "-j", help="Print the summary as JSON.")


def figures_option(default: bool = True) -> Any:
    """``--figures/--no-figures``: write the PNG (and HTML) figures."""
    return typer.Option(default, "--figures/--no-figures", help="Write figures.")


def deprecated_option(old: str, new: str) -> Any:
    """A hidden old spelling ``old`` kept for one release; :func:`take_deprecated` warns."""
    return typer.Option(None, old, hidden=True, help=f"Deprecated: use {new}.")


def take_deprecated(value: Any, old: str, new: str, current: Any = None) -> Any:
    """The value of a deprecated option (with a warning) when given, else ``current``."""
    if value is None:
        return current
    typer.echo(f"warning: {old} is deprecated and will be removed; use {new}", err=True)
    return value


def emit_sections(sections: dict[str, dict[str, Any]], as_json: bool) -> None:
    """Print per-case metrics: JSON with ``--json``, else a ``[case]`` header and one line per
    key (the thruster allocators, the table's cases)."""
    import json

    if as_json:
        typer.echo(json.dumps(sections, indent=2))
        return
    for name, metrics in sections.items():
        typer.echo(f"[{name}]")
        for k, v in metrics.items():
            typer.echo(f"  {k:32s} {v}")


def emit_summary(summary: dict[str, Any], as_json: bool) -> None:
    """Print a command's summary: JSON with ``--json``, else one aligned line per key."""
    import json

    if as_json:
        typer.echo(json.dumps(summary, indent=2, default=str))
        return
    width = max((len(str(k)) for k in summary), default=0)
    for k, v in summary.items():
        typer.echo(f"{str(k):{width}s}  {v}")

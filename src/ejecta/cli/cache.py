"""``ejecta cache``: the on-disk caches (compiled kernels, fast gravity fields)."""

from __future__ import annotations

import typer

from ejecta.cli._common import DEFAULT_WORKERS, deprecated_option, take_deprecated

app = typer.Typer(help="On-disk caches: compiled kernels and fast gravity fields.")


@app.command("warm")
def warm_cmd(
    shape: list[str] = typer.Option(
        [], "--shape", help="OBJ shape (km) whose fast field to build too; repeatable."
    ),
    workers: int = typer.Option(
        DEFAULT_WORKERS, "--workers", "-w", min=1, help="Worker processes."
    ),
    jobs: int | None = deprecated_option("--jobs", "--workers"),
) -> None:
    """Compile the numba kernels and build the fast fields once, before a parallel run."""
    jobs = take_deprecated(jobs, "--jobs", "--workers", workers)
    from ejecta.kernel_binding import cache_root
    from ejecta.warmup import warm_caches

    def report(kind: str, arg: str | None, seconds: float) -> None:
        typer.echo(f"{kind:12s} {arg or 'default':50s} {seconds:7.1f} s")

    try:
        warm_caches(shape, jobs=jobs, report=report)
    except ValueError as err:
        raise typer.BadParameter(str(err)) from None
    typer.echo(f"caches under {cache_root()}")


@app.command("path")
def path_cmd() -> None:
    """Print the cache folder ($EJECTA_CACHE_DIR or ~/.cache/ejecta)."""
    from ejecta.kernel_binding import cache_root

    typer.echo(str(cache_root()))

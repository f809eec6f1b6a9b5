"""``ejecta grapple``: one capture simulation, or a capture-envelope sweep."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import typer

app = typer.Typer(
    help="Grappler capture simulation (MuJoCo) and capture envelopes.", no_args_is_help=True
)


def _jsonable(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, list):
        return [_jsonable(x) for x in v]
    return v


@app.command("run")
def run_cmd(
    scenario: Path | None = typer.Argument(None, help="Scenario TOML ([grapple] table)."),
    rock_size: float | None = typer.Option(None, "--rock-size", help="Rock diameter [m]."),
    offset: float | None = typer.Option(None, "--offset", help="Lateral offset [m]."),
    spin: float | None = typer.Option(None, "--spin", help="Rock spin rate [rad/s]."),
    rel_speed: float | None = typer.Option(None, "--rel-speed", help="Closing speed [m/s]."),
    seed: int | None = typer.Option(None, "--seed", help="Root seed (rock shape, attitude)."),
    strategy: str | None = typer.Option(
        None, "--strategy", help="Deployment strategy: ripple, sequential or naive."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as JSON only."),
    out: Path | None = typer.Option(
        None, "--out", help="Folder for figures, animation, summary and manifest."
    ),
    gif: bool = typer.Option(False, "--gif", help="Also write an animation (with --out)."),
) -> None:
    """Simulate one capture and print its summary (captured, forces, time, energy)."""
    from ejecta.config import ConfigError, load_toml
    from ejecta.grappler import GrappleScenario, run_capture

    try:
        sc = load_toml(scenario, GrappleScenario, section="grapple") if scenario else None
        res = run_capture(
            sc,
            rock_size=rock_size,
            offset=offset,
            spin=spin,
            rel_speed=rel_speed,
            seed=seed,
            strategy=strategy,
            return_log=out is not None,
        )
    except ConfigError as err:
        raise typer.BadParameter(str(err)) from None
    log = res.pop("log", None)
    gm = res.pop("model", None)
    summary = {k: _jsonable(v) for k, v in res.items()}
    if out is not None and log is not None and gm is not None:
        from ejecta.plotting.grappler import save_capture_figures
        from ejecta.results import write_manifest

        out.mkdir(parents=True, exist_ok=True)
        (out / "summary.json").write_text(json.dumps(summary, indent=2))
        files = save_capture_figures(gm, log, out, animation=gif)
        write_manifest(
            out,
            seed=gm.scenario.seed,
            config=gm.scenario,
            command="grapple run",
            extra={"files": [str(f) for f in files]},
        )
    if as_json:
        typer.echo(json.dumps(summary))
        return
    for k in (
        "captured",
        "reason",
        "peak_contact_force_n",
        "holding_force_n",
        "time_to_capture_s",
        "drive_energy_j",
        "sweep_beyond_m",
        "realtime_factor",
    ):
        typer.echo(f"{k:22s} {summary[k]}")


def _floats(text: str, name: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise typer.BadParameter(f"{name} must be comma-separated numbers, got {text!r}") from None


@app.command("envelope")
def envelope_cmd(
    scenario: Path | None = typer.Argument(
        None, help="Scenario TOML with a [grapple_envelope] table (grid and base scenario)."
    ),
    out: Path = typer.Option(Path("results/grapple_envelope"), "--out", help="Output folder."),
    offsets: str | None = typer.Option(None, help="Offsets [m], comma-separated."),
    spins: str | None = typer.Option(None, help="Spin rates [rad/s], comma-separated."),
    rel_speeds: str | None = typer.Option(None, help="Closing speeds [m/s], comma-separated."),
    diameters: str | None = typer.Option(None, help="Rock diameters [m], comma-separated."),
    strategies: str | None = typer.Option(None, help="Strategies, comma-separated."),
    repeats: int | None = typer.Option(None, help="Seeded repeats per grid point."),
    seed: int = typer.Option(0, help="Root seed."),
    workers: int = typer.Option(2, help="Local dask workers (1: in process)."),
    scheduler: str | None = typer.Option(None, help="Existing dask scheduler address."),
) -> None:
    """Sweep the capture envelope; write a Parquet table, a manifest and success maps."""
    from rich.progress import Progress

    from ejecta.config import ConfigError, load_toml, validate_config
    from ejecta.grappler.config import EnvelopeConfig
    from ejecta.grappler.envelope import summarise_designs, sweep
    from ejecta.plotting.grappler import success_map
    from ejecta.results import write_manifest, write_table

    try:
        cfg = (
            load_toml(scenario, EnvelopeConfig, section="grapple_envelope")
            if scenario
            else EnvelopeConfig()
        )
        data = cfg.model_dump()
        for name, text in (
            ("offsets", offsets),
            ("spins", spins),
            ("rel_speeds", rel_speeds),
            ("diameters", diameters),
        ):
            if text is not None:
                data[name] = _floats(text, name)
        if strategies is not None:
            data["strategies"] = [s.strip() for s in strategies.split(",") if s.strip()]
        if repeats is not None:
            data["repeats"] = repeats
        cfg = validate_config(EnvelopeConfig, data, source="command line")
    except ConfigError as err:
        raise typer.BadParameter(str(err)) from None
    with Progress() as bar:
        task = bar.add_task("captures", total=None)

        def _progress(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        df = sweep(cfg, seed=seed, workers=workers, scheduler=scheduler, progress=_progress)
    out.mkdir(parents=True, exist_ok=True)
    write_table(df, out / "envelope.parquet")
    designs = summarise_designs(df)
    designs.to_csv(out / "designs.csv", index=False)
    typer.echo(designs.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    figs = []
    for strat in sorted(df["strategy"].unique()):
        fig = success_map(df[df["strategy"] == strat], title=f"capture envelope ({strat})")
        path = out / f"success_map_{strat}.png"
        fig.savefig(path, dpi=120)
        figs.append(str(path))
    write_manifest(
        out,
        seed=seed,
        config=cfg,
        command="grapple envelope",
        extra={"cases": len(df), "captured": int(df["captured"].sum()), "figures": figs},
    )
    n_ok = int(df["captured"].sum())
    typer.echo(f"{len(df)} captures, {n_ok} captured; wrote {out / 'envelope.parquet'}")

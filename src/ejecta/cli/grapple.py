"""``ejecta grapple``: one capture simulation, or a capture-envelope sweep."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import typer

from ejecta.cli._common import (
    DEFAULT_WORKERS,
    figures_option,
    json_option,
    out_option,
    scheduler_option,
    seed_option,
    workers_option,
)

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
    seed: int | None = seed_option(None, "Root seed (rock shape, attitude)."),
    strategy: str | None = typer.Option(
        None, "--strategy", help="Deployment strategy: ripple, sequential or naive."
    ),
    design: str | None = typer.Option(
        None,
        "--design",
        help="Family member xs/s/m/l/xl, or 'auto' (default without a scenario): the design the "
        "mission sends for --rock-size.",
    ),
    as_json: bool = json_option(),
    out: Path | None = out_option(None, "Folder for figures, animation, summary and manifest."),
    figures: bool = figures_option(),
    gif: bool = typer.Option(False, "--gif", help="Also write an animation (with --out)."),
) -> None:
    """Simulate one capture and print its summary (captured, forces, time, energy)."""
    from ejecta.config import ConfigError, load_toml
    from ejecta.grappler import GrappleScenario, run_capture
    from ejecta.results import check_out_dir

    if out is not None:
        check_out_dir(out, "grapple run")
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
            design=design,
            return_log=out is not None,
        )
    except ConfigError as err:
        raise typer.BadParameter(str(err)) from None
    except ValueError as err:  # design name or a size outside the family
        raise typer.BadParameter(str(err)) from None
    log = res.pop("log", None)
    gm = res.pop("model", None)
    summary = {k: _jsonable(v) for k, v in res.items()}
    if out is not None and log is not None and gm is not None:
        from ejecta.app.grappler import write_capture

        write_capture(out, summary, gm, log, figures=figures, animation=gif)
    if as_json:
        typer.echo(json.dumps(summary))
        return
    for k in (
        "captured",
        "crushed",
        "reason",
        "design",
        "peak_contact_force_n",
        "peak_contact_pressure_pa",
        "holding_force_n",
        "time_to_capture_s",
        "drive_energy_j",
        "sweep_beyond_m",
        "realtime_factor",
    ):
        typer.echo(f"{k:26s} {summary[k]}")


def _family_envelope(
    out: Path,
    design: str,
    offsets: str | None,
    spins: str | None,
    rel_speeds: str | None,
    diameters: str | None,
    misaligns: str | None,
    rocks: int,
    seed: int,
    workers: int,
    scheduler: str | None,
) -> None:
    """``grapple envelope --design default``: the family envelope with n and Wilson intervals."""
    from rich.progress import Progress

    from ejecta.grappler.envelope import (
        FAMILY_GRID,
        envelope_from_cases,
        family_cases,
        run_cases,
        run_family_case,
        write_envelope,
    )
    from ejecta.results import write_table

    if design != "default":
        raise typer.BadParameter(f"--design must be 'default' (the shipped family), got {design!r}")
    if rocks < 1:
        raise typer.BadParameter(f"--rocks must be >= 1, got {rocks}")
    grid = dict(FAMILY_GRID)
    for name, text in (
        ("offset_m", offsets),
        ("spin_rad_s", spins),
        ("rel_speed_m_s", rel_speeds),
        ("diameter_m", diameters),
        ("misalign_deg", misaligns),
    ):
        if text is not None:
            grid[name] = tuple(_floats(text, name))
    try:
        cases = family_cases(grid, rocks=rocks, root_seed=seed)
    except ValueError as err:
        raise typer.BadParameter(str(err)) from None
    import pandas as pd

    with Progress() as bar:
        task = bar.add_task("captures", total=len(cases))

        def _progress(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        rows = run_cases(
            run_family_case, cases, workers=workers, scheduler=scheduler, progress=_progress
        )
    df = pd.DataFrame(rows)
    env = envelope_from_cases(df, grid, rocks, seed)
    path = out if out.suffix == ".csv" else out / "capture_envelope.csv"
    csv, meta = write_envelope(env, path)
    write_table(df, path.with_name(path.stem + "_cases.parquet"))
    k = int(df["captured"].sum())
    typer.echo(f"{len(df)} captures, {k} captured; wrote {csv} and {meta}")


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
    *,
    out: Path = out_option(Path("results/grapple_envelope")),
    offsets: str | None = typer.Option(None, help="Offsets [m], comma-separated."),
    spins: str | None = typer.Option(None, help="Spin rates [rad/s], comma-separated."),
    rel_speeds: str | None = typer.Option(None, help="Closing speeds [m/s], comma-separated."),
    diameters: str | None = typer.Option(None, help="Rock diameters [m], comma-separated."),
    strategies: str | None = typer.Option(None, help="Strategies, comma-separated."),
    repeats: int | None = typer.Option(None, help="Seeded repeats per grid point."),
    seed: int = seed_option(0),
    workers: int | None = workers_option(),
    scheduler: str | None = scheduler_option(),
    design: str | None = typer.Option(
        None,
        "--design",
        help="'default': measure the shipped design family's capture-probability envelope "
        "(--out FILE.csv, with FILE.json beside it) instead of a design sweep.",
    ),
    misaligns: str | None = typer.Option(
        None, help="(--design) spin-axis misalignments [deg], comma-separated."
    ),
    rocks: int = typer.Option(8, help="(--design) seeded rocks per cell (>= 8 for shipping)."),
) -> None:
    """Sweep the capture envelope; write a Parquet table, a manifest and success maps.

    With ``--design default`` it measures the shipped family's envelope instead; the shipped
    file is regenerated by
    ``ejecta grapple envelope --design default --out src/ejecta/data/capture_envelope.csv``.
    """
    from rich.progress import Progress

    workers = workers or DEFAULT_WORKERS
    if design is not None:
        _family_envelope(
            out,
            design,
            offsets,
            spins,
            rel_speeds,
            diameters,
            misaligns,
            rocks,
            seed,
            workers,
            scheduler,
        )
        return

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


@app.command("design")
def design_cmd(
    population: str = typer.Option("paper", "--population", help="paper or literature."),
    out: Path = out_option(Path("results/grapple_design")),
    workers: int | None = workers_option(),
    resume: Path | None = typer.Option(None, "--resume", help="Folder of an earlier search."),
    slot: str = typer.Option("s", "--slot", help="Family size slot to design (xs/s/m/l/xl)."),
    pop_size: int = typer.Option(6, "--pop-size", help="NSGA-II population."),
    generations: int = typer.Option(2, "--generations", help="NSGA-II generations."),
    contacts: int = typer.Option(6, "--contacts", help="Seeded contacts per design."),
    seed: int = seed_option(0),
) -> None:
    """pymoo design search (capture fraction vs mass) on dask; resumable; table and plot."""
    from rich.progress import Progress

    from ejecta.app.grappler import run_design_search

    workers = workers or DEFAULT_WORKERS
    if population not in ("paper", "literature"):
        raise typer.BadParameter(f"--population must be paper or literature, got {population!r}")
    for name, v in (
        ("--pop-size", pop_size),
        ("--generations", generations),
        ("--contacts", contacts),
        ("--workers", workers),
    ):
        if v < 1:
            raise typer.BadParameter(f"{name} must be >= 1, got {v}")
    if resume is not None and not resume.is_dir():
        raise typer.BadParameter(f"--resume: no such folder {resume}")
    with Progress() as bar:
        task = bar.add_task("design evaluations", total=pop_size * generations * contacts)

        def _progress(done: int, total: int) -> None:
            bar.update(task, completed=done, total=total)

        try:
            table = run_design_search(
                out,
                population=population,
                slot=slot,
                pop_size=pop_size,
                generations=generations,
                contacts=contacts,
                workers=workers,
                resume=resume,
                seed=seed,
                progress=_progress,
            )
        except ValueError as err:
            raise typer.BadParameter(str(err)) from None
    cols = [
        "scale",
        "n_arms",
        "n_links",
        "speed_factor",
        "torque_factor",
        "mass_kg",
        "stowed_radius_m",
        "n",
        "capture",
        "capture_lo",
        "feasible",
    ]
    typer.echo(
        table[[c for c in cols if c in table]].to_string(
            index=False, float_format=lambda v: f"{v:.3g}"
        )
    )
    typer.echo(f"wrote {out / 'designs.csv'} and {out / 'capture_vs_mass.png'}")


@app.command("population")
def population_cmd(
    population: str = typer.Option("paper", "--population", help="paper or literature."),
    envelope: Path | None = typer.Option(
        None, "--envelope", help="Envelope CSV (default: the shipped one)."
    ),
    samples: int = typer.Option(20000, "--samples", help="Seeded contacts drawn."),
    seed: int = seed_option(0, "Root seed of the contact sample."),
    as_json: bool = json_option(),
) -> None:
    """Population-weighted capture probability (95 % interval) and the per-size table."""
    from ejecta.grappler.envelope import CaptureEnvelope, load_default_envelope
    from ejecta.grappler.population import per_size_table, sample_contacts, weighted_capture

    if population not in ("paper", "literature"):
        raise typer.BadParameter(f"--population must be paper or literature, got {population!r}")
    if samples < 100:
        raise typer.BadParameter(f"--samples must be >= 100, got {samples}")
    env = CaptureEnvelope.from_csv(envelope) if envelope else load_default_envelope()
    res = weighted_capture(env, sample_contacts(population, samples, seed=seed))
    table = per_size_table(env, n=max(2000, samples // 5), seed=seed)
    if as_json:
        typer.echo(json.dumps({"population": population, **res, "per_size": table}))
        return
    typer.echo(
        f"{population}: capture probability {res['p']:.3f} "
        f"[{res['lo']:.3f}, {res['hi']:.3f}] (95 %, n_eff {res['n_eff']:.0f}); "
        f"outside the envelope {res['outside_fraction']:.4f}"
    )
    typer.echo(f"{'D [cm]':>7s} {'p':>6s} {'95% interval':>16s} {'peak p [MPa]':>13s}")
    for r in table:
        typer.echo(
            f"{100 * r['diameter_m']:7.1f} {r['p']:6.3f} [{r['lo']:.3f}, {r['hi']:.3f}] "
            f"{r.get('peak_pressure_pa', float('nan')) / 1e6:13.3f}"
        )

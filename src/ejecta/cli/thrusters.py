"""``ejecta thrusters``: check, design and simulate 6-DOF thruster layouts."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer

from ejecta.cli._common import (
    deprecated_option,
    emit_sections,
    figures_option,
    json_option,
    out_option,
    scenario_argument,
    seed_option,
    take_deprecated,
)

if TYPE_CHECKING:
    from ejecta.thrusters.geometry import ThrusterSet

app = typer.Typer(
    help="Thruster layouts: controllability, single-failure tolerance, design, time histories.",
    no_args_is_help=True,
)


def _load(layout: str) -> ThrusterSet:
    # Lazy import keeps ``--help`` fast.
    from ejecta.thrusters import load_layout

    try:
        return load_layout(layout)
    except (KeyError, FileNotFoundError, ValueError) as err:
        raise typer.BadParameter(str(err), param_hint="LAYOUT") from None


@app.command("check")
def check_cmd(
    layout: str = typer.Argument(..., help="Layout JSON file or the name of a shipped layout."),
    as_json: bool = json_option(),
    details: bool = typer.Option(
        True, "--details/--no-details", help="Per-failure axis authority and min fuel (LPs)."
    ),
) -> None:
    """Rank, positive spanning (LP, 12 directions), exact command-ball radii, each failure."""
    from ejecta.thrusters import check

    report = check(_load(layout), lp_details=details)
    if as_json:
        typer.echo(json.dumps(report, indent=2))
        return
    typer.echo(f"layout               {report['name']} ({report['n_thrusters']} thrusters)")
    for key in (
        "controllable",
        "fault_tolerant",
        "nominal_radius",
        "worst_failure_radius",
        "worst_failure_index",
        "rank",
        "lp_t",
        "twelve_direction",
        "tests_agree",
        "plume_ok",
    ):
        typer.echo(f"{key:20s} {report[key]}")
    typer.echo(f"units                {report['units']}")
    typer.echo(report["explanation"])


@app.command("layouts")
def layouts_cmd() -> None:
    """List the layouts shipped with the package."""
    from ejecta.thrusters import available_layouts

    for name in available_layouts():
        typer.echo(name)


@app.command("design")
def design_cmd(
    scenario: Path | None = scenario_argument(
        "Scenario TOML whose [thrusters.design] table sets the options."
    ),
    n: int = typer.Option(9, "--n", min=7, help="Number of thrusters (>= 9 for fault tolerance)."),
    seed: int = seed_option(0),
    out: Path = out_option(Path("layout.json"), "Layout JSON to write."),
    objective: str = typer.Option(
        "worst_failure", "--objective", help="worst_failure (single-failure radius) or nominal."
    ),
    radius: float = typer.Option(0.1, "--radius", min=1e-6, help="Sphere radius [m]."),
    max_thrust: float = typer.Option(1.0, "--max-thrust", min=1e-12, help="Thrust each [N]."),
    plume: float = typer.Option(0.0, "--plume-deg", min=0.0, max=89.9, help="Plume half-angle."),
    restarts: int = typer.Option(3, "--restarts", min=1, help="GA restarts."),
    time_s: float = typer.Option(120.0, "--time", min=0.1, help="Wall-clock cap [s]."),
    max_gen: int = typer.Option(400, "--max-gen", min=1, help="GA generations cap per restart."),
    slp_iter: int = typer.Option(300, "--slp-iter", min=0, help="SLP iterations per candidate."),
    pop_size: int = typer.Option(100, "--pop", min=4, help="GA population."),
    scenario_opt: Path | None = deprecated_option("--scenario", "the positional SCENARIO"),
    box: str | None = typer.Option(
        None, "--box", help="CubeSat box bus edges 'x,y,z' [m] instead of the sphere."
    ),
    figure: Path | None = typer.Option(None, "--figure", help="Also save a 3D figure (PNG)."),
    as_json: bool = json_option(),
) -> None:
    """Genetic search (pymoo) + minimax SLP for the largest worst-failure command ball."""
    from ejecta.thrusters import check, design_layout

    scenario = take_deprecated(scenario_opt, "--scenario", "the positional SCENARIO", scenario)
    if scenario is not None:
        from ejecta.config import ConfigError, load_toml
        from ejecta.thrusters.config import ThrustersScenario

        try:
            d = load_toml(scenario, ThrustersScenario, section="thrusters").design
        except ConfigError as err:
            raise typer.BadParameter(str(err), param_hint="SCENARIO") from None
        if d is None:
            raise typer.BadParameter("no [thrusters.design] table", param_hint="SCENARIO")
        n, seed, objective, radius = d.n, d.seed, d.objective, d.radius_m
        max_thrust, plume, restarts = d.max_thrust_n, d.plume_half_angle_deg, d.restarts
        pop_size, slp_iter, time_s = d.pop_size, d.slp_iter, d.time_s or time_s
    if objective not in ("worst_failure", "nominal"):
        raise typer.BadParameter("must be worst_failure or nominal", param_hint="--objective")
    box_size = None
    if box is not None:
        try:
            box_size = tuple(float(v) for v in box.split(","))
        except ValueError:
            raise typer.BadParameter("three comma-separated lengths", param_hint="--box") from None
        if len(box_size) != 3 or min(box_size) <= 0:
            raise typer.BadParameter("three lengths > 0 m", param_hint="--box")
    res = design_layout(
        n,
        seed,
        radius=radius,
        max_thrust=max_thrust,
        plume_half_angle_deg=plume,
        objective=objective,
        restarts=restarts,
        time_s=time_s,
        max_gen=max_gen,
        slp_iter=slp_iter,
        pop_size=pop_size,
        box_size=box_size,
    )
    rep = check(res.layout, lp_details=False)
    metrics = {
        **res.metrics(),
        "seed": seed,
        "nominal_radius": rep["nominal_radius"],
        "worst_failure_radius": rep["worst_failure_radius"],
        "fault_tolerant": rep["fault_tolerant"],
        "controllable": rep["controllable"],
    }
    res.layout.to_json(out, metrics=metrics)
    if figure is not None:
        from ejecta.plotting.thrusters import layout_figure

        layout_figure(res.layout).savefig(figure, dpi=120)
    if as_json:
        typer.echo(json.dumps({"out": str(out), **metrics}, indent=2))
    else:
        for k, v in metrics.items():
            typer.echo(f"{k:22s} {v}")
        typer.echo(f"wrote {out}")


@app.command("simulate")
def simulate_cmd(
    scenario: Path | None = scenario_argument("Scenario TOML (scenarios/thrusters_*.toml)."),
    scenario_opt: Path | None = deprecated_option("--scenario", "the positional SCENARIO"),
    layout: str | None = typer.Option(None, "--layout", help="Override the scenario layout."),
    allocator: list[str] | None = typer.Option(
        None, "--allocator", help="pinv_null and/or lp (repeat); default: the scenario's."
    ),
    fail: str | None = typer.Option(
        None, "--fail", help="Failed thruster: an index, 'busiest' or 'none'."
    ),
    duration: float | None = typer.Option(None, "--duration", min=0.1, help="Run length [s]."),
    wheels: bool | None = typer.Option(None, "--wheels/--no-wheels", help="Reaction wheels."),
    out: Path | None = out_option(None, "Result folder (Parquet, manifest, PNG)."),
    figures: bool = figures_option(),
    as_json: bool = json_option(),
) -> None:
    """Closed-loop 6-DOF manoeuvre with PWM thrusters, a mid-manoeuvre failure, each allocator."""
    scenario = take_deprecated(scenario_opt, "--scenario", "the positional SCENARIO", scenario)
    from ejecta.config import ConfigError, apply_overrides, load_toml
    from ejecta.thrusters.config import ThrustersScenario
    from ejecta.thrusters.simulate import compare_allocators

    try:
        scen = (
            load_toml(scenario, ThrustersScenario, section="thrusters")
            if scenario is not None
            else ThrustersScenario()
        )
        given: dict[str, object] = {}
        if layout is not None:
            given["simulation.layout"] = layout
        if allocator:
            given["simulation.allocators"] = allocator
        if fail is not None:
            f = fail.strip().lower()
            if f not in ("none", "busiest") and not f.isdigit():
                raise typer.BadParameter(
                    f"must be a thruster index, 'busiest' or 'none', got {fail!r}",
                    param_hint="--fail",
                )
            given["simulation.failure.thruster"] = (
                None if f == "none" else ("busiest" if f == "busiest" else int(f))
            )
        if duration is not None:
            given["simulation.duration_s"] = duration
        if wheels is not None:
            given["simulation.wheels.enabled"] = wheels
        scen = apply_overrides(scen, given, "command line")
    except (ConfigError, ValueError) as err:
        raise typer.BadParameter(str(err)) from None
    lay = _load(scen.simulation.layout)
    failed = scen.simulation.failure.thruster
    if isinstance(failed, int) and not 0 <= failed < lay.n:
        raise typer.BadParameter(
            f"the failed thruster must be an index in [0, {lay.n - 1}] for layout "
            f"{lay.name!r}, 'busiest' or 'none'; got {failed}",
            param_hint="--fail",
        )
    if out is not None:
        from ejecta.results import check_out_dir

        check_out_dir(out, "thrusters simulate")
    results = compare_allocators(lay, scen.simulation)
    metrics = {name: r.metrics for name, r in results.items()}
    if out is not None:
        from ejecta.plotting.thrusters import time_history_figure
        from ejecta.results import staged_output, write_manifest, write_table

        with staged_output(out, "thrusters simulate") as tmp:
            for name, r in results.items():
                write_table(r.history, tmp / f"history_{name}.parquet")
            write_manifest(
                tmp,
                seed=scen.seed,
                config=scen,
                command="thrusters simulate",
                extra={"metrics": metrics, "layout": lay.to_dict()},
            )
            if figures:
                time_history_figure(results).savefig(tmp / "time_history.png", dpi=110)
    emit_sections(metrics, as_json)


@app.command("plot")
def plot_cmd(
    layout: str = typer.Argument(..., help="Layout JSON file or shipped layout name."),
    out: Path = out_option(Path("layout.png"), "PNG (or .html for plotly 3D)."),
) -> None:
    """3D figure of the bus and thrusters (the paper's Figure 10, upper half)."""
    lay = _load(layout)
    if out.suffix == ".html":
        from ejecta.plotting.thrusters import layout_figure_plotly

        layout_figure_plotly(lay).write_html(out)
    else:
        from ejecta.plotting.thrusters import layout_figure

        layout_figure(lay).savefig(out, dpi=120)
    typer.echo(f"wrote {out}")

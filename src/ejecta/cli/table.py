"""``ejecta table``: design a contoured air-bearing table and fly a puck on it."""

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
    take_deprecated,
)

if TYPE_CHECKING:
    from ejecta.testbed.config import TableScenario

app = typer.Typer(
    help="Air-bearing table analogue of low gravity: surface design, STL export, puck simulation.",
    no_args_is_help=True,
)


def _scenario(path: Path | None) -> TableScenario:
    # Lazy imports keep ``--help`` fast.
    from ejecta.config import ConfigError, load_toml
    from ejecta.testbed.config import TableScenario

    if path is None:
        return TableScenario()
    try:
        return load_toml(path, TableScenario, section="table")
    except ConfigError as err:
        raise typer.BadParameter(str(err), param_hint="SCENARIO") from None


@app.command("design")
def design_cmd(
    scenario: Path | None = scenario_argument("Scenario TOML (scenarios/thrusters_table_*.toml)."),
    body: str = typer.Option(None, "--body", help="Body name (default bennu)."),
    scale: float = typer.Option(None, "--scale", min=1e-9, help="Body metres per table metre."),
    time_scale: float = typer.Option(
        None, "--time-scale", min=1e-9, help="Body seconds per table second."
    ),
    size: float = typer.Option(None, "--size", min=1e-6, help="Table edge [m]."),
    out: Path = out_option(Path("table")),
    gravity: str = typer.Option(None, "--gravity", help="point_mass or polyhedron."),
    resolution: float = typer.Option(None, "--resolution", min=1e-6, help="Grid spacing [m]."),
    max_slope: float = typer.Option(None, "--max-slope-deg", help="Slope clip [deg]."),
    machining_um: float = typer.Option(None, "--machining-um", min=0.0, help="Height rounding."),
    centrifugal: bool = typer.Option(
        None, "--centrifugal/--no-centrifugal", help="Build the body-frame centrifugal term in."
    ),
    as_json: bool = json_option(),
    scenario_opt: Path | None = deprecated_option("--scenario", "the positional SCENARIO"),
) -> None:
    """Compute the surface z = h(x, y), export height map (NPY, CSV), STL and a figure."""
    scenario = take_deprecated(scenario_opt, "--scenario", "the positional SCENARIO", scenario)
    from ejecta.app.testbed import design_and_write
    from ejecta.config import apply_overrides

    scen = _scenario(scenario)
    d = {}
    for key, val in (
        ("body", body),
        ("scale", scale),
        ("time_scale", time_scale),
        ("size_m", size),
        ("gravity", gravity),
        ("resolution_m", resolution),
        ("max_slope_deg", max_slope),
        ("include_centrifugal", centrifugal),
        ("machining_m", None if machining_um is None else machining_um * 1e-6),
    ):
        if val is not None:
            d[key] = val
    cfg = apply_overrides(scen.design, d, source="table design options")
    design, paths = design_and_write(cfg, out, seed=scen.seed)
    if as_json:
        typer.echo(json.dumps(design.metrics, indent=2))
    else:
        for k, v in design.metrics.items():
            typer.echo(f"{k:38s} {v}")
        typer.echo("wrote " + ", ".join(str(p) for p in paths.values()))


@app.command("simulate")
def simulate_cmd(
    scenario: Path | None = scenario_argument("Scenario TOML (scenarios/thrusters_table_*.toml)."),
    design_dir: Path = typer.Option(Path("table"), "--design", help="Folder of `table design`."),
    case: list[str] | None = typer.Option(None, "--case", help="hop, orbit, intercept (repeat)."),
    friction: float | None = typer.Option(None, "--friction", min=0.0, help="Coulomb mu."),
    tilt_urad: float | None = typer.Option(None, "--tilt-urad", help="Levelling error about y."),
    thrusters: bool | None = typer.Option(
        None, "--thrusters/--no-thrusters", help="Track the reference with a 6-thruster puck."
    ),
    out: Path | None = out_option(None, "Folder for Parquet, manifest, PNG."),
    figures: bool = figures_option(),
    as_json: bool = json_option(),
    scenario_opt: Path | None = deprecated_option("--scenario", "the positional SCENARIO"),
) -> None:
    """Fly the puck on the designed table and compare with the scaled orbits (similarity error)."""
    scenario = take_deprecated(scenario_opt, "--scenario", "the positional SCENARIO", scenario)
    from ejecta.app.testbed import simulate_and_write

    if not (design_dir / "fields.npz").is_file():
        raise typer.BadParameter(f"no table design in {design_dir}", param_hint="--design")
    from ejecta.config import apply_overrides

    scen = _scenario(scenario)
    p: dict = {}
    if case:
        p["cases"] = case
    if friction is not None:
        p["mu_friction"] = friction
    if tilt_urad is not None:
        p["tilt_rad"] = [tilt_urad * 1e-6, 0.0]
    if thrusters is not None:
        p["thrusters"] = thrusters
    cfg = apply_overrides(scen.puck, p, source="table simulate options")
    metrics = simulate_and_write(design_dir, cfg, out, seed=scen.seed, figures=figures)
    emit_sections(metrics, as_json)

"""``ejecta table``: design a contoured air-bearing table and fly a puck on it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import typer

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
        raise typer.BadParameter(str(err), param_hint="--scenario") from None


@app.command("design")
def design_cmd(
    body: str = typer.Option(None, "--body", help="Body name (default bennu)."),
    scale: float = typer.Option(None, "--scale", min=1e-9, help="Body metres per table metre."),
    time_scale: float = typer.Option(
        None, "--time-scale", min=1e-9, help="Body seconds per table second."
    ),
    size: float = typer.Option(None, "--size", min=1e-6, help="Table edge [m]."),
    out: Path = typer.Option(Path("table"), "--out", help="Output folder."),
    gravity: str = typer.Option(None, "--gravity", help="point_mass or polyhedron."),
    resolution: float = typer.Option(None, "--resolution", min=1e-6, help="Grid spacing [m]."),
    max_slope: float = typer.Option(None, "--max-slope-deg", help="Slope clip [deg]."),
    machining_um: float = typer.Option(None, "--machining-um", min=0.0, help="Height rounding."),
    centrifugal: bool = typer.Option(
        None, "--centrifugal/--no-centrifugal", help="Build the body-frame centrifugal term in."
    ),
    scenario: Path | None = typer.Option(
        None, "--scenario", help="scenarios/thrusters_table_*.toml"
    ),
    as_json: bool = typer.Option(False, "--json", help="Print the metrics as JSON."),
) -> None:
    """Compute the surface z = h(x, y), export height map (NPY, CSV), STL and a figure."""
    from ejecta.results import write_manifest
    from ejecta.testbed import design_table

    scen = _scenario(scenario)
    d = scen.design.model_dump()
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
    try:
        cfg = type(scen.design).model_validate(d)
        design = design_table(
            cfg.body,
            gravity=cfg.gravity,
            scale=cfg.scale,
            time_scale=cfg.time_scale,
            size_m=cfg.size_m,
            resolution_m=cfg.resolution_m,
            max_slope_deg=cfg.max_slope_deg,
            machining_m=cfg.machining_m,
            include_centrifugal=cfg.include_centrifugal,
        )
    except ValueError as err:
        raise typer.BadParameter(str(err)) from None
    paths = design.save(out)
    write_manifest(
        out, seed=scen.seed, config=cfg, command="table design", extra={"metrics": design.metrics}
    )
    if as_json:
        typer.echo(json.dumps(design.metrics, indent=2))
    else:
        for k, v in design.metrics.items():
            typer.echo(f"{k:38s} {v}")
        typer.echo("wrote " + ", ".join(str(p) for p in paths.values()))


@app.command("simulate")
def simulate_cmd(
    design_dir: Path = typer.Option(Path("table"), "--design", help="Folder of `table design`."),
    case: list[str] | None = typer.Option(None, "--case", help="hop, orbit, intercept (repeat)."),
    friction: float | None = typer.Option(None, "--friction", min=0.0, help="Coulomb mu."),
    tilt_urad: float | None = typer.Option(None, "--tilt-urad", help="Levelling error about y."),
    thrusters: bool | None = typer.Option(
        None, "--thrusters/--no-thrusters", help="Track the reference with a 6-thruster puck."
    ),
    scenario: Path | None = typer.Option(
        None, "--scenario", help="scenarios/thrusters_table_*.toml"
    ),
    out: Path | None = typer.Option(None, "--out", help="Folder for Parquet, manifest, PNG."),
    as_json: bool = typer.Option(False, "--json", help="Print the metrics as JSON."),
) -> None:
    """Fly the puck on the designed table and compare with the scaled orbits (similarity error)."""
    from ejecta.testbed import TableDesign, run_case
    from ejecta.testbed.puck import planar_ring_layout

    if not (design_dir / "fields.npz").is_file():
        raise typer.BadParameter(f"no table design in {design_dir}", param_hint="--design")
    scen = _scenario(scenario)
    p = scen.puck.model_dump()
    if case:
        p["cases"] = case
    if friction is not None:
        p["mu_friction"] = friction
    if tilt_urad is not None:
        p["tilt_rad"] = [tilt_urad * 1e-6, 0.0]
    if thrusters is not None:
        p["thrusters"] = thrusters
    try:
        cfg = type(scen.puck).model_validate(p)
    except ValueError as err:
        raise typer.BadParameter(str(err)) from None
    design = TableDesign.load(design_dir)
    layout = planar_ring_layout() if cfg.thrusters else None
    metrics = {}
    for c in cfg.cases:
        try:
            res = run_case(
                design,
                c,
                n_out=cfg.n_out,
                thrusters=layout,
                mu_friction=cfg.mu_friction,
                viscous_per_s=cfg.viscous_per_s,
                tilt_rad=tuple(cfg.tilt_rad),
            )
        except ValueError as err:
            raise typer.BadParameter(str(err)) from None
        metrics[c] = res.metrics
        if out is not None:
            from ejecta.plotting.testbed import puck_figure
            from ejecta.results import write_table

            write_table(res.history, out / f"puck_{c}.parquet")
            puck_figure(res, design).savefig(out / f"puck_{c}.png", dpi=110)
    if out is not None:
        from ejecta.results import write_manifest

        write_manifest(
            out,
            seed=scen.seed,
            config=cfg,
            command="table simulate",
            extra={"metrics": metrics, "design": str(design_dir)},
        )
    if as_json:
        typer.echo(json.dumps(metrics, indent=2))
    else:
        for c, m in metrics.items():
            typer.echo(f"[{c}]")
            for k, v in m.items():
                typer.echo(f"  {k:32s} {v}")

"""``ejecta body``: inspect bodies and their cited constants."""

from __future__ import annotations

import json

import typer

from ejecta.constants import BODIES, get_body_constants

app = typer.Typer(help="Bodies and their cited constants.", no_args_is_help=True)


@app.command("constants")
def constants_cmd(
    name: str = typer.Argument("bennu", help=f"Body name: {', '.join(sorted(BODIES))}."),
    as_json: bool = typer.Option(False, "--json", help="Print JSON instead of a table."),
) -> None:
    """Print a body's constants with their sources."""
    try:
        c = get_body_constants(name)
    except KeyError as err:
        raise typer.BadParameter(str(err.args[0])) from None
    rows = {
        "gm_m3_s2": c.gm,
        "mass_kg": c.mass,
        "density_kg_m3": c.density,
        "volume_m3": c.volume,
        "radius_vol_eq_m": c.radius_vol_eq,
        "dimensions_m": list(c.dimensions),
        "spin_period_s": c.spin_period,
        "spin_rate_rad_s": c.spin_rate,
        "escape_speed_m_s": c.escape_speed,
        "pole_ra_dec_deg": [c.pole_ra_deg, c.pole_dec_deg],
    }
    if as_json:
        typer.echo(json.dumps({"name": c.name, **rows, "sources": c.sources}, indent=2))
        return
    for k, v in rows.items():
        typer.echo(f"{k:20s} {v}")
    for k, v in c.sources.items():
        typer.echo(f"source {k:13s} {v}")

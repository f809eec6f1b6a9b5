"""``ejecta body``: inspect bodies and their cited constants."""

from __future__ import annotations

import json

import typer

from ejecta.cli._common import deprecated_option, json_option, take_deprecated
from ejecta.constants import BODIES, get_body_constants

app = typer.Typer(help="Bodies and their cited constants.", no_args_is_help=True)


@app.command("constants")
def constants_cmd(
    name: str = typer.Argument("bennu", help=f"Body name: {', '.join(sorted(BODIES))}."),
    as_json: bool = json_option(),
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


def _load_body(  # noqa: ANN202
    name: str, obj: str | None, units: str, density: float | None, frame: str = "com"
):
    from ejecta.body import Body
    from ejecta.shape import MeshError

    try:
        if obj is None:
            return Body.default(name)
        return Body.from_obj(obj, units=units, density=density, constants=name, frame=frame)
    except (KeyError, ValueError, FileNotFoundError, MeshError) as err:
        raise typer.BadParameter(str(err)) from None


_OBJ = typer.Option(None, "--shape", help="Wavefront OBJ shape file (default: built-in shape).")
_OBJ_OLD = deprecated_option("--obj", "--shape")
_UNITS = typer.Option("km", "--units", help="Length unit of the OBJ vertices: km or m.")
_DENSITY = typer.Option(None, "--density", help="Bulk density [kg/m^3] (default: cited).")
_FRAME = typer.Option(
    "com",
    "--frame",
    help="Body-frame origin for an OBJ: com (centre of mass, default) or file (the file's own).",
)


@app.command("info")
def info_cmd(
    name: str = typer.Argument("bennu", help=f"Body name: {', '.join(sorted(BODIES))}."),
    obj: str | None = _OBJ,
    obj_old: str | None = _OBJ_OLD,
    units: str = _UNITS,
    density: float | None = _DENSITY,
    frame: str = _FRAME,
    r_ref: float = typer.Option(245.0, "--r-ref", help="Harmonic reference radius [m]."),
    as_json: bool = json_option(),
) -> None:
    """Shape and mass properties of a body (built-in shape or an OBJ file)."""
    from ejecta.gravity import HarmonicsGravity

    obj = take_deprecated(obj_old, "--obj", "--shape", obj)
    body = _load_body(name, obj, units, density, frame)
    s = body.shape
    h = HarmonicsGravity(s, degree=2, r_ref=r_ref)
    rows = {
        "shape": s.name,
        "facets": s.n_faces,
        "vertices": s.n_vertices,
        "volume_km3": s.volume / 1e9,
        "radius_vol_eq_m": s.radius_vol_eq,
        "extents_m": [round(float(x), 3) for x in s.extents],
        "frame_origin": (
            "file origin (centre of mass off the origin)"
            if obj is not None and frame == "file"
            else "centre of mass (r_B = r_file - com_offset_m)"
        ),
        "com_offset_m": [round(float(x), 4) for x in s.com_offset],
        "centre_of_mass_in_B_m": [round(float(x), 4) for x in s.center_of_mass],
        "max_radius_m": s.max_radius,
        "min_radius_m": s.min_radius,
        "density_kg_m3": body.density,
        "mu_m3_s2": body.mu,
        "principal_moments_kg_m2": [float(x) for x in s.principal_moments],
        f"C20_C22_S22_bar_at_{r_ref:g}m": [
            float(h.C_bar[2, 0]),
            float(h.C_bar[2, 2]),
            float(h.S_bar[2, 2]),
        ],
        "spin_period_h": 2 * 3.141592653589793 / body.spin_rate / 3600,
    }
    if as_json:
        typer.echo(json.dumps({"name": body.name, **rows}, indent=2))
        return
    for k, v in rows.items():
        typer.echo(f"{k:28s} {v}")


@app.command("gravity")
def gravity_cmd(
    x: float = typer.Argument(..., help="Body-fixed x [m]."),
    y: float = typer.Argument(..., help="Body-fixed y [m]."),
    z: float = typer.Argument(..., help="Body-fixed z [m]."),
    name: str = typer.Option("bennu", "--body", help="Body name."),
    obj: str | None = _OBJ,
    obj_old: str | None = _OBJ_OLD,
    units: str = _UNITS,
    density: float | None = _DENSITY,
    model: str = typer.Option(
        "polyhedron", "--model", help="point_mass, polyhedron, harmonics, fast."
    ),
) -> None:
    """Acceleration (m/s^2) and potential (m^2/s^2) at one body-fixed point."""
    obj = take_deprecated(obj_old, "--obj", "--shape", obj)
    body = _load_body(name, obj, units, density)
    try:
        g = body.gravity_model(model)
        a = g.acceleration([[x, y, z]])[0]
        u = g.potential([[x, y, z]])[0]
    except (KeyError, ValueError) as err:
        raise typer.BadParameter(str(err)) from None
    inside = bool(body.is_inside([[x, y, z]])[0])
    typer.echo(
        json.dumps(
            {"model": model, "accel_m_s2": a.tolist(), "potential_m2_s2": u, "inside": inside}
        )
    )


@app.command("precompute")
def precompute_cmd(
    name: str = typer.Argument("bennu", help="Body name."),
    obj: str | None = _OBJ,
    obj_old: str | None = _OBJ_OLD,
    units: str = _UNITS,
    density: float | None = _DENSITY,
    spacing: float | None = typer.Option(None, "--spacing", help="Grid spacing [m]."),
) -> None:
    """Build (or find) the cached "fast" gravity grid, with a progress bar."""
    from rich.progress import Progress

    from ejecta.gravity import FastGravity

    obj = take_deprecated(obj_old, "--obj", "--shape", obj)
    body = _load_body(name, obj, units, density)
    with Progress() as prog:
        task = prog.add_task("polyhedron nodes", total=None)

        def cb(done: int, total: int) -> None:
            prog.update(task, completed=done, total=total)

        g = FastGravity(body.shape, spacing=spacing, progress=cb)
    state = "found in cache" if g.from_cache else "built"
    typer.echo(f"{state}: {g.cache_path} ({g.precompute_seconds:.1f} s to build)")

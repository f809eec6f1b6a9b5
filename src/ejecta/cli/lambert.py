"""``ejecta lambert R1 R2 TOF``: solve one Lambert problem and print every solution."""

from __future__ import annotations

import json

import numpy as np
import typer

from ejecta.cli._common import json_option
from ejecta.constants import BODIES, get_body_constants

app = typer.Typer(
    help=(
        "Solve Lambert's problem (Izzo 2015): every transfer from R1 to R2 in TOF seconds. "
        "Vectors are comma-separated metres, e.g. 800,0,0; put '--' before a vector that "
        "starts with a minus sign (ejecta lambert -- -500,200,0 800,0,0 3000)."
    ),
    no_args_is_help=True,
    # A group (mounted with add_typer) that takes its arguments itself: let options follow them.
    context_settings={"allow_interspersed_args": True},
)


def _parse_vec(text: str, name: str) -> np.ndarray:
    parts = [p for p in text.replace(" ", "").strip("[]()").split(",") if p]
    try:
        vec = np.array([float(p) for p in parts])
    except ValueError:
        raise typer.BadParameter(
            f"{name} must be three comma-separated numbers, got {text!r}"
        ) from None
    if vec.shape != (3,):
        raise typer.BadParameter(f"{name} must have three components, got {text!r}")
    return vec


@app.callback(invoke_without_command=True)
def lambert_cmd(
    r1: str = typer.Argument(..., help="Departure position in metres, comma-separated: x,y,z."),
    r2: str = typer.Argument(..., help="Arrival position in metres, comma-separated: x,y,z."),
    tof: float = typer.Argument(..., help="Time of flight in seconds, > 0."),
    mu: float | None = typer.Option(
        None, "--mu", help="Gravitational parameter in m^3/s^2; overrides --body."
    ),
    body: str = typer.Option(
        "bennu", "--body", help=f"Body whose cited GM to use: {', '.join(sorted(BODIES))}."
    ),
    max_revs: int | None = typer.Option(
        None,
        "--max-revs",
        min=0,
        help="Largest revolution count to list (default: all that exist, at most 100).",
    ),
    retrograde: bool = typer.Option(False, "--retrograde", help="Retrograde (h_z < 0) transfers."),
    as_json: bool = json_option(),
) -> None:
    """Print every solution: revolutions, branch, v1, v2 (m/s), minimum radius along the arc."""
    import warnings

    from ejecta.lambert import LambertError, LambertRevolutionCapWarning, solve_all

    vec1 = _parse_vec(r1, "R1")
    vec2 = _parse_vec(r2, "R2")
    # The body's volume-equivalent radius flags arcs that pass inside it (None with --mu alone).
    radius = None
    if mu is None:
        try:
            constants = get_body_constants(body)
        except KeyError as err:
            raise typer.BadParameter(str(err.args[0])) from None
        mu, radius = constants.gm, constants.radius_vol_eq
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", LambertRevolutionCapWarning)
            sols = solve_all(mu, vec1, vec2, tof, max_revs=max_revs, prograde=not retrograde)
    except LambertError as err:
        typer.echo(f"error: {err}", err=True)
        raise typer.Exit(code=2) from None
    for w in caught:
        typer.echo(f"warning: {w.message}", err=True)
    inside = [s for s in sols if radius is not None and s.r_min < radius]
    if inside:
        low = min(inside, key=lambda s: s.r_min)
        typer.echo(
            f"warning: {len(inside)} of {len(sols)} arcs pass inside {body} (closest approach "
            f"{low.r_min:.1f} m, {low.revs} rev; volume-equivalent radius {radius:.1f} m)",
            err=True,
        )
    if as_json:
        out = {"mu": mu, "r1": vec1.tolist(), "r2": vec2.tolist(), "tof": tof}
        out["solutions"] = [s.as_dict() for s in sols]
        typer.echo(json.dumps(out, indent=2))
        return
    typer.echo(f"mu = {mu} m^3/s^2, tof = {tof} s, {len(sols)} solution(s)")
    typer.echo(
        f"{'revs':>4} {'branch':>6} {'v1 [m/s]':>38} {'v2 [m/s]':>38} {'r_min [m]':>11} "
        f"{'t_min [s]':>11}"
    )
    for s in sols:
        branch = "-" if s.revs == 0 else ("low" if s.low_path else "high")
        v1 = " ".join(f"{x:12.6g}" for x in s.v1)
        v2 = " ".join(f"{x:12.6g}" for x in s.v2)
        typer.echo(f"{s.revs:>4} {branch:>6} {v1:>38} {v2:>38} {s.r_min:11.4f} {s.t_min:11.1f}")

"""``ejecta guidance``: train and evaluate Lambert surrogates, fly the closed-loop intercept."""

from __future__ import annotations

from pathlib import Path

import typer

from ejecta.cli._common import emit_summary, json_option, out_option, seed_option

app = typer.Typer(
    help="Neural-network Lambert guidance: train (Levenberg-Marquardt), evaluate, intercept.",
    no_args_is_help=True,
)


@app.command("train")
def train_cmd(
    scenario: Path = typer.Argument(..., help="Scenario TOML (see scenarios/guidance_*.toml)."),
    out: Path | None = out_option(None, "Result folder (default: the scenario's)."),
) -> None:
    """Generate the data set, train the networks, evaluate them, write model and results."""
    from ejecta.app.guidance import run_train_scenario
    from ejecta.config import ConfigError, load_toml
    from ejecta.guidance.config import TrainScenario

    try:
        cfg = load_toml(scenario, TrainScenario)
    except ConfigError as err:
        raise typer.BadParameter(str(err)) from None
    summary = run_train_scenario(cfg, out)
    m = summary["metrics"]
    typer.echo(
        f"trained {summary['n_weights']} weights in {summary['train_seconds']:.1f} s; test rms "
        f"{100 * m['rms_velocity_component_m_s']:.4f} cm/s per velocity component, "
        f"r_min rms {m['rms_r_min_m']:.3f} m; results in {out or cfg.out}"
    )


@app.command("evaluate")
def evaluate_cmd(
    model: str = typer.Argument("default", help="Model .npz, or 'default' for the shipped one."),
    n: int = typer.Option(10000, "--n", min=1, help="Test problems drawn from the model's domain."),
    seed: int = seed_option(7, "Seed of the test set."),
    as_json: bool = json_option(),
) -> None:
    """Print a model's test errors: rms, worst cases, where the errors sit."""
    from ejecta.guidance import Surrogate, default_surrogate_path
    from ejecta.guidance.study import evaluate_model

    path = default_surrogate_path() if model == "default" else model
    if not Path(path).is_file():
        raise typer.BadParameter(f"model file not found: {path}")
    emit_summary(evaluate_model(Surrogate.load(path), n, seed), as_json)


@app.command("intercept")
def intercept_cmd(
    model: str = typer.Option("default", "--model", help="Surrogate .npz or 'default'."),
    mc: int = typer.Option(0, "--mc", min=0, help="Monte Carlo cases (0: only the paper's case)."),
    seed: int = seed_option(1, "Monte Carlo root seed."),
    figure: Path | None = typer.Option(None, "--figure", help="Save the Figure-9 plot here."),
    as_json: bool = json_option(),
) -> None:
    """Closed-loop intercept, re-planning every 1250 s: networks vs exact Lambert."""
    from ejecta.guidance import Surrogate, default_surrogate_path
    from ejecta.guidance.closed_loop import (
        lambert_planner,
        monte_carlo,
        paper_case,
        simulate_intercept,
        summarize_monte_carlo,
        surrogate_planner,
    )

    sur = Surrogate.load(default_surrogate_path() if model == "default" else model)
    case = paper_case(sur.mu)
    planners = {"lambert": lambert_planner(sur.mu), "network": surrogate_planner(sur)}
    res = {k: simulate_intercept(**case, planner=p) for k, p in planners.items()}
    out = {k: {"miss_m": r.miss_m, "dv_total_m_s": r.dv_total_m_s} for k, r in res.items()}
    if figure is not None:
        from ejecta.plotting.guidance import intercept_figure

        intercept_figure(res["lambert"], res["network"]).savefig(figure, dpi=120)
    if mc > 0:
        out["monte_carlo"] = summarize_monte_carlo(monte_carlo(mc, seed, planners, mu=sur.mu))
    emit_summary(out, as_json)

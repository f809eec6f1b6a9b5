"""Environment studies: run a population scenario or the demo and write its results folder.

The application side of ``ejecta environment run`` / ``demo``: the environment room computes
(launches, propagation, observation, statistics); this module checks the inputs, runs it, writes
``particles.parquet``, ``manifest.json``, ``summary.json``, ``per_day.csv``, ``biases.csv``,
``redeposition.csv`` and the figures (PNG + an interactive HTML of trajectories), in full or not
at all (:func:`ejecta.results.staged_output`).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from pydantic import ValidationError

from ejecta.config import ConfigError, format_validation_error, load_toml, validate_config
from ejecta.environment.analysis import (
    mass_redeposition,
    observation_biases,
    observed_per_day,
    summary,
)
from ejecta.environment.config import (
    DynamicsConfig,
    EnvironmentScenario,
    ObservationConfig,
    SunConfig,
)
from ejecta.environment.demo import demo_launch_model
from ejecta.environment.launch import default_body
from ejecta.environment.population import (
    _resolve_body,
    resolve_launch_model,
    run_population,
    run_scenario,
    sample_trajectories,
    scenario_dynamics,
    scenario_observation,
)
from ejecta.results import check_out_dir, staged_output, write_manifest, write_table

__all__ = ["load_scenario", "resolve_scenario", "run_and_write", "run_demo"]


def load_scenario(path: str | Path | None) -> EnvironmentScenario:
    """Validate the ``[environment]`` table of a scenario TOML (defaults if ``path`` is None).

    Raises
    ------
    ejecta.config.ConfigError
        Naming the offending key.
    """
    if path is None:
        return EnvironmentScenario()
    return load_toml(path, EnvironmentScenario, section="environment")


def run_and_write(
    scenario: EnvironmentScenario,
    out_dir: str | Path,
    *,
    overrides: dict[str, Any] | None = None,
    figures: bool = True,
    progress: Callable[[int, int], None] | None = None,
    command: str = "environment run",
    n_trajectories: int = 40,
) -> dict[str, Any]:
    """Run ``scenario`` (with CLI ``overrides`` applied) and write the results folder.

    Returns
    -------
    dict
        The summary (also written to ``summary.json``).
    """
    sc = resolve_scenario(scenario, overrides)
    with staged_output(out_dir, command) as out:
        table, resolved = run_scenario(sc, progress=progress)
        write_table(table, out / "particles.parquet")
        s = summary(table)
        s["preset"] = sc.preset
        per_day = observed_per_day(table)
        per_day.to_csv(out / "per_day.csv", index=False)
        observation_biases(table).to_csv(out / "biases.csv")
        red = mass_redeposition(table)
        red.to_csv(out / "redeposition.csv", index=False)
        s["redeposition_equatorward"] = bool(red.attrs["equatorward"])
        write_manifest(
            out,
            seed=sc.seed,
            config=resolved,
            command=command,
            extra={"preset": sc.preset, "summary": s},
        )
        (out / "summary.json").write_text(json.dumps(s, indent=2, default=float))
        if figures:
            write_figures(table, sc, out, n_trajectories)
    return s


def resolve_scenario(
    scenario: EnvironmentScenario, overrides: dict[str, Any] | None = None
) -> EnvironmentScenario:
    """The scenario with command-line ``overrides`` applied, checked in full before any work.

    Every value is validated (the overrides through the scenario model, the launch table against
    its preset, the dynamics and observation tables against theirs) and the shape file is
    loaded, so that a bad input fails here, before an output folder exists.

    Parameters
    ----------
    scenario : EnvironmentScenario
        The loaded ``[environment]`` table.
    overrides : dict, optional
        Field values to set (``None`` values are not overrides: an option left unset).

    Raises
    ------
    ejecta.config.ConfigError
        Naming the offending key (``environment.launch.cone_law`` ...).
    ejecta.shape.MeshError, FileNotFoundError
        For a bad or missing shape file.
    """
    ov = {k: v for k, v in (overrides or {}).items() if v is not None}
    sc = validate_config(
        EnvironmentScenario,
        {**scenario.model_dump(mode="python", exclude_unset=True), **ov},
        source="environment",
    )
    try:
        resolve_launch_model(sc.preset, sc.launch)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err, "environment.launch")) from None
    scenario_dynamics(sc)
    scenario_observation(sc)
    if sc.shape_path:
        _resolve_body(sc.shape_path)
    return sc


def write_figures(table: Any, sc: EnvironmentScenario, out: Path, n_trajectories: int) -> None:
    """Population figures plus body-fixed sample trajectories (PNG and interactive HTML)."""
    import matplotlib.pyplot as plt

    from ejecta.plotting.environment import fig_trajectories, save_all, trajectories_html

    save_all(table, out)
    if len(table) == 0 or n_trajectories <= 0:
        return
    body = _resolve_body(sc.shape_path or None)
    dyn = scenario_dynamics(sc)
    rng = np.random.default_rng(sc.seed)
    rows = np.sort(rng.choice(len(table), size=min(n_trajectories, len(table)), replace=False))
    traj, valid = sample_trajectories(
        table, body, dyn, sc.sun, rows=rows, dt_s=120.0, t_max_s=12 * 3600.0
    )
    outcome = table["outcome"].to_numpy()[rows]
    fig = fig_trajectories(traj, valid, outcome, body, table)
    fig.savefig(out / "trajectories.png", dpi=110)
    plt.close(fig)
    trajectories_html(traj, valid, outcome, body, out / "trajectories.html")


def run_demo(
    out_dir: str | Path,
    n: int = 300,
    seed: int = 0,
    t_max_h: float = 48.0,
    gravity: str = "fast",
    progress: Callable[[int, int], None] | None = None,
    n_plot: int = 60,
) -> dict[str, Any]:
    """Run the demo and write ``particles.parquet``, ``manifest.json``, ``demo.png`` and
    ``trajectories.html`` into ``out_dir``; return the summary."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    check_out_dir(out_dir, "environment demo")
    model = demo_launch_model(n)
    dyn = DynamicsConfig(gravity=gravity, t_max_s=t_max_h * 3600.0)
    body = default_body()
    sun = SunConfig()
    t0 = time.perf_counter()
    table = run_population(
        model,
        1.0,
        seed,
        body=body,
        dynamics=dyn,
        sun=sun,
        observation=ObservationConfig(),
        progress=progress,
        chunk_size=32,
    )
    elapsed = time.perf_counter() - t0
    with staged_output(out_dir, "environment demo") as out:
        write_table(table, out / "particles.parquet")
        s = summary(table)
        s["elapsed_s"] = elapsed
        s["body"] = repr(body)
        write_manifest(
            out,
            seed=seed,
            config={"launch_model": model, "dynamics": dyn, "sun": sun, "n": n},
            command="environment demo",
            extra={"preset": model.name, "summary": s},
        )
        (out / "summary.json").write_text(json.dumps(s, indent=2, default=str))

        from ejecta.plotting.environment import fig_trajectories, trajectories_html

        rows = np.sort(
            np.random.default_rng(seed).choice(
                len(table), size=min(n_plot, len(table)), replace=False
            )
        )
        traj, valid = sample_trajectories(
            table, body, dyn, sun, rows=rows, dt_s=60.0, t_max_s=min(t_max_h, 12.0) * 3600.0
        )
        outcome = table["outcome"].to_numpy()[rows]
        fig = fig_trajectories(traj, valid, outcome, body, table)
        fig.savefig(out / "demo.png", dpi=110)
        plt.close(fig)
        trajectories_html(traj, valid, outcome, body, out / "trajectories.html")
    return s

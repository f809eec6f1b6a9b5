"""Run a scenario and write its results folder (the API behind ``ejecta environment run``).

Folder contents: ``particles.parquet`` (one row per particle), ``manifest.json`` (seed, resolved
config, package version, preset), ``summary.json`` (headline numbers), ``per_day.csv``,
``biases.csv``, ``redeposition.csv`` and figures (PNG + an interactive HTML of trajectories).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ejecta.config import load_toml
from ejecta.environment.analysis import (
    mass_redeposition,
    observation_biases,
    observed_per_day,
    summary,
)
from ejecta.environment.config import EnvironmentScenario
from ejecta.environment.population import (
    _resolve_body,
    run_scenario,
    sample_trajectories,
    scenario_dynamics,
)
from ejecta.results import write_manifest, write_table

__all__ = ["load_scenario", "run_and_write"]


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
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ov = {k: v for k, v in (overrides or {}).items() if v is not None}
    sc = EnvironmentScenario.model_validate({**scenario.model_dump(mode="python"), **ov})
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

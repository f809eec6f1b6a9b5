"""The environment demo: a few hundred particles from the default body, propagated to their
outcome, written as Parquet with a figure of trajectories and landing sites.

The launch model is the ``paper`` preset with one simple change: speeds uniform in
5-25 cm/s (around Bennu's ~20 cm/s escape speed, so all three outcomes appear), and all
particles launched within one day.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from ejecta.environment.analysis import summary
from ejecta.environment.config import DynamicsConfig, ObservationConfig, SunConfig
from ejecta.environment.distributions import Uniform
from ejecta.environment.launch import default_body
from ejecta.environment.population import resolve_launch_model, run_population, sample_trajectories
from ejecta.results import write_manifest, write_table

__all__ = ["demo_launch_model", "run_demo"]


def demo_launch_model(n: int) -> Any:
    """The demo's launch model: ``n`` particles per day on average, speeds U(5, 25) cm/s."""
    return resolve_launch_model(
        "paper",
        {
            "name": "demo",
            "event_rate_per_day": float(n),
            "speed_m_s": Uniform(low=0.05, high=0.25).model_dump(),
        },
    )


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
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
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
        np.random.default_rng(seed).choice(len(table), size=min(n_plot, len(table)), replace=False)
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

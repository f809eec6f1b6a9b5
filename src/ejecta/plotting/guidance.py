"""Guidance figures: LM convergence (paper Fig. 8), intercept trajectories (Fig. 9), error maps."""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def lm_history_figure(history: Any, names: list[str] | None = None) -> Figure:
    """Training rms and mu per epoch for each network (the paper's Figure 8).

    ``history``: a list of :class:`ejecta.guidance.train.LMHistory` or the ``history.parquet``
    DataFrame written by ``ejecta guidance train``.
    """
    if hasattr(history, "groupby"):
        main = history[history["model"] == "main"]
        series = [
            (g["rms_train"].to_numpy(), g["rms_val"].to_numpy(), g["mu"].to_numpy())
            for _, g in main.groupby("net")
        ]
    else:
        series = [(np.array(h.rms_train), np.array(h.rms_val), np.array(h.mu)) for h in history]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for i, (tr, va, mu) in enumerate(series):
        label = names[i] if names and i < len(names) else f"net {i}"
        a1.semilogy(tr, label=f"{label} train")
        if va.size and np.isfinite(va).any():
            a1.semilogy(va, "--", alpha=0.6)
        a2.semilogy(mu, label=label)
    a1.set_xlabel("epoch")
    a1.set_ylabel("rms error (standardised output)")
    a1.set_title("Levenberg-Marquardt convergence (dashed: validation)")
    a2.set_xlabel("epoch")
    a2.set_ylabel("mu")
    a2.set_title("damping mu")
    a1.legend(fontsize=7)
    fig.tight_layout()
    return fig


def intercept_figure(exact: Any, network: Any, body_radius: float = 245.0) -> Figure:
    """Trajectories of the exact-Lambert and network-guided intercepts (the paper's Figure 9)."""
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    u, v = np.mgrid[0 : 2 * np.pi : 24j, 0 : np.pi : 12j]
    ax.plot_wireframe(
        body_radius * np.cos(u) * np.sin(v),
        body_radius * np.sin(u) * np.sin(v),
        body_radius * np.cos(v),
        color="0.7",
        linewidth=0.4,
    )
    ax.plot(*exact.r_particle.T, color="k", label="particle")
    ax.plot(*exact.r_sc.T, color="gold", label=f"Lambert (miss {exact.miss_m:.2g} m)")
    ax.plot(*network.r_sc.T, color="magenta", label=f"network (miss {network.miss_m:.2g} m)")
    if len(network.plan_positions):
        ax.scatter(*network.plan_positions.T, color="magenta", s=25, label="re-plans (1250 s)")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=8)
    ax.set_title("Closed-loop intercept: network vs exact Lambert guidance")
    return fig


def error_map_figure(model: Any, test: dict[str, np.ndarray]) -> Figure:
    """Where the surrogate's errors sit: |dv1| against transfer angle and time of flight."""
    v1, _, _ = model.predict(test["r1"], test["r2"], test["tof"])
    err = np.linalg.norm(v1 - test["v1"], axis=1) * 100.0
    r1, r2 = test["r1"], test["r2"]
    c = np.einsum("ij,ij->i", r1, r2) / (np.linalg.norm(r1, axis=1) * np.linalg.norm(r2, axis=1))
    ang = np.degrees(np.arccos(np.clip(c, -1, 1)))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    a1.scatter(ang, err, s=2, alpha=0.4)
    a1.set_xlabel("short transfer angle [deg]")
    a1.set_ylabel("|v1 error| [cm/s]")
    a1.set_yscale("log")
    a2.scatter(test["tof"], err, s=2, alpha=0.4)
    a2.set_xlabel("time of flight [s]")
    fig.suptitle(f"surrogate errors ({model.features} features, {model.n_weights} weights)")
    fig.tight_layout()
    return fig


def width_sweep_figure(sweep: Any) -> Figure:
    """Test rms against first-layer width (``sweep.parquet``)."""
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.semilogy(np.asarray(sweep["width1"]), 100 * np.asarray(sweep["rms_m_s"]), "o-")
    ax.set_xlabel("first hidden layer width")
    ax.set_ylabel("test rms [cm/s]")
    ax.set_title("width sweep")
    fig.tight_layout()
    return fig

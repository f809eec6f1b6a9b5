"""Navigation figures: the paper's Figure 5 (trajectories around Bennu) and Figure 6 (errors of
both bodies with +-3 sigma bounds), plus the NEES/NIS consistency history.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter  # noqa: E402

_AX = ("x", "y", "z")


def plot_trajectories(
    r_s: np.ndarray,
    r_p: np.ndarray,
    *,
    radius: float = 245.03,
    vertices: np.ndarray | None = None,
    faces: np.ndarray | None = None,
    title: str = "Spacecraft and particle around Bennu (inertial)",
) -> Figure:
    """Paper Figure 5: both trajectories (inertial, Bennu-centred [m]) around the body.

    Parameters
    ----------
    r_s, r_p : (T, 3) [m]
        Spacecraft and particle positions.
    radius : float [m]
        Sphere drawn when no shape is given.
    vertices, faces : optional
        A shape model to draw instead (body-fixed at t = 0, where B = N).
    """
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    if vertices is not None and faces is not None:
        ax.plot_trisurf(
            vertices[:, 0],
            vertices[:, 1],
            vertices[:, 2],
            triangles=faces,
            color="0.6",
            alpha=0.5,
            lw=0,
        )
    else:
        u, v = np.mgrid[0 : 2 * np.pi : 30j, 0 : np.pi : 15j]
        ax.plot_surface(
            radius * np.cos(u) * np.sin(v),
            radius * np.sin(u) * np.sin(v),
            radius * np.cos(v),
            color="0.6",
            alpha=0.4,
            lw=0,
        )
    ax.plot(*r_s.T, color="C0", label="spacecraft")
    ax.plot(*r_p.T, color="C3", label="particle")
    ax.scatter(*r_s[0], color="C0", marker="o")
    ax.scatter(*r_p[0], color="C3", marker="o")
    lim = float(np.max(np.abs(np.vstack([r_s, r_p]))))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title)
    ax.legend(loc="upper left")
    return fig


def plot_errors(history: pd.DataFrame, run: int = 0, *, title: str | None = None) -> Figure:
    """Paper Figure 6: position and velocity errors of both bodies with +-3 sigma, per axis.

    Parameters
    ----------
    history : DataFrame
        The ``history`` table of :func:`ejecta.nav.run_tracking` (columns ``err_sc_rx`` ...,
        ``sig_sc_rx`` ...).
    run : int
        Which Monte Carlo run to draw.
    """
    h = history[history["run"] == run]
    if h.empty:
        raise ValueError(
            f"run {run} is not in the history (runs: {sorted(history['run'].unique())[:5]}...)"
        )
    t = h["t_s"].to_numpy() / 3600.0
    fig, axes = plt.subplots(4, 3, figsize=(11, 9), sharex=True)
    rows = [
        ("sc", "r", "spacecraft position [m]", 1.0),
        ("sc", "v", "spacecraft velocity [mm/s]", 1e3),
        ("p", "r", "particle position [m]", 1.0),
        ("p", "v", "particle velocity [mm/s]", 1e3),
    ]
    for i, (b, q, lab, k) in enumerate(rows):
        for j, a in enumerate(_AX):
            ax = axes[i, j]
            e = h[f"err_{b}_{q}{a}"].to_numpy() * k
            s = 3.0 * h[f"sig_{b}_{q}{a}"].to_numpy() * k
            ax.plot(t, e, color="C0", lw=0.9)
            ax.plot(t, s, color="C3", lw=0.8, ls="--")
            ax.plot(t, -s, color="C3", lw=0.8, ls="--")
            lim = max(
                float(np.nanmax(np.abs(e[len(e) // 10 :]))), float(np.nanmax(s[len(s) // 10 :]))
            )
            ax.set_ylim(-1.5 * lim, 1.5 * lim)
            if j == 0:
                ax.set_ylabel(lab, fontsize=8)
            if i == 0:
                ax.set_title(f"{a}")
            if i == 3:
                ax.set_xlabel("time [h]")
            ax.grid(alpha=0.3)
    fig.suptitle(title or f"Estimation errors (blue) and +-3 sigma (red), run {run}")
    fig.tight_layout()
    return fig


def plot_consistency(history: pd.DataFrame, summary: dict[str, Any]) -> Figure:
    """Run-averaged NEES and NIS against their 95% chi-square bands."""
    g = history.groupby("t_s")
    t = np.asarray(list(g.groups.keys()), dtype=float) / 3600.0
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for ax, col, band, lab in (
        (axes[0], "nees", summary["anees_band"], f"ANEES (dof {summary['nees_dof']})"),
        (axes[1], "nis", summary["anis_band"], f"ANIS (dof {summary['nis_dof']})"),
    ):
        ax.plot(t, g[col].mean().to_numpy(), lw=0.9, label="run average at each time")
        ax.axhspan(band[0], band[1], color="C3", alpha=0.12, label="95% chi-square band")
        ax.axhline(band[0], color="C3", ls="--", lw=0.8)
        ax.axhline(band[1], color="C3", ls="--", lw=0.8)
        ax.set_ylabel(lab)
        ax.set_yscale("log")
        # a narrow log range shows a single decade tick: label the minor ticks as well
        ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[1].set_xlabel("time [h]")
    axes[0].set_title(f"{summary['filter']}: {summary['runs']} runs, ANEES {summary['anees']:.2f}")
    fig.tight_layout()
    return fig

"""Figures of the environment room: launch statistics (the concept paper's Figure 2), flight
times, outcomes, observed vs launched, landing latitudes, trajectories; an interactive plotly
3D view of sample trajectories around the shape.

Every function returns a matplotlib Figure (Agg backend; never shown) or, for the 3D view,
writes an HTML file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from ejecta.environment.analysis import (  # noqa: E402
    landing_latitude_histogram,
    mass_redeposition,
    observed_per_day,
)
from ejecta.stats import wilson_interval  # noqa: E402

__all__ = [
    "fig_flight_times",
    "fig_landing_latitudes",
    "fig_launch_statistics",
    "fig_observed_per_day",
    "fig_outcomes",
    "fig_trajectories",
    "save_all",
    "trajectories_html",
]

_COLORS = {"reimpact": "tab:blue", "orbit": "tab:green", "escape": "tab:red"}
_HTML_COLORS = {"reimpact": "#1f77b4", "orbit": "#2ca02c", "escape": "#d62728"}


def fig_launch_statistics(table: pd.DataFrame) -> Figure:
    """Launch-speed histogram and launches per day (the concept paper's Figure 2)."""
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), layout="constrained")
    v = table["speed_rel_m_s"].to_numpy(float) * 100.0
    if v.size:
        bins = np.logspace(np.log10(max(v.min(), 1e-3)), np.log10(v.max() * 1.01), 30)
        a1.hist(v, bins=bins, color="tab:gray")
        a1.set_xscale("log")
        a1.axvline(v.mean(), color="k", ls="--", label=f"mean {v.mean():.1f} cm/s")
        a1.legend()
    a1.set_xlabel("launch speed relative to the surface [cm/s]")
    a1.set_ylabel("particles")
    per_day = observed_per_day(table)
    a2.bar(per_day["day"], per_day["launched"], color="tab:gray", label="launched")
    if per_day["launched"].size:
        a2.axhline(
            per_day["launched"].mean(),
            color="k",
            ls="--",
            label=f"mean {per_day['launched'].mean():.1f}/day",
        )
    a2.set_xlabel("day")
    a2.xaxis.set_major_locator(MaxNLocator(integer=True))
    a2.set_ylabel("particles launched")
    a2.legend()
    preset = table["preset"].iloc[0] if len(table) else "?"
    fig.suptitle(f"Launch statistics (preset: {preset})")
    return fig


def fig_flight_times(table: pd.DataFrame) -> Figure:
    """Flight-time (lifetime) distribution per outcome, log scale, with the median."""
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    ft = table["flight_time_s"].to_numpy(float) / 3600.0
    if ft.size:
        bins = np.logspace(np.log10(max(ft.min(), 1e-3)), np.log10(ft.max() * 1.01), 40)
        for o, c in _COLORS.items():
            sel = (table["outcome"] == o).to_numpy()
            if sel.any():
                ax.hist(ft[sel], bins=bins, color=c, alpha=0.6, label=f"{o} ({sel.sum()})")
        ax.axvline(np.median(ft), color="k", ls="--", label=f"median {np.median(ft):.2f} h")
        ax.set_xscale("log")
        ax.legend()
    ax.set_xlabel("flight time [h]")
    ax.set_ylabel("particles")
    return fig


def fig_outcomes(table: pd.DataFrame, literature: dict[str, float] | None = None) -> Figure:
    """Outcome fractions, beside Chesley et al. (2020)'s 65 / 20 / 15 % by default."""
    lit = literature or {"reimpact": 0.65, "orbit": 0.20, "escape": 0.15}
    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    names = list(_COLORS)
    n = max(len(table), 1)
    counts = np.array([float((table["outcome"] == o).sum()) for o in names])
    model = counts / n
    lo, hi = wilson_interval(counts, len(table))
    x = np.arange(len(names))
    ax.bar(
        x - 0.2,
        model,
        0.4,
        color=[_COLORS[o] for o in names],
        yerr=np.vstack([model - lo, hi - model]),
        capsize=4,
    )
    ax.bar(x + 0.2, [lit[o] for o in names], 0.4, color="none", edgecolor="k", hatch="//")
    # the model's bars carry the outcome colours of every other figure, so the legend shows
    # what a bar is, not one outcome's colour
    ax.legend(
        handles=[
            Patch(facecolor="0.55", label=f"model, n = {len(table)} (95% Wilson interval)"),
            Patch(facecolor="none", edgecolor="k", hatch="//", label="Chesley et al. 2020"),
        ]
    )
    ax.set_xticks(x, names)
    ax.set_ylabel("fraction of particles")
    return fig


def fig_observed_per_day(table: pd.DataFrame) -> Figure:
    """Launched and observed particles per day."""
    d = observed_per_day(table)
    fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
    ax.bar(d["day"], d["launched"], color="lightgray", label="launched")
    ax.bar(d["day"], d["observed"], color="tab:orange", label="observed")
    if len(d):
        ax.axhline(
            d["observed"].mean(),
            color="tab:orange",
            ls="--",
            label=f"observed mean {d['observed'].mean():.1f}/day",
        )
        ax.axhline(
            d["launched"].mean(),
            color="k",
            ls="--",
            label=f"launched mean {d['launched'].mean():.1f}/day",
        )
    ax.set_xlabel("day")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel("particles")
    # above the axes: inside, the legend covered the tallest bars
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=2, fontsize=8, frameon=False)
    return fig


def fig_landing_latitudes(table: pd.DataFrame, bin_deg: float = 10.0) -> Figure:
    """Landing sites on a lat/lon map, landing vs launch latitude per unit area, and the net
    mass redeposited per |latitude| band (the double-top question)."""
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4), layout="constrained")
    land = table.dropna(subset=["land_lat_deg"])
    a1.scatter(table["lon_deg"], table["lat_deg"], s=4, c="lightgray", label="launch sites")
    a1.scatter(land["land_lon_deg"], land["land_lat_deg"], s=5, c="tab:blue", label="landings")
    a1.set_xlim(-180, 180)
    a1.set_ylim(-90, 90)
    a1.set_xlabel("longitude [deg]")
    a1.set_ylabel("latitude [deg]")
    a1.legend(loc="lower left", fontsize=8)
    h = landing_latitude_histogram(table, bin_deg)
    mid = 0.5 * (h["lat_lo"] + h["lat_hi"])
    a2.step(mid, h["launched_per_area"], where="mid", color="gray", label="launched")
    a2.step(mid, h["landed_per_area"], where="mid", color="tab:blue", label="landed")
    a2.set_xlabel("latitude [deg]")
    a2.set_ylabel("fraction per unit sphere area")
    a2.legend()
    m = mass_redeposition(table)
    lab = [f"{lo:.0f}-{hi:.0f}" for lo, hi in zip(m["abs_lat_lo"], m["abs_lat_hi"], strict=True)]
    # gain / loss colours kept apart from the outcome palette (green = orbit, red = escape)
    gain = (m["net_kg"] > 0).to_numpy()
    a3.bar(lab, m["net_per_area_kg"], color=np.where(gain, "tab:cyan", "tab:brown"))
    a3.legend(
        handles=[
            Patch(color="tab:cyan", label="gains mass"),
            Patch(color="tab:brown", label="loses"),
        ],
        fontsize=8,
    )
    a3.axhline(0, color="k", lw=0.8)
    a3.set_xlabel("|latitude| band [deg]")
    a3.set_ylabel("net mass landed - launched\nper fraction of sphere area [kg]")
    a3.set_title("equatorward" if m.attrs.get("equatorward") else "not clearly equatorward")
    return fig


def _shape_outline(body: Any) -> np.ndarray | None:
    shape = getattr(body, "shape", None)
    if shape is None or not hasattr(shape, "vertices"):
        return None
    return np.asarray(shape.vertices)


def fig_trajectories(
    traj_B: np.ndarray,
    valid: np.ndarray,
    outcome: np.ndarray,
    body: Any,
    table: pd.DataFrame | None = None,
) -> Figure:
    """Body-fixed trajectories in two projections and landing sites on a map.

    Parameters
    ----------
    traj_B : (N, T, 3) ndarray
        Body-fixed positions [m].
    valid : (N, T) bool ndarray
    outcome : (N,) str array
    body : Body
    table : DataFrame, optional
        Population table for the landing-site panel.
    """
    # Square data panels need their height: equal aspect inside a too-short constrained
    # layout pushed the titles out of the top of the figure.
    fig, axes = plt.subplots(
        1, 3, figsize=(15, 5.6), layout="constrained", gridspec_kw={"width_ratios": [1, 1, 1.3]}
    )
    v = _shape_outline(body)
    r = float(getattr(body.shape, "max_radius", 300.0))
    for ax, (i, j, name) in zip(axes[:2], ((0, 1, "x-y (pole view)"), (0, 2, "x-z")), strict=True):
        if v is not None:
            ax.scatter(v[:, i], v[:, j], s=0.2, c="0.6")
        else:
            ax.add_patch(plt.Circle((0, 0), r, color="0.8"))
        for k in range(traj_B.shape[0]):
            m = valid[k]
            ax.plot(
                traj_B[k, m, i],
                traj_B[k, m, j],
                lw=0.6,
                color=_COLORS.get(str(outcome[k]), "k"),
                alpha=0.8,
            )
        lim = 4.0 * r
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_box_aspect(1.0)
        ax.set_title(f"body-fixed, {name} [m]", fontsize=10)
    ax = axes[2]
    if table is not None:
        land = table.dropna(subset=["land_lat_deg"])
        ax.scatter(table["lon_deg"], table["lat_deg"], s=6, c="0.7", label="launch sites")
        ax.scatter(
            land["land_lon_deg"], land["land_lat_deg"], s=6, c="tab:blue", label="landing sites"
        )
        ax.legend(loc="lower left", fontsize=8)
    ax.set_xlim(-180, 180)
    ax.set_ylim(-90, 90)
    ax.set_xlabel("longitude [deg]")
    ax.set_ylabel("latitude [deg]")
    for o, c in _COLORS.items():
        axes[0].plot([], [], color=c, label=o)
    axes[0].legend(loc="upper right", fontsize=8)
    return fig


def trajectories_html(
    traj_B: np.ndarray, valid: np.ndarray, outcome: np.ndarray, body: Any, path: str | Path
) -> Path:
    """Interactive plotly 3D view of body-fixed trajectories around the shape -> HTML file."""
    import plotly.graph_objects as go

    data: list[Any] = []
    shape = getattr(body, "shape", None)
    if shape is not None and hasattr(shape, "faces"):
        vtx, f = np.asarray(shape.vertices), np.asarray(shape.faces)
        data.append(
            go.Mesh3d(
                x=vtx[:, 0],
                y=vtx[:, 1],
                z=vtx[:, 2],
                i=f[:, 0],
                j=f[:, 1],
                k=f[:, 2],
                color="lightgray",
                opacity=1.0,
                name=body.name,
            )
        )
    for k in range(traj_B.shape[0]):
        m = valid[k]
        data.append(
            go.Scatter3d(
                x=traj_B[k, m, 0],
                y=traj_B[k, m, 1],
                z=traj_B[k, m, 2],
                mode="lines",
                line={"color": _HTML_COLORS.get(str(outcome[k]), "black"), "width": 2},
                name=f"{k}: {outcome[k]}",
                showlegend=False,
            )
        )
    fig = go.Figure(data=data)
    fig.update_layout(
        scene={
            "aspectmode": "data",
            "xaxis_title": "x_B [m]",
            "yaxis_title": "y_B [m]",
            "zaxis_title": "z_B [m]",
        },
        title="Sample trajectories, body-fixed frame",
    )
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.write_html(path, include_plotlyjs=True)
    return path


def save_all(table: pd.DataFrame, out_dir: str | Path) -> list[Path]:
    """Write every population figure as PNG into ``out_dir``; returns the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, f in (
        ("launch_statistics", fig_launch_statistics),
        ("flight_times", fig_flight_times),
        ("outcomes", fig_outcomes),
        ("observed_per_day", fig_observed_per_day),
        ("landing_latitudes", fig_landing_latitudes),
    ):
        fig = f(table)
        p = out / f"{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths

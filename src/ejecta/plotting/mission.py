"""Figures of capture campaigns (matplotlib, Agg) and the interactive 3D view (plotly).

Every function takes tables or an attempt detail and returns a figure; none integrates orbits.
"""

from __future__ import annotations

from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

from ejecta.stats import wilson_interval  # noqa: E402

PHASE_DV = {
    "separation": "dv_separation_m_s",
    "intercept": "dv_intercept_m_s",
    "mid-course": "dv_midcourse_m_s",
    "terminal": "dv_terminal_m_s",
    "return": "dv_return_m_s",
    "docking": "dv_docking_m_s",
    "total": "dv_total_m_s",
}


def fig_failure_reasons(df: pd.DataFrame, reasons: tuple[str, ...]) -> Figure:
    """Horizontal bars: attempts per outcome (success and each failure reason)."""
    counts = [int(df["success"].sum())] + [int((df["failure_reason"] == r).sum()) for r in reasons]
    labels = ["success", *reasons]
    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    colors = ["tab:green"] + ["tab:red"] * len(reasons)
    ax.barh(labels[::-1], counts[::-1], color=colors[::-1])
    for i, c in enumerate(counts[::-1]):
        ax.text(c, i, f" {c}", va="center")
    ax.set_xlabel("attempts")
    ax.set_title(f"Outcome of {len(df)} attempts")
    return fig


def fig_failure_budget(budget: pd.DataFrame) -> Figure:
    """Waterfall of the failure budget: attempts left after each stage (launched -> ... ->
    docked), and the loss at each step (``budget`` from
    :func:`ejecta.mission.analysis.failure_budget`)."""
    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    n = budget["attempts"].to_numpy()
    x = np.arange(len(n))
    ax.bar(x, n, color="tab:blue", label="remaining")
    lost = np.r_[0, n[:-1] - n[1:]]
    ax.bar(x, lost, bottom=n, color="tab:red", alpha=0.6, label="lost at this stage")
    for i, v in enumerate(n):
        ax.text(i, v, f"{v}", ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x, budget["stage"], rotation=20)
    ax.set_ylabel("attempts")
    ax.set_title("Failure budget")
    ax.legend(fontsize=8)
    return fig


def fig_dv_phases(df: pd.DataFrame) -> Figure:
    """Delta-v per phase (box plots over the attempts that flew that phase)."""
    data, labels = [], []
    for name, col in PHASE_DV.items():
        v = df[col].to_numpy(dtype=float)
        v = v[np.isfinite(v) & (v > 0)]
        if v.size:
            data.append(v)
            labels.append(f"{name}\n(n={v.size})")
    fig, ax = plt.subplots(figsize=(7, 3.6), layout="constrained")
    if data:
        ax.boxplot(data, tick_labels=labels, showfliers=True)
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no attempt left its parking orbit", ha="center", transform=ax.transAxes)
    ax.set_ylabel("Delta-v [m/s]")
    ax.set_title("Delta-v per phase")
    return fig


def binned_rate(x: np.ndarray, ok: np.ndarray, edges: np.ndarray) -> pd.DataFrame:
    """Success rate per bin of ``x`` with Wilson 95 % intervals."""
    rows = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        m = (x >= lo) & (x < hi)
        n, k = int(m.sum()), int(ok[m].sum())
        low, high = wilson_interval(k, n)
        rows.append(
            {
                "lo": lo,
                "hi": hi,
                "n": n,
                "k": k,
                "rate": k / n if n else np.nan,
                "low": low,
                "high": high,
            }
        )
    return pd.DataFrame(rows)


def fig_success_vs(df: pd.DataFrame) -> Figure:
    """Success rate against the particle's launch speed and its diameter (Wilson 95 % bars)."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), layout="constrained")
    ok = df["success"].to_numpy(dtype=bool)
    for ax, col, scale, label in (
        (axes[0], "particle_speed_m_s", 100.0, "launch speed [cm/s]"),
        (axes[1], "particle_diameter_m", 100.0, "diameter [cm]"),
    ):
        x = df[col].to_numpy(dtype=float) * scale
        lo, hi = np.nanmin(x), np.nanmax(x)
        edges = np.geomspace(max(lo, 1e-3), hi * 1.0001, 7) if hi > lo else np.array([lo, lo + 1])
        b = binned_rate(x, ok, edges)
        mid = np.sqrt(b["lo"] * b["hi"])
        has = b["n"] > 0
        ax.errorbar(
            mid[has],
            b["rate"][has],
            yerr=[
                np.clip(b["rate"] - b["low"], 0, None)[has],
                np.clip(b["high"] - b["rate"], 0, None)[has],
            ],
            fmt="o-",
            capsize=3,
        )
        for xm, n in zip(mid[has], b["n"][has], strict=True):
            ax.annotate(f"n={n}", (xm, 1.02), ha="center", fontsize=7)
        ax.set_xscale("log")
        # plain numbers at the bin centres: log-axis minor labels ("2x10^0") ran into each other
        ax.set_xticks(mid[has], [f"{v:.2g}" for v in mid[has]])
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(-0.02, 1.1)
        ax.set_xlabel(label + " (bin centre)")
        ax.set_ylabel("success rate")
    fig.suptitle("Success against particle speed and size")
    return fig


def fig_per_week(summary: pd.DataFrame, note: str = "") -> Figure:
    """Expected samples and sample mass returned per week (per variant)."""
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), layout="constrained")
    x = np.arange(len(summary))
    err = summary.get("samples_per_week_std", pd.Series(np.zeros(len(summary))))
    axes[0].bar(x, summary["samples_per_week"], yerr=err, capsize=3, color="tab:blue")
    axes[0].set_ylabel("samples / week")
    axes[1].bar(x, 1000 * summary["sample_mass_per_week_kg"], color="tab:orange")
    axes[1].set_ylabel("sample mass / week [g]")
    nothing = len(summary) == 0 or not float(np.nanmax(summary["samples_per_week"])) > 0.0
    for ax in axes:
        ax.set_xticks(x, summary["variant"], rotation=20)
        if nothing:
            # say so on a readable axis instead of an empty +-0.04 one
            ax.set_ylim(0.0, 1.0)
            ax.text(0.5, 0.5, "no samples returned", transform=ax.transAxes, ha="center")
    fig.suptitle("Samples returned per week" + (f"\n{note}" if note else ""), fontsize=10)
    return fig


TIMELINE = (
    ("launch", "t_launch_s"),
    ("detected", "t_detect_s"),
    ("filter converged", "t_converged_s"),
    ("depart", "t_depart_s"),
    ("arrive", "t_arrive_s"),
    ("contact", "t_contact_s"),
    ("docked", "t_docked_s"),
)


def fig_timeline(row: dict[str, Any] | pd.Series, t_end_flight: float | None = None) -> Figure:
    """Timeline of one attempt: its events and the phases between them [min after launch]."""
    t0 = float(row["t_launch_s"])
    pts = [
        (name, (float(row[c]) - t0) / 60.0)
        for name, c in TIMELINE
        if c in row and np.isfinite(float(row[c]))
    ]
    fig, ax = plt.subplots(figsize=(9, 3.4), layout="constrained")
    colors = plt.cm.viridis(np.linspace(0, 0.9, max(len(pts), 2)))
    for i in range(len(pts) - 1):
        ax.barh(
            0,
            pts[i + 1][1] - pts[i][1],
            left=pts[i][1],
            color=colors[i],
            height=0.4,
            label=f"{pts[i][0]} -> {pts[i + 1][0]}",
        )
    for i, (name, t) in enumerate(pts):
        ax.plot([t, t], [-0.3, 0.3], "k-", lw=0.8)
        ax.annotate(name, (t, 0.32 + 0.1 * (i % 3)), ha="center", fontsize=8)
    if t_end_flight is not None:
        te = (t_end_flight - t0) / 60.0
        ax.axvline(te, color="tab:red", ls="--", lw=1)
        ax.annotate("particle flight ends", (te, -0.5), color="tab:red", fontsize=8, ha="center")
    ax.set_yticks([])
    ax.set_ylim(-0.6, 0.8)
    ax.set_xlabel("minutes after launch")
    outcome = "success" if bool(row["success"]) else f"failed: {row['failure_reason']}"
    ax.set_title(f"Attempt {int(row['attempt'])}: {outcome}")
    if len(pts) > 1:
        # below the axes: inside it covered the event labels
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.32), fontsize=7, ncol=3)
    return fig


def fig_trajectories_3d(
    detail: Any, vertices: np.ndarray | None = None, faces: np.ndarray | None = None
) -> Any:
    """Interactive plotly 3D view of one attempt: body, particle, daughter, mothership.

    ``detail`` is an :class:`ejecta.mission.attempt.AttemptDetail`; positions in the inertial
    frame N [m].
    """
    import plotly.graph_objects as go

    fig = go.Figure()
    if vertices is not None and faces is not None:
        fig.add_trace(
            go.Mesh3d(
                x=vertices[:, 0],
                y=vertices[:, 1],
                z=vertices[:, 2],
                i=faces[:, 0],
                j=faces[:, 1],
                k=faces[:, 2],
                color="gray",
                opacity=0.6,
                name="body",
                flatshading=True,
            )
        )

    def line(xyz: np.ndarray, name: str, color: str, dash: str | None = None) -> None:
        fig.add_trace(
            go.Scatter3d(
                x=xyz[:, 0],
                y=xyz[:, 1],
                z=xyz[:, 2],
                mode="lines",
                name=name,
                line={"color": color, "width": 4, "dash": dash},
            )
        )

    if detail.particle is not None:
        line(detail.particle.states[:, :3], "particle", "orange")
    if detail.observer is not None:
        line(detail.observer.states[:, :3], "daughter (tracking)", "royalblue", "dot")

    def joined(segs: list) -> np.ndarray:
        # one trace per leg; re-plans split it into arcs, joined with NaN gaps
        parts = []
        for seg in segs:
            parts += [seg.states[:, :3], np.full((1, 3), np.nan)]
        return np.vstack(parts)

    if detail.outbound:
        line(joined(detail.outbound), f"daughter outbound ({len(detail.outbound)} arcs)", "blue")
    if detail.inbound:
        line(joined(detail.inbound), "daughter return", "green")
    if detail.mothership is not None:
        line(detail.mothership[:, 1:4], "mothership", "black")
    fig.update_layout(
        scene={
            "aspectmode": "data",
            "xaxis_title": "x_N [m]",
            "yaxis_title": "y_N [m]",
            "zaxis_title": "z_N [m]",
        },
        margin={"l": 0, "r": 0, "t": 30, "b": 0},
        title=f"Attempt {int(detail.row['attempt'])} (inertial frame N, Sun along +x)",
        legend={"x": 0, "y": 1},
    )
    return fig

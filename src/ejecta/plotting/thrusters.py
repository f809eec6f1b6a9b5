"""Figures of thruster layouts and 6-DOF time histories (the paper's Figure 10, both halves)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

if TYPE_CHECKING:
    from ejecta.thrusters.geometry import ThrusterSet
    from ejecta.thrusters.simulate import SimResult


def layout_figure(
    layout: ThrusterSet, title: str | None = None, arrow_scale: float = 0.6
) -> Figure:
    """3D view of the bus (sphere or box) with each thruster's position and exhaust direction.

    Arrows show the exhaust (plume) direction ``-u_i``, scaled by ``arrow_scale * R``; the
    thruster index is written next to each. Returns a matplotlib Figure.
    """
    fig = plt.figure(figsize=(6.5, 6.0))
    ax = fig.add_subplot(111, projection="3d")
    R = layout.bus_radius
    if layout.bus == "sphere":
        u, v = np.mgrid[0 : 2 * np.pi : 36j, 0 : np.pi : 18j]
        ax.plot_wireframe(
            R * np.cos(u) * np.sin(v),
            R * np.sin(u) * np.sin(v),
            R * np.cos(v),
            color="0.7",
            linewidth=0.4,
        )
    else:
        hx, hy, hz = 0.5 * np.asarray(layout.box_size)
        for sx in (-1, 1):
            for sy in (-1, 1):
                ax.plot([sx * hx] * 2, [sy * hy] * 2, [-hz, hz], color="0.6", lw=0.6)
                ax.plot([sx * hx] * 2, [-hy, hy], [sy * hz] * 2, color="0.6", lw=0.6)
                ax.plot([-hx, hx], [sx * hy] * 2, [sy * hz] * 2, color="0.6", lw=0.6)
    p = layout.positions
    e = -layout.directions * arrow_scale * R
    ok = layout.plume_ok()
    colors = np.where(ok, "tab:red", "k")
    ax.scatter(p[:, 0], p[:, 1], p[:, 2], c=list(colors), s=20, depthshade=False)
    ax.quiver(p[:, 0], p[:, 1], p[:, 2], e[:, 0], e[:, 1], e[:, 2], color=list(colors), lw=1.2)
    for i in range(layout.n):
        ax.text(*(p[i] * 1.12), str(i), fontsize=8)
    lim = 1.5 * max(R, float(np.max(np.abs(p))))
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title or f"{layout.name}: {layout.n} thrusters (arrows: exhaust)")
    return fig


def layout_figure_plotly(layout: ThrusterSet) -> Any:
    """Interactive 3D plotly figure of the layout (sphere surface, exhaust cones)."""
    import plotly.graph_objects as go

    R = layout.bus_radius
    u, v = np.mgrid[0 : 2 * np.pi : 40j, 0 : np.pi : 20j]
    traces = [
        go.Surface(
            x=R * np.cos(u) * np.sin(v),
            y=R * np.sin(u) * np.sin(v),
            z=R * np.cos(v),
            opacity=0.3,
            showscale=False,
            colorscale="Greys",
        )
    ]
    p = layout.positions
    e = -layout.directions
    traces.append(
        go.Cone(
            x=p[:, 0],
            y=p[:, 1],
            z=p[:, 2],
            u=e[:, 0],
            v=e[:, 1],
            w=e[:, 2],
            sizemode="absolute",
            sizeref=0.3 * R,
            anchor="tail",
            showscale=False,
        )
    )
    traces.append(
        go.Scatter3d(
            x=p[:, 0],
            y=p[:, 1],
            z=p[:, 2],
            mode="markers+text",
            text=[str(i) for i in range(layout.n)],
            marker={"size": 3},
        )
    )
    fig = go.Figure(traces)
    fig.update_layout(scene={"aspectmode": "data"}, title=f"{layout.name} ({layout.n} thrusters)")
    return fig


def time_history_figure(results: Mapping[str, SimResult]) -> Figure:
    """Tracking errors and thruster on-times for each allocator (the paper's Figure 10, lower).

    Rows: position error [m], attitude error [deg], thruster duty cycle (one panel per
    allocator); vertical lines mark the failure and its detection.
    """
    names = list(results)
    fig, axes = plt.subplots(
        2 + len(names), 1, figsize=(8, 2.2 * (2 + len(names))), sharex=True, layout="constrained"
    )
    for name in names:
        r = results[name]
        h = r.history
        axes[0].semilogy(h.t_s, np.maximum(h.pos_err_m, 1e-9), label=name)
        axes[1].semilogy(h.t_s, np.maximum(h.att_err_deg, 1e-9), label=name)
    for k, name in enumerate(names):
        r = results[name]
        dt = float(r.history.t_s.iloc[1] - r.history.t_s.iloc[0])
        duty = r.on_time / dt
        t = r.history.t_s.to_numpy()[:-1]
        ax = axes[2 + k]
        im = ax.imshow(
            duty.T,
            aspect="auto",
            origin="lower",
            cmap="viridis",
            vmin=0,
            vmax=1,
            extent=(t[0], t[-1] + dt, -0.5, duty.shape[1] - 0.5),
            interpolation="nearest",
        )
        ax.set_ylabel(f"{name}\nthruster")
        fig.colorbar(im, ax=ax, pad=0.01, fraction=0.04, label="duty cycle")
    m0 = results[names[0]].metrics
    for ax in axes:
        if m0.get("failure_time_s") is not None:
            ax.axvline(m0["failure_time_s"], color="r", ls="--", lw=0.8)
            ax.axvline(m0["detection_time_s"], color="orange", ls=":", lw=0.8)
    axes[0].set_ylabel("position error [m]")
    axes[1].set_ylabel("attitude error [deg]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    return fig

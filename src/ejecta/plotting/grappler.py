"""Figures of the grappler room: success maps, capture sequences, time histories, animation.

Images of the sequence use MuJoCo's offscreen renderer when an OpenGL backend works (a
display, or ``MUJOCO_GL=egl`` / ``osmesa``); on a headless machine without one they fall back to a
matplotlib 3D drawing of the same MuJoCo state (links as capsule axes, the rock as its hull
points or ellipsoid, the bus face as a square), in the bus frame.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

#: Whether MuJoCo's offscreen renderer worked in this process (None: not tried yet).
_GL_OK: bool | None = None

STATE_NAMES = ("approach", "deploy", "close", "hold", "check", "captured", "failed")


#: Axis labels of the sweep columns (the column names carry their unit after the last "_").
AXIS_LABELS = {
    "offset_m": "lateral offset [mm]",
    "spin_rad_s": "spin rate [rad/s]",
    "rel_speed_m_s": "closing speed [m/s]",
    "diameter_m": "rock diameter [m]",
    "tilt_rad": "spin-axis tilt [rad]",
    "misalign_deg": "spin-axis misalignment [deg]",
    "drive_speed_rad_s": "drive speed [rad/s]",
}


def _label(col: str) -> str:
    return AXIS_LABELS.get(col, col.replace("_", " "))


def success_map(
    df: pd.DataFrame,
    x: str = "offset_m",
    y: str = "spin_rad_s",
    facet: str = "diameter_m",
    title: str = "capture envelope",
) -> Figure:
    """Capture fraction over two swept variables, one panel per value of ``facet``.

    Parameters
    ----------
    df : DataFrame
        A sweep table (``ejecta.grappler.envelope.sweep``) with a boolean ``captured`` column.
    x, y : str
        Columns on the axes (offset in m is shown in mm).
    facet : str
        Column giving one panel per value (averaged over every other column).
    """
    values = sorted(df[facet].unique()) if facet in df else [None]
    fig, axes = plt.subplots(
        1, len(values), figsize=(4.2 * len(values), 3.6), squeeze=False, constrained_layout=True
    )
    im = None
    for ax, v in zip(axes[0], values, strict=True):
        sub = df if v is None else df[df[facet] == v]
        piv = sub.pivot_table(index=y, columns=x, values="captured", aggfunc="mean")
        xs = piv.columns.to_numpy(float)
        ys = piv.index.to_numpy(float)
        xscale = 1000.0 if x == "offset_m" else 1.0
        # Cells on the grid indices, labelled with the values: sweep grids are rarely uniform.
        im = ax.imshow(
            piv.to_numpy(float), origin="lower", aspect="auto", vmin=0.0, vmax=1.0, cmap="RdYlGn"
        )
        ax.set_xticks(range(xs.size), [f"{v * xscale:g}" for v in xs])
        ax.set_yticks(range(ys.size), [f"{v:g}" for v in ys])
        ax.set_xlabel(_label(x))
        ax.set_ylabel(_label(y))
        if v is not None:
            ax.set_title(f"{_label(facet).split(' [')[0]} = {v:g}")
    if im is not None:
        fig.colorbar(im, ax=axes[0].tolist(), label="capture fraction")
    fig.suptitle(title)
    return fig


def _frame_geometry(gm: Any, d: mujoco.MjData) -> dict[str, np.ndarray]:
    """Link segments, rock points and bus face corners in the bus frame [m]."""
    r_bus = d.xmat[gm.bus_body].reshape(3, 3)
    o = d.xpos[gm.bus_body]
    lb = gm.link_bodies.ravel()
    length = gm.scenario.arms.link_length
    starts = d.xpos[lb]
    ends = starts + length * d.xmat[lb].reshape(-1, 3, 3)[:, :, 0]
    seg = np.stack([(starts - o) @ r_bus, (ends - o) @ r_bus], axis=1)
    rr = d.xmat[gm.rock_body].reshape(3, 3)
    if gm.rock.vertices is not None:
        local = gm.rock.vertices
    else:
        u = np.random.default_rng(0).normal(size=(300, 3))
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        local = u * gm.rock.semi_axes
    # The rock body frame is where the mesh/ellipsoid is defined.
    rock_pts = ((d.xpos[gm.rock_body] + local @ rr.T) - o) @ r_bus
    bx, by, _ = (0.5 * s for s in gm.scenario.bus.size)
    face = np.array([[bx, by, 0], [-bx, by, 0], [-bx, -by, 0], [bx, -by, 0], [bx, by, 0]])
    return {"segments": seg, "rock": rock_pts, "face": face}


def _draw_state(ax: Any, gm: Any, d: mujoco.MjData, title: str) -> None:
    g = _frame_geometry(gm, d)
    ax.plot(g["face"][:, 0], g["face"][:, 1], g["face"][:, 2], color="0.3")
    na, nl = gm.shape
    colors = plt.cm.viridis(np.linspace(0, 0.9, na))
    for j, s in enumerate(g["segments"]):
        ax.plot(s[:, 0], s[:, 1], s[:, 2], color=colors[j // nl], lw=3)
    rp = g["rock"]
    ax.scatter(rp[:, 0], rp[:, 1], rp[:, 2], s=4, color="saddlebrown", alpha=0.6)
    lim = gm.scenario.arms.base_radius + 0.6 * nl * gm.scenario.arms.link_length
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-0.2 * lim, 1.8 * lim)
    ax.set_box_aspect((1, 1, 1))
    # scale bar along x at the foot of the panel: 3D axes carry no ticks
    bar = _nice_length(0.8 * lim)
    x0, y0, z0 = -0.9 * lim, -0.9 * lim, -0.15 * lim
    ax.plot([x0, x0 + bar], [y0, y0], [z0, z0], color="k", lw=2)
    ax.text(x0, y0, z0 + 0.08 * lim, f"{bar * 1e3:g} mm", fontsize=7)
    ax.set_title(title, fontsize=9)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_zticks([])


def _nice_length(x: float) -> float:
    """The largest 1, 2 or 5 x 10^k not above ``x`` (a scale-bar length) [m]."""
    k = np.floor(np.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10**k <= x:
            return float(m * 10**k)
    return float(10**k)


def _state_at(gm: Any, qpos: np.ndarray, d: mujoco.MjData | None = None) -> mujoco.MjData:
    d = d if d is not None else mujoco.MjData(gm.model)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(gm.model, d)
    return d


def sequence_figure(gm: Any, log: dict[str, np.ndarray], n_frames: int = 6) -> Figure:
    """Snapshots of the capture sequence (matplotlib 3D, bus frame)."""
    qpos = log["qpos"]
    t = log["qpos_t"]
    idx = np.linspace(0, len(qpos) - 1, n_frames).round().astype(int)
    fig = plt.figure(figsize=(3.0 * n_frames, 3.4), constrained_layout=True)
    d = mujoco.MjData(gm.model)
    for j, i in enumerate(idx):
        ax = fig.add_subplot(1, n_frames, j + 1, projection="3d")
        _draw_state(ax, gm, _state_at(gm, qpos[i], d), f"t = {t[i]:.2f} s")
    fig.suptitle(f"capture sequence ({gm.scenario.controller.strategy})")
    return fig


def render_frames(gm: Any, log: dict[str, np.ndarray], n_frames: int = 6) -> list[np.ndarray]:
    """RGB images of the sequence from MuJoCo's offscreen renderer; [] if no GL backend works."""
    global _GL_OK
    if _GL_OK is False or not (
        os.environ.get("MUJOCO_GL", "").lower() in ("egl", "osmesa") or os.environ.get("DISPLAY")
    ):
        # Headless without an explicit EGL/OSMesa backend: GLFW cannot open a context, and a
        # second failed attempt in the same process aborts it, so do not try.
        return []
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # GLFW/EGL complain loudly when no display exists
            renderer = mujoco.Renderer(gm.model, 360, 480)
        _GL_OK = True
    except Exception:  # noqa: BLE001 - any GL failure means: no renderer here
        _GL_OK = False
        return []
    frames = []
    try:
        qpos = log["qpos"]
        d = mujoco.MjData(gm.model)
        for i in np.linspace(0, len(qpos) - 1, n_frames).round().astype(int):
            d.qpos[:] = qpos[i]
            mujoco.mj_forward(gm.model, d)
            cam = mujoco.MjvCamera()
            cam.lookat[:] = d.xpos[gm.bus_body] + np.array([0.0, 0.0, 0.05])
            cam.distance = 0.45
            cam.azimuth = 60.0
            cam.elevation = -20.0
            renderer.update_scene(d, camera=cam)
            frames.append(renderer.render().copy())
    except Exception:  # noqa: BLE001
        return []
    finally:
        renderer.close()
    return frames


def time_history_figure(log: dict[str, np.ndarray], sim_time_s: float | None = None) -> Figure:
    """Contact force on the rock, drive torques, relative rate and state against time.

    ``sim_time_s`` (the capture's total simulated time) marks the caging test that follows the
    logged sequence: its pull checks are simulated but not logged step by step.
    """
    t = log["t"]
    fig, axes = plt.subplots(4, 1, figsize=(7, 8), sharex=True, constrained_layout=True)
    axes[0].plot(t, log["force_total"], label="total")
    axes[0].plot(t, log["force_max"], label="largest contact", lw=0.8)
    axes[0].set_ylabel("force on rock [N]")
    axes[0].legend(fontsize=8)
    axes[1].plot(t, log["tau"], lw=0.6)
    axes[1].set_ylabel("drive torque [N m]")
    axes[2].semilogy(t, np.maximum(log["rate_rel"], 1e-6))
    axes[2].set_ylabel("relative rate [rad/s]")
    axes[3].plot(t, log["state"], drawstyle="steps-post")
    axes[3].set_yticks(range(len(STATE_NAMES)), STATE_NAMES, fontsize=8)
    axes[3].set_xlabel("time [s]")
    if sim_time_s is not None and t.size and sim_time_s > t[-1] * (1 + 1e-6):
        for ax in axes:
            ax.axvspan(t[-1], sim_time_s, color="0.92")
        axes[0].text(
            0.5 * (t[-1] + sim_time_s),
            0.5,
            "caging test\n(pull checks,\nnot logged)",
            transform=axes[0].get_xaxis_transform(),
            ha="center",
            va="center",
            fontsize=8,
        )
        axes[3].set_xlim(0.0, sim_time_s)
    return fig


def write_animation(
    gm: Any, log: dict[str, np.ndarray], path: str | Path, fps: int = 10, max_frames: int = 60
) -> Path:
    """Short GIF of the capture (matplotlib 3D frames, PillowWriter)."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    path = Path(path)
    qpos = log["qpos"]
    t = log["qpos_t"]
    idx = np.linspace(0, len(qpos) - 1, min(max_frames, len(qpos))).round().astype(int)
    fig = plt.figure(figsize=(4, 4))
    ax = fig.add_subplot(projection="3d")
    d = mujoco.MjData(gm.model)

    def draw(j: int) -> list[Any]:
        ax.clear()
        _draw_state(ax, gm, _state_at(gm, qpos[idx[j]], d), f"t = {t[idx[j]]:.2f} s")
        return []

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def save_capture_figures(
    gm: Any,
    log: dict[str, np.ndarray],
    out: str | Path,
    animation: bool = False,
    sim_time_s: float | None = None,
) -> list[Path]:
    """Write the sequence images, the time history and optionally the GIF; return the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    frames = render_frames(gm, log)
    if frames:
        fig, axes = plt.subplots(1, len(frames), figsize=(3 * len(frames), 2.6))
        for ax, im in zip(np.atleast_1d(axes), frames, strict=True):
            ax.imshow(im)
            ax.axis("off")
        p = out / "sequence_render.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        files.append(p)
    fig = sequence_figure(gm, log)
    p = out / "sequence.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files.append(p)
    fig = time_history_figure(log, sim_time_s)
    p = out / "time_history.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    files.append(p)
    if animation:
        files.append(write_animation(gm, log, out / "capture.gif"))
    return files


def capture_vs_mass(table: pd.DataFrame, shipped_mass_kg: float | None = None) -> Figure:
    """Capture fraction (with Wilson 95 % bars) against grappler mass, one point per design.

    Parameters
    ----------
    table : DataFrame
        ``ejecta.grappler.search.run_search`` output: ``mass_kg``, ``capture``, ``capture_lo``,
        ``capture_hi``, ``feasible``.
    shipped_mass_kg : float, optional
        Mass of the shipped family member for the same slot (vertical line).
    """
    fig, ax = plt.subplots(figsize=(5.5, 4.0), constrained_layout=True)
    t = table.dropna(subset=["capture"]) if "capture" in table else table.iloc[:0]
    for feas, colour, label in ((True, "tab:blue", "feasible"), (False, "tab:grey", "infeasible")):
        sub = t[t["feasible"] == feas]
        if len(sub):
            err = np.vstack(
                [sub["capture"] - sub["capture_lo"], sub["capture_hi"] - sub["capture"]]
            )
            ax.errorbar(
                sub["mass_kg"] * 1000,
                sub["capture"],
                yerr=err,
                fmt="o",
                color=colour,
                label=label,
                capsize=2,
            )
    if shipped_mass_kg is not None:
        ax.axvline(shipped_mass_kg * 1000, color="tab:red", ls="--", label="shipped member")
    ax.set_xlabel("grappler mass [g]")
    ax.set_ylabel("capture fraction (slot contacts)")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8)
    ax.set_title("design search: capture vs mass")
    return fig

"""Figures of the air-bearing table: height map, static acceleration error, puck vs reference."""

from __future__ import annotations

from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

if TYPE_CHECKING:
    from ejecta.testbed.puck import PuckResult
    from ejecta.testbed.table import TableDesign


def table_figure(design: TableDesign) -> Figure:
    """Height map [mm] with contours, and the relative static acceleration error of the table."""
    from ejecta.testbed.table import static_acceleration

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    X, Y = np.meshgrid(design.x, design.y)
    h_mm = design.h * 1e3
    im = axes[0].pcolormesh(X, Y, h_mm, shading="auto", cmap="terrain")
    axes[0].contour(X, Y, h_mm, 15, colors="k", linewidths=0.4)
    fig.colorbar(im, ax=axes[0], label="height [mm]")
    axes[0].set_title(f"{design.params['body']} ({design.params['gravity']}) table surface")
    dx = design.x[1] - design.x[0]
    gy, gx = np.gradient(design.h, dx)
    a = static_acceleration(np.stack([gx, gy], -1), design.g)
    amag = np.linalg.norm(design.a_target, axis=-1)
    rel = np.linalg.norm(a - design.a_target, axis=-1) / np.maximum(amag, 1e-300)
    rel = np.where(design.inside, np.nan, rel)
    im2 = axes[1].pcolormesh(
        X, Y, np.log10(np.maximum(rel, 1e-8)), shading="auto", cmap="magma", vmin=-6, vmax=0
    )
    fig.colorbar(im2, ax=axes[1], label="log10 relative acceleration error")
    axes[1].set_title("static error (NaN: inside the body)")
    for ax in axes:
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    fig.tight_layout()
    return fig


def puck_figure(result: PuckResult, design: TableDesign | None = None) -> Figure:
    """Puck path vs the scaled orbital reference, and their distance over time."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    h = result.history
    axes[0].plot(h.x_ref_m, h.y_ref_m, "k-", label="scaled orbit (reference)")
    axes[0].plot(h.x_puck_m, h.y_puck_m, "r--", label="puck on the table")
    if design is not None:
        R = design.params["body_radius_m"] / design.params["scale"]
        th = np.linspace(0, 2 * np.pi, 200)
        axes[0].fill(R * np.cos(th), R * np.sin(th), color="0.8", label="body (equivalent)")
    axes[0].set_aspect("equal")
    axes[0].legend(fontsize=8)
    axes[0].set_xlabel("x [m]")
    axes[0].set_ylabel("y [m]")
    axes[0].set_title(f"{result.case}")
    axes[1].semilogy(h.t_s, np.maximum(h.err_m, 1e-12))
    axes[1].set_xlabel("table time [s]")
    axes[1].set_ylabel("puck - reference [m]")
    axes[1].set_title(f"similarity error (max rel {result.metrics['rel_err_max']:.2e})")
    fig.tight_layout()
    return fig

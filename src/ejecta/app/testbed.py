"""Testbed studies: design the air-bearing table or fly the puck on it, and write the folder.

The application side of ``ejecta table design`` / ``simulate``: :mod:`ejecta.testbed` computes
the surface and the puck's motion; this module writes the height map (NPY, CSV), the STL, the
design JSON, the figures and ``manifest.json``, in full or not at all.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ejecta.results import check_out_dir, staged_output, write_manifest, write_table
from ejecta.testbed import TableDesign, design_table, run_case
from ejecta.testbed.config import PuckConfig, TableDesignConfig
from ejecta.testbed.puck import planar_ring_layout

__all__ = ["design_and_write", "simulate_and_write"]


def design_and_write(
    cfg: TableDesignConfig, out: str | Path, *, seed: int, figure: bool = True
) -> tuple[TableDesign, dict[str, Path]]:
    """Design the table of ``cfg`` and write it into ``out``; returns the design and paths."""
    from ejecta.plotting.testbed import table_figure

    out = check_out_dir(out, "table design")
    design = design_table(
        cfg.body,
        gravity=cfg.gravity,
        scale=cfg.scale,
        time_scale=cfg.time_scale,
        size_m=cfg.size_m,
        resolution_m=cfg.resolution_m,
        max_slope_deg=cfg.max_slope_deg,
        machining_m=cfg.machining_m,
        include_centrifugal=cfg.include_centrifugal,
    )
    with staged_output(out, "table design") as tmp:
        written = design.save(tmp)
        if figure:
            written["png"] = tmp / "table.png"
            table_figure(design).savefig(written["png"], dpi=110)
        write_manifest(
            tmp, seed=seed, config=cfg, command="table design", extra={"metrics": design.metrics}
        )
    return design, {k: out / p.name for k, p in written.items()}


def simulate_and_write(
    design_dir: str | Path,
    cfg: PuckConfig,
    out: str | Path | None,
    *,
    seed: int,
    figures: bool = True,
) -> dict[str, Any]:
    """Fly every case of ``cfg`` on the design in ``design_dir``; write ``out`` when given.

    Returns the metrics per case.
    """
    from ejecta.plotting.testbed import puck_figure

    if out is not None:
        check_out_dir(out, "table simulate")
    design = TableDesign.load(design_dir)
    layout = planar_ring_layout() if cfg.thrusters else None
    results = {
        c: run_case(
            design,
            c,
            n_out=cfg.n_out,
            thrusters=layout,
            mu_friction=cfg.mu_friction,
            viscous_per_s=cfg.viscous_per_s,
            tilt_rad=tuple(cfg.tilt_rad),
        )
        for c in cfg.cases
    }
    metrics = {c: r.metrics for c, r in results.items()}
    if out is not None:
        with staged_output(out, "table simulate") as tmp:
            for c, res in results.items():
                write_table(res.history, tmp / f"puck_{c}.parquet")
                if figures:
                    puck_figure(res, design).savefig(tmp / f"puck_{c}.png", dpi=110)
            write_manifest(
                tmp,
                seed=seed,
                config=cfg,
                command="table simulate",
                extra={"metrics": metrics, "design": str(design_dir)},
            )
    return metrics

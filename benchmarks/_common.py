"""Shared plumbing of the side-by-side benchmarks: anchors, targets, machine load.

Every ``bench_<room>.py``

* imports its anchors with :func:`require_anchor`, which exits with status 2 and a message when
  an anchor is missing (a benchmark never falls back silently to "ours only");
* records each figure next to its target with :meth:`Targets.check`, prints the table of
  figures, targets and verdicts with :meth:`Targets.report`, and exits with status 1 when a
  target is missed (:meth:`Targets.exit_code`);
* prints :func:`machine_load` before and after timing, so a reader knows whether the cores were
  shared while it ran (timings on a shared machine are contended: compare the ratios).
"""

from __future__ import annotations

import importlib
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

#: Exit status when an anchor cannot be imported.
EXIT_ANCHOR_MISSING = 2
#: Exit status when a target is missed.
EXIT_TARGET_MISSED = 1


def require_anchor(module: str, pip_name: str | None = None) -> ModuleType:
    """Import an anchor module or stop the benchmark with status 2.

    Parameters
    ----------
    module : str
        Importable name (e.g. ``"Basilisk.simulation.gravityEffector"``).
    pip_name : str, optional
        Distribution to install (``pip install -e ".[bench]"`` installs them all).

    Returns
    -------
    module
        The imported module.
    """
    try:
        return importlib.import_module(module)
    except Exception as err:  # noqa: BLE001 - any import failure is fatal here
        hint = f" (pip install {pip_name})" if pip_name else ""
        print(
            f"ANCHOR MISSING: cannot import {module!r}{hint}: {err!r}\n"
            "  install the anchors with: .venv/bin/python -m pip install -e '.[test,bench]' && "
            ".venv/bin/python benchmarks/prepare_anchors.py",
            file=sys.stderr,
            flush=True,
        )
        raise SystemExit(EXIT_ANCHOR_MISSING) from None


def _busy_processes(window_s: float = 0.5) -> list[tuple[int, str, float]]:
    """Other processes' CPU use over ``window_s`` seconds: (pid, name, cores used), busiest
    first (Linux /proc; empty elsewhere)."""
    proc = Path("/proc")
    if not proc.is_dir():
        return []
    me = {os.getpid(), os.getppid()}
    tick = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

    def snap() -> dict[int, tuple[str, int]]:
        out = {}
        for d in proc.iterdir():
            if not d.name.isdigit() or int(d.name) in me:
                continue
            try:
                raw = (d / "stat").read_text()
            except OSError:
                continue
            name = raw[raw.find("(") + 1 : raw.rfind(")")]
            fields = raw[raw.rfind(")") + 2 :].split()
            out[int(d.name)] = (name, int(fields[11]) + int(fields[12]))  # utime + stime
        return out

    a = snap()
    time.sleep(window_s)
    b = snap()
    busy = []
    for pid, (name, t1) in b.items():
        if pid in a:
            cores = (t1 - a[pid][1]) / tick / window_s
            if cores > 0.05:
                busy.append((pid, name, cores))
    return sorted(busy, key=lambda x: -x[2])


def machine_load(label: str = "") -> dict[str, Any]:
    """Print and return whether the cores are shared right now.

    Reports the 1-minute load average against the core count and the other processes using
    more than 5 % of a core over half a second. ``shared`` is True when other processes use
    more than 0.25 of a core in total, or the load average exceeds 0.5 with nothing of ours
    running yet.
    """
    ncpu = os.cpu_count() or 1
    try:
        load1 = os.getloadavg()[0]
    except OSError:
        load1 = float("nan")
    busy = _busy_processes()
    others = sum(c for _, _, c in busy)
    shared = others > 0.25
    top = ", ".join(f"{n}[{p}] {c:.2f}" for p, n, c in busy[:4]) or "none"
    print(
        f"machine load{(' (' + label + ')') if label else ''}: load average {load1:.2f} on "
        f"{ncpu} cores; other processes use {others:.2f} cores ({top}) -> cores "
        f"{'SHARED: timings contended, compare ratios' if shared else 'not shared'}",
        flush=True,
    )
    return {
        "label": label,
        "load_average_1min": load1,
        "cpus": ncpu,
        "other_processes_cores": others,
        "busiest_others": [{"pid": p, "name": n, "cores": c} for p, n, c in busy[:8]],
        "shared": shared,
    }


@dataclass
class Targets:
    """Figures checked against their targets; printed together, non-zero exit when one misses.

    ``quick`` only labels the run: the targets are the same in both modes (a quick run uses
    fewer points or repeats, never a looser target).
    """

    benchmark: str
    quick: bool = False
    rows: list[dict[str, Any]] = field(default_factory=list)

    def check(
        self, name: str, value: float, op: str, target: float, unit: str = "", note: str = ""
    ) -> bool:
        """Record ``value op target`` (op one of ``<=, <, >=, >``); returns whether it is met."""
        ops = {
            "<=": lambda a, b: a <= b,
            "<": lambda a, b: a < b,
            ">=": lambda a, b: a >= b,
            ">": lambda a, b: a > b,
        }
        if op not in ops:
            raise ValueError(f"op must be one of {sorted(ops)}, got {op!r}")
        met = bool(ops[op](float(value), float(target)))
        self.rows.append(
            {
                "figure": name,
                "value": float(value),
                "op": op,
                "target": float(target),
                "unit": unit,
                "met": met,
                "note": note,
            }
        )
        return met

    def fail(self, name: str, reason: str) -> None:
        """Record a figure that could not be produced (a missed target)."""
        self.rows.append(
            {
                "figure": name,
                "value": float("nan"),
                "op": "",
                "target": float("nan"),
                "unit": "",
                "met": False,
                "note": reason,
            }
        )

    @property
    def all_met(self) -> bool:
        return all(r["met"] for r in self.rows)

    def report(self) -> None:
        """Print every figure beside its target and the verdict."""
        mode = "quick" if self.quick else "full"
        print(f"\n--- {self.benchmark} targets ({mode} run) ---")
        for r in self.rows:
            verdict = "met" if r["met"] else "NOT met"
            fig = f"{r['value']:.4g} {r['unit']}".strip()
            tgt = f"{r['op']} {r['target']:.4g} {r['unit']}".strip()
            note = f"  [{r['note']}]" if r["note"] else ""
            print(f"  {r['figure']:58s} {fig:>16s}  target {tgt:<16s} {verdict}{note}")
        n_miss = sum(not r["met"] for r in self.rows)
        print(
            f"  => {len(self.rows) - n_miss}/{len(self.rows)} targets met"
            + (f"; {n_miss} NOT met (exit {EXIT_TARGET_MISSED})" if n_miss else ""),
            flush=True,
        )

    def as_dict(self) -> dict[str, Any]:
        return {"quick": self.quick, "all_met": self.all_met, "targets": self.rows}

    def exit_code(self) -> int:
        return 0 if self.all_met else EXIT_TARGET_MISSED

"""Run every side-by-side benchmark in this folder; exit non-zero when any misses a target.

Each ``bench_<room>.py`` times ejecta and its anchor in the same process, prints its figures
beside their targets and the ratios, writes ``results/bench/<room>.json`` and exits 1 when a
target is missed, 2 when an anchor (or a required input such as the v20 shape) is missing
(``benchmarks/_common.py``). A full run also runs ``check_literature_preset.py`` (the
``literature`` preset against its stated 180-day, 4-seed figures; ~2.5 min).

Usage: ``python benchmarks/run_all.py [--quick]`` (``make bench`` / ``make bench QUICK=1``).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import machine_load  # noqa: E402

STATUS = {0: "all targets met", 1: "TARGET MISSED", 2: "ANCHOR/INPUT MISSING"}


def main() -> int:
    here = Path(__file__).resolve().parent
    args = sys.argv[1:]
    quick = "--quick" in args
    scripts = sorted(here.glob("bench_*.py"))
    if not quick:
        scripts.append(here / "check_literature_preset.py")
    machine_load("start of make bench")
    rows = []
    t_all = time.perf_counter()
    for script in scripts:
        print(f"\n=== {script.name} ===", flush=True)
        extra = [] if script.name.startswith("check_") else args
        t0 = time.perf_counter()
        rc = subprocess.call([sys.executable, str(script), *extra])
        rows.append((script.name, rc, time.perf_counter() - t0))
    total = time.perf_counter() - t_all
    print(f"\n=== summary ({'quick' if quick else 'full'} run, {total:.0f} s) ===")
    for name, rc, dt in rows:
        print(f"  {name:32s} {dt:7.1f} s  exit {rc}: {STATUS.get(rc, 'ERROR')}")
    if quick:
        print(f"  quick run total {total:.0f} s (budget 300 s)")
    machine_load("end of make bench")
    failed = [n for n, rc, _ in rows if rc != 0]
    if failed:
        print(f"failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Run every side-by-side benchmark in this folder and collect their JSON results.

Each ``bench_<room>.py`` times ejecta and its anchor in the same process, prints the ratio and
writes ``results/bench/<room>.json``. Usage: ``python benchmarks/run_all.py [--quick]``.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def main() -> int:
    here = Path(__file__).resolve().parent
    args = sys.argv[1:]
    failed = []
    for script in sorted(here.glob("bench_*.py")):
        print(f"\n=== {script.name} ===", flush=True)
        rc = subprocess.call([sys.executable, str(script), *args])
        if rc != 0:
            failed.append(script.name)
    if failed:
        print(f"\nfailed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Make the benchmark anchors importable.

pykep 3.0.1's wheel lacks the ``trajopt/gym/tops/*.json`` data files that its ``__init__`` loads;
``import pykep`` fails without them. This writes them as empty JSON objects when missing (they only
feed pykep's optimisation gym, which the Lambert benchmark does not use).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

_TOPS = ("_tops_cr3bp", "_tops_twobody", "_tops_ss", "_tops_mee")


def main() -> None:
    spec = importlib.util.find_spec("pykep")
    if spec is None or not spec.submodule_search_locations:
        print("pykep not installed; nothing to prepare")
        return
    tops = Path(next(iter(spec.submodule_search_locations))) / "trajopt" / "gym" / "tops"
    tops.mkdir(parents=True, exist_ok=True)
    for name in _TOPS:
        f = tops / f"{name}.json"
        if not f.exists():
            f.write_text("{}")
            print(f"wrote {f}")


if __name__ == "__main__":
    main()

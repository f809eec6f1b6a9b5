"""Navigation kernels compiled for a given gravity kernel, cached on disk across processes.

:mod:`ejecta.core.nav` calls its field model through the module global ``_gravity_accel``
(imported on one marked line). For another gravity kernel this writes a copy of that module
with the line pointing at it, under ``$EJECTA_CACHE_DIR/nav/`` (default ``~/.cache/ejecta``),
keyed by a hash of the sources involved, and imports it, so numba's ``cache=True`` works for
every kernel (the same mechanism as :func:`ejecta.dynamics.integrator_for`).
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
import threading
from pathlib import Path
from types import ModuleType
from typing import Any

import numba

from ejecta.core import nav as _default
from ejecta.core import point_mass as _pm

_LINE = "from ejecta.core.point_mass import accel_into as _gravity_accel  # NAV-GRAVITY-KERNEL-LINE"
_MODULES: dict[int, ModuleType] = {}
_LOCK = threading.Lock()


def cache_dir() -> Path:
    """Folder of the generated modules."""
    env = os.environ.get("EJECTA_CACHE_DIR")
    return (Path(env) if env else Path.home() / ".cache" / "ejecta") / "nav"


def kernels_for(kernel: Any) -> ModuleType:
    """The :mod:`ejecta.core.nav` kernels bound to a gravity kernel (a module-level @njit fn).

    Raises
    ------
    TypeError
        If ``kernel`` is not an importable module-level numba function.
    """
    if kernel is _pm.accel_into:
        return _default
    mod = _MODULES.get(id(kernel))
    if mod is not None:
        return mod
    py = getattr(kernel, "py_func", None)
    if py is None:
        raise TypeError(f"gravity kernel must be a numba @njit function, got {kernel!r}")
    modname, name = py.__module__, py.__name__
    try:
        owner = importlib.import_module(modname)
    except ImportError as exc:
        raise TypeError(f"gravity kernel module {modname!r} is not importable") from exc
    if getattr(owner, name, None) is not kernel:
        raise TypeError(f"gravity kernel {modname}.{name} must be reachable by that name")
    template = Path(_default.__file__).read_text()
    if _LINE not in template:  # pragma: no cover - guards edits of the template
        raise RuntimeError("ejecta.core.nav lost its gravity-kernel line")
    src = template.replace(_LINE, f"from {modname} import {name} as _gravity_accel")
    h = hashlib.sha1(src.encode())
    spec = importlib.util.find_spec(modname)
    if spec is not None and spec.origin:
        h.update(Path(spec.origin).read_bytes())
    h.update(numba.__version__.encode())
    uniq = f"_ejecta_nav_{h.hexdigest()[:16]}"
    with _LOCK:
        if uniq in sys.modules:
            mod = sys.modules[uniq]
        else:
            d = cache_dir()
            d.mkdir(parents=True, exist_ok=True)
            path = d / f"{uniq}.py"
            if not path.is_file() or path.read_text() != src:
                tmp = path.with_name(f".{uniq}.{os.getpid()}.tmp")
                tmp.write_text(src)
                os.replace(tmp, path)
            spec2 = importlib.util.spec_from_file_location(uniq, path)
            mod = importlib.util.module_from_spec(spec2)
            sys.modules[uniq] = mod
            spec2.loader.exec_module(mod)
        _MODULES[id(kernel)] = mod
    return mod

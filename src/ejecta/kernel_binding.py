"""Bind a numba template module to a gravity kernel, with numba's on-disk cache still working.

Jitted integrators and filters call their gravity field through a module global imported on one
marked line. Passing the kernel as an argument instead would make numba recompile in every new
process (its cache misses for dispatcher arguments), which costs tens of seconds per kernel. So for
each gravity kernel we write a copy of the template with that line pointing at the kernel, under
``$EJECTA_CACHE_DIR/<subdir>/`` (default ``~/.cache/ejecta``), named by a hash of every source it
depends on, and import it; numba then caches the copy like any module.

:func:`cache_lock` serialises the expensive builds of cache entries (the fast field grids) across
processes, so that Dask or test workers starting together build each entry once.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType
from typing import Any

import numba

_BOUND: dict[tuple[str, int], ModuleType] = {}
_LOCK = threading.Lock()
_BUILD_LOCK = threading.RLock()


def cache_root() -> Path:
    """Root of generated modules and grids: ``$EJECTA_CACHE_DIR`` or ``~/.cache/ejecta``."""
    env = os.environ.get("EJECTA_CACHE_DIR")
    return Path(env) if env else Path.home() / ".cache" / "ejecta"


@contextmanager
def cache_lock(name: str) -> Iterator[None]:
    """Hold an exclusive inter-process lock ``<cache_root>/locks/<name>.lock`` (POSIX flock).

    Used around expensive builds of cache entries so that concurrent processes build once.
    Where ``fcntl`` is unavailable (Windows) it only serialises threads of this process.
    """
    folder = cache_root() / "locks"
    folder.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        with _BUILD_LOCK:
            yield
        return
    with open(folder / f"{name}.lock", "a") as fh:
        fcntl.flock(fh.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)


def _source_of(module_name: str) -> str:
    spec = importlib.util.find_spec(module_name)
    if spec is None or spec.origin is None:
        return ""
    try:
        return Path(spec.origin).read_text()
    except OSError:
        return ""


def bind_gravity_kernel(
    template: ModuleType,
    marker_line: str,
    kernel: Any,
    *,
    subdir: str,
    deps: tuple[str, ...] = (),
) -> ModuleType:
    """The template module compiled against ``kernel`` (a module-level numba function).

    Parameters
    ----------
    template : module
        The numba module whose source holds ``marker_line``.
    marker_line : str
        The exact import line of the template that names its gravity kernel.
    kernel : numba dispatcher
        A module-level ``@njit`` function, reachable as ``<module>.<name>``.
    subdir : str
        Folder under :func:`cache_root` for the generated modules.
    deps : tuple of str
        Further modules whose sources the generated code depends on (hashed into its name).

    Raises
    ------
    TypeError
        If ``kernel`` is not an importable module-level numba function.
    """
    key = (template.__name__, id(kernel))
    mod = _BOUND.get(key)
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
        raise TypeError(
            f"gravity kernel {modname}.{name} must be a module-level @njit function "
            "reachable by that name"
        )
    text = Path(template.__file__).read_text()
    if marker_line not in text:  # pragma: no cover - guards edits of the template
        raise RuntimeError(f"{template.__name__} lost its gravity-kernel line")
    src = text.replace(marker_line, f"from {modname} import {name} as _gravity_accel")
    h = hashlib.sha1(src.encode())
    for dep in (*deps, modname):
        h.update(_source_of(dep).encode())
    h.update(numba.__version__.encode())
    uniq = f"_ejecta_{subdir}_{h.hexdigest()[:16]}"
    with _LOCK:
        mod = _BOUND.get(key)
        if mod is not None:
            return mod
        if uniq in sys.modules:
            mod = sys.modules[uniq]
        else:
            folder = cache_root() / subdir
            folder.mkdir(parents=True, exist_ok=True)
            path = folder / f"{uniq}.py"
            if not path.is_file() or path.read_text() != src:
                tmp = folder / f".{uniq}.{os.getpid()}.tmp"
                tmp.write_text(src)
                os.replace(tmp, path)
            spec = importlib.util.spec_from_file_location(uniq, path)
            assert spec is not None and spec.loader is not None
            mod = importlib.util.module_from_spec(spec)
            sys.modules[uniq] = mod
            spec.loader.exec_module(mod)
        _BOUND[key] = mod
    return mod

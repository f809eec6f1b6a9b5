"""ejecta: design and simulate missions that capture particles ejected by active asteroids.

Layers (lower never imports higher): ``constants`` -> ``core`` (numba kernels) -> ``body`` /
``gravity`` -> ``dynamics`` -> ``environment``, ``nav``, ``lambert`` -> ``guidance``,
``thrusters``, ``grappler`` -> ``mission`` -> ``plotting`` / ``cli``.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("ejecta")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]

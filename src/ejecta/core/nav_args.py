"""Argument bundles and status codes of the jitted filters (:mod:`ejecta.core.nav_filters`).

Named tuples, which numba passes like plain tuples. They live outside the filter template (which
is copied once per gravity kernel, :mod:`ejecta.nav.kernels`) so that every bound copy shares the
same classes.

* :class:`FilterField` the filter's gravity model (point mass or a body-fixed field kernel);
* :class:`Prediction` integration substeps and process noise;
* :class:`Track` the measurement history; :class:`MeasurementModel` its form and noise;
* :class:`UpdateRules` iterations and gating of the measurement update;
* :class:`FilterArgs` the five above together, as the kernels take them;
* :class:`FilterWork` preallocated scratch of one run.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

STATUS_OK = 0
STATUS_LOST_GATE = 1
STATUS_LOST_PD = 2
STATUS_LOST_NAN = 3

#: measurement rows at most (two lines of sight of three components)
M_MAX = 6


class FilterField(NamedTuple):
    """The filter's gravity model.

    Attributes
    ----------
    mu : point-mass gravitational parameter [m^3/s^2].
    use_field : 12-state models: propagate with the bound body-fixed gravity kernel
        ``_gravity_accel(r_B, kdata, out)`` instead of the point mass.
    kdata : the kernel's data tuple (``(mu,)`` for the point mass).
    spin : (2,) body spin ``[w, wdot]`` [rad/s, rad/s^2] (times from the epoch where N = B).
    """

    mu: float
    use_field: bool
    kdata: tuple
    spin: np.ndarray


class Prediction(NamedTuple):
    """Time update settings.

    Attributes
    ----------
    n_sub : integration substeps between epochs.
    qpar : (3,) process noise: 18-state models ``[q, -, fade]`` (Q = q I per step); 12-state
        models ``[q_s, q_p, fade]`` white-acceleration densities [m^2/s^3] of the spacecraft and
        the particle; ``fade`` the fading-memory factor per second (1 = off).
    """

    n_sub: int
    qpar: np.ndarray


class Track(NamedTuple):
    """Measurement history: epochs ``times`` (T,) [s], unit LOS ``z_p``, ``z_b`` (T, 3)
    spacecraft -> particle and -> body centre (inertial), ``valid`` (T,) particle measurement
    present."""

    times: np.ndarray
    z_p: np.ndarray
    z_b: np.ndarray
    valid: np.ndarray


class MeasurementModel(NamedTuple):
    """``form`` (0 los3, 1 tangent), ``use_bennu`` (also the body-centre LOS), and the 1-sigma
    angular noises ``eps_p``, ``eps_b`` [rad]."""

    form: int
    use_bennu: bool
    eps_p: float
    eps_b: float


class UpdateRules(NamedTuple):
    """``n_iter`` update iterations (1 = EKF), NIS ``gate`` (<= 0: off) and ``max_rejects``
    consecutive rejections before the track is lost."""

    n_iter: int
    gate: float
    max_rejects: int


class FilterArgs(NamedTuple):
    """Everything a filter kernel needs besides the initial estimate: ``track``, ``field``,
    ``prediction``, ``measurement``, ``rules``."""

    track: Track
    field: FilterField
    prediction: Prediction
    measurement: MeasurementModel
    rules: UpdateRules


class FilterWork(NamedTuple):
    """Scratch of one filter run (n states, M_MAX measurement rows)."""

    Phi: np.ndarray
    tmp: np.ndarray
    h: np.ndarray
    H: np.ndarray
    R: np.ndarray
    S: np.ndarray
    PHt: np.ndarray
    K: np.ndarray
    nu: np.ndarray
    w: np.ndarray
    E: np.ndarray
    Tf: np.ndarray
    zvec: np.ndarray
    xbar: np.ndarray
    A: np.ndarray
    uu: np.ndarray


class FilterOutput(NamedTuple):
    """Histories of one run: ``X`` (T, n), ``P`` (T, n, n), ``nis`` (T,), ``nrows`` (T,),
    ``accepted`` (T,), ``K`` (T or 1, n, M_MAX)."""

    X: np.ndarray
    P: np.ndarray
    nis: np.ndarray
    nrows: np.ndarray
    accepted: np.ndarray
    K: np.ndarray

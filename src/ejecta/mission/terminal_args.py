"""Argument bundles of the terminal-approach kernel (:mod:`ejecta.mission.terminal_kernels`).

Named tuples, which numba passes into jitted code like plain tuples, so that ``run_chunk`` takes
a few arguments grouped by meaning instead of three dozen positional ones (the pattern of
:mod:`ejecta.core.integrator_args`). They live in a module of their own so that numba's
on-disk cache keys stay stable. Built by :func:`ejecta.mission.terminal._run`:

* :class:`Thrusters` the layout's wrench matrix, thrusts and the allocator's data (per run);
* :class:`Approach` the craft's inertia, reference attitude, approach axis, the target's spin
  and photocentre offset (per run);
* :class:`Chunk` the target truth at the chunk's ends, the held differential gravity, the
  chunk's noise draws and its history rows (per chunk);
* :class:`LoopState` the arrays the kernel updates in place and keeps between chunks (state,
  estimate, accumulators, contact output, PWM carry and the LP warm-start workspace).

The float parameters stay in the vector ``prm`` indexed by ``terminal_kernels.P_*``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Thrusters(NamedTuple):
    """Thruster layout and allocator data.

    Attributes
    ----------
    W : (6, n) body wrench [F; L] per newton of each thruster [-, m].
    f_nom : (n,) nominal thrust [N] (the on-board model).  f_true : (n,) true thrust [N].
    act_idx : (na,) int64 indices of the thrusters the allocator uses.
    a_act : (6, na) normalised wrench columns of those.  wscale : (6,) wrench normalisation
        [N, N m].
    c_lp : (na + 1,) LP costs (last: the saturation variable).  pinv : (na, 6) pseudo-inverse.
    nullv : (na,) positive null vector (pinv + null allocator).
    """

    W: np.ndarray
    f_nom: np.ndarray
    f_true: np.ndarray
    act_idx: np.ndarray
    a_act: np.ndarray
    wscale: np.ndarray
    c_lp: np.ndarray
    pinv: np.ndarray
    nullv: np.ndarray


class Approach(NamedTuple):
    """Fixed geometry of one run.

    Attributes
    ----------
    J : (3,) principal inertia [kg m^2].  q_ref : (4,) reference attitude q_NB (scalar first).
    axis_hat : (3,) estimated approach axis (unit, from the target towards the approach side).
    spin_true : (3,) true spin axis (unit).  spin_vec : (3,) target's angular velocity [rad/s].
    meas_bias : (3,) photocentre offset of the target [m] (constant).
    """

    J: np.ndarray
    q_ref: np.ndarray
    axis_hat: np.ndarray
    spin_true: np.ndarray
    spin_vec: np.ndarray
    meas_bias: np.ndarray


class Chunk(NamedTuple):
    """Inputs (and the history output) of one chunk of control periods.

    Attributes
    ----------
    n_steps : control periods to run.  tc0, tc1 : chunk start and end [s].
    tg0, tg1 : (6,) target truth at ``tc0`` / ``tc1`` [m, m/s] (Hermite interpolated).
    g_diff : (3,) craft-minus-target gravity [m/s^2] held over the chunk (unused when
        ``prm[P_MU] > 0``).  noise : (n_steps, 3) standard normals (two bearing axes, range).
    hist : (rows, HIST_COLS) written in place, one row per period (0 rows: not recorded).
    """

    n_steps: int
    tc0: float
    tc1: float
    tg0: np.ndarray
    tg1: np.ndarray
    g_diff: np.ndarray
    noise: np.ndarray
    hist: np.ndarray


class LoopState(NamedTuple):
    """Arrays the kernel updates in place, kept between chunks.

    Attributes
    ----------
    y : (14,) craft truth r_N [m], v_N [m/s], q_NB, w_B [rad/s], mass [kg].
    xe, P : (6,), (6, 6) relative estimate (target - craft) and its covariance.
    carry : (n,) PWM error carry [s].  acc : (A_N,) accumulators.  out : (O_N,) contact output.
    ws, wsi : the LP warm-start workspace (see ``terminal_kernels.allocate``).
    """

    y: np.ndarray
    xe: np.ndarray
    P: np.ndarray
    carry: np.ndarray
    acc: np.ndarray
    out: np.ndarray
    ws: np.ndarray
    wsi: np.ndarray

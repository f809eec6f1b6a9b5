"""Adaptive DOP853 integration of many particles with surface-impact and escape events (numba).

Integrator: the explicit Runge-Kutta pair of Dormand & Prince of order 8(5,3) with its 7th-order
dense output (Hairer, Norsett & Wanner, *Solving ODEs I*, 2nd ed. 1993, Sec. II.5 and II.10; the
step-size control, error norm and initial step copy SciPy's ``solve_ivp(method="DOP853")`` so that
both run at the *same* tolerance on the same problem: SAFETY 0.9, factors 0.2-10, exponent -1/8,
RMS norm over the 6 components of ``atol + rtol * max(|y_old|, |y_new|)``).

Equations of motion, state ``y = (r, v)`` [m, m/s]:

* frame 0, inertial N (body-centred, non-rotating, = B at t = 0)::

      r'' = C_NB(t) g(C_BN(t) r) + a_srp + a_th + a_tide

* frame 1, body-fixed rotating B, with spin W(t) = w0 + wdot t about +z (Scheeres 2012, *Orbital
  Motion in Strongly Perturbed Environments*, Eq. 4.4)::

      r'' = g(r) - 2 W x r' - W x (W x r) - W' x r + C_BN(t) (a_srp + a_th + a_tide)

  rotation angle theta(t) = w0 t + wdot t^2 / 2; C_NB = R_z(theta).

Perturbations (:mod:`ejecta.core.perturbations`): SRP a_srp (off in the body's shadow when a
shadow radius is set), the body's thermal emission a_th (which uses the particle's SRP area-to-
mass ratio) and the solar tide a_tide; their constants travel in the vector ``pert``.

Gravity ``g`` is a kernel with the convention of :mod:`ejecta.core` (``accel_into(r_B, data,
out)``). A numba dispatcher passed as an argument makes numba's cache miss in every new process
(the dispatcher's type is keyed by object identity), so this module is a *template*: the gravity
kernel is the module global ``_gravity_accel`` imported on the marked line below, and
:func:`ejecta.dynamics.integrator_for` writes a copy of this file with that one line changed for
each gravity kernel, which numba then caches on disk like any module.

Events (checked after every accepted step):

* impact: the step's path is sampled with the quintic Hermite interpolant of (r, v, a) at both
  ends (free: a is the first stage of the next step) and tested with the exact ray-parity
  point-in-mesh test of :mod:`ejecta.core.surface`. Samples are spaced by the surface clearance
  bound of :func:`ejecta.core.surface.clearance` (a rigorous lower bound of the distance to the
  surface), never closer than ``sample_len``: only grazes shallower than about ``sample_len``
  can go unseen. The first inside sample
  after an outside one brackets the crossing; the bracket is refined by bisection on the DOP853
  dense output (7th order) to 1e-7 s and closed with the exact segment/facet intersection, which
  gives the landing facet and time.
* escape: |r| > ``esc_radius`` with positive two-body energy v^2/2 - mu/|r| (inertial velocity);
  the crossing of the escape radius is located by bisection on the dense output.
* end time ``t_max``.

Arguments travel in the named-tuple bundles of :mod:`ejecta.core.integrator_args`. One particle
(:func:`_propagate_one`) is: classify the start (:func:`_start_on_surface`), then per step the
step control (:func:`_accepted_step`), impact (:func:`_impact_in_step`: :func:`_march` screens,
:func:`_locate_impact` refines on the dense output), escape (:func:`_escape_in_step`), the dense
output at requested times (:func:`_outputs_in_step`) and the swept angle (:func:`_sweep`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ejecta.constants._body import AU
from ejecta.core import dop853_coefficients as _dc
from ejecta.core import surface as _sf
from ejecta.core.codes import ESCAPE, IMPACT, MAX_STEPS, OK, START_INSIDE, STEP_TOO_SMALL, TIMEOUT
from ejecta.core.integrator_args import (
    Events,
    Model,
    Outputs,
    Particles,
    Perturbations,
    Spin,
    Tolerances,
    Work,
)
from ejecta.core.perturbations import (
    PERT_GM_SUN,
    PERT_SHADOW_RADIUS,
    PERT_THERMAL_ETA,
    add_srp,
    add_thermal,
    add_tide,
    in_shadow,
    sun_position,
)
from ejecta.core.point_mass import accel_into as _gravity_accel  # GRAVITY-KERNEL-LINE

# Outcome codes (TIMEOUT, IMPACT, ESCAPE) and status codes (OK, MAX_STEPS, STEP_TOO_SMALL,
# START_INSIDE) come from ejecta.core.codes, wrapped as IntEnums by ejecta.dynamics.

_A = np.ascontiguousarray(_dc.A)
_B = np.ascontiguousarray(_dc.B)
_C = np.ascontiguousarray(_dc.C)
_E3 = np.ascontiguousarray(_dc.E3)
_E5 = np.ascontiguousarray(_dc.E5)
_D = np.ascontiguousarray(_dc.D)

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
ERR_EXP = -1.0 / 8.0


_BISECT_DT = 1e-7  # [s] width at which the impact/escape brackets stop shrinking
_LEAVE_SPEED = 1e-9  # [m/s] outward speed below which a start on the surface counts as landed


# ----------------------------------------------------------------------------------------------
# Equations of motion and frames


@njit(cache=True, inline="always")
def rhs(
    t: float,
    y: np.ndarray,
    out: np.ndarray,
    sp: Spin,
    gdata: tuple,
    fo: Perturbations,
    k_srp: float,
    wk: np.ndarray,
) -> None:
    """Time derivative of the state y (6,) at t [s] into ``out`` (6,); ``wk`` (15,) scratch.

    ``sp`` frame and spin, ``gdata`` the gravity kernel's data, ``fo`` the perturbation
    constants (its arrays are taken out only when a perturbation is on), ``k_srp`` the
    particle's SRP acceleration at 1 au [m/s^2].
    """
    frame = sp.frame
    w0 = sp.w0
    wdot = sp.wdot
    th = w0 * t + 0.5 * wdot * t * t
    c = np.cos(th)
    s = np.sin(th)
    rb = wk[0:3]
    ab = wk[3:6]
    rs = wk[6:9]
    rn = wk[9:12]
    ap = wk[12:15]
    _body_position(frame, c, s, y, rb)
    _gravity_accel(rb, gdata, ab)
    ap[0] = 0.0
    ap[1] = 0.0
    ap[2] = 0.0
    if k_srp != 0.0 or fo.tide:
        pert = fo.pert
        sun_position(t, fo.sun_t, fo.sun_r, fo.sun_v, rs)
        if frame == 0:
            rn[0] = y[0]
            rn[1] = y[1]
            rn[2] = y[2]
        else:
            rn[0] = c * y[0] - s * y[1]
            rn[1] = s * y[0] + c * y[1]
            rn[2] = y[2]
        if k_srp != 0.0:
            r_sh = pert[PERT_SHADOW_RADIUS]
            if not (r_sh > 0.0 and in_shadow(rn, rs, r_sh)):
                add_srp(rn, rs, k_srp, AU, ap)
            if pert[PERT_THERMAL_ETA] != 0.0:
                add_thermal(rn, rs, k_srp, AU, pert, ap)
        if fo.tide:
            add_tide(rn, rs, pert[PERT_GM_SUN], ap)
    out[0] = y[3]
    out[1] = y[4]
    out[2] = y[5]
    if frame == 0:
        out[3] = c * ab[0] - s * ab[1] + ap[0]
        out[4] = s * ab[0] + c * ab[1] + ap[1]
        out[5] = ab[2] + ap[2]
    else:
        w = w0 + wdot * t
        out[3] = ab[0] + 2.0 * w * y[4] + w * w * y[0] + wdot * y[1] + c * ap[0] + s * ap[1]
        out[4] = ab[1] - 2.0 * w * y[3] + w * w * y[1] - wdot * y[0] - s * ap[0] + c * ap[1]
        out[5] = ab[2] + ap[2]


@njit(cache=True)
def rhs_batch(
    t: np.ndarray, y: np.ndarray, spin: Spin, gdata: tuple, pert: Perturbations, k_srp: float
) -> np.ndarray:
    """``rhs`` at (M,) times and (M, 6) states -> (M, 6) derivatives (for tests and checks)."""
    out = np.empty_like(y)
    wk = np.empty(15)
    for k in range(y.shape[0]):
        rhs(t[k], y[k], out[k], spin, gdata, pert, k_srp, wk)
    return out


@njit(cache=True, inline="always")
def _body_position(frame: int, c: float, s: float, y: np.ndarray, pb: np.ndarray) -> None:
    """Body-fixed position of state y into pb (3,): rotated by the body angle (cos c, sin s)
    about z in the inertial frame (0), as is in the body frame (1)."""
    if frame == 0:
        pb[0] = c * y[0] + s * y[1]
        pb[1] = -s * y[0] + c * y[1]
        pb[2] = y[2]
    else:
        pb[0] = y[0]
        pb[1] = y[1]
        pb[2] = y[2]


@njit(cache=True, inline="always")
def _to_body(t: float, y: np.ndarray, sp: Spin, pb: np.ndarray) -> None:
    """Body-fixed position of state y (integration frame) at t into pb (3,)."""
    if sp.frame == 0:
        th = sp.w0 * t + 0.5 * sp.wdot * t * t
        _body_position(0, np.cos(th), np.sin(th), y, pb)
    else:
        _body_position(1, 1.0, 0.0, y, pb)


@njit(cache=True, inline="always")
def _to_inertial(t: float, y: np.ndarray, sp: Spin, yn: np.ndarray) -> None:
    """Inertial state (6,) of state y (integration frame) at t into yn."""
    if sp.frame == 0:
        for k in range(6):
            yn[k] = y[k]
        return
    th = sp.w0 * t + 0.5 * sp.wdot * t * t
    w = sp.w0 + sp.wdot * t
    c = np.cos(th)
    s = np.sin(th)
    vx = y[3] - w * y[1]
    vy = y[4] + w * y[0]
    yn[0] = c * y[0] - s * y[1]
    yn[1] = s * y[0] + c * y[1]
    yn[2] = y[2]
    yn[3] = c * vx - s * vy
    yn[4] = s * vx + c * vy
    yn[5] = y[5]


@njit(cache=True, inline="always")
def _rel_speed(t: float, y: np.ndarray, sp: Spin) -> float:
    """Speed relative to the rotating body [m/s] (rotation-invariant, so any axes)."""
    if sp.frame == 1:
        return np.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    w = sp.w0 + sp.wdot * t
    vx = y[3] + w * y[1]
    vy = y[4] - w * y[0]
    return np.sqrt(vx * vx + vy * vy + y[5] * y[5])


@njit(cache=True, inline="always")
def _norm3(p: np.ndarray) -> float:
    return np.sqrt(p[0] ** 2 + p[1] ** 2 + p[2] ** 2)


# ----------------------------------------------------------------------------------------------
# DOP853 step, error norm and dense output


@njit(cache=True, inline="always")
def _stages(
    t: float, y: np.ndarray, h: float, first: int, last: int, model: Model, w: Work
) -> None:
    """Stages first..last-1 of the DOP853 tableau into w.K (the earlier ones already there)."""
    sp = model.spin
    gd = model.gdata
    fo = model.perturbations
    ks = model.k_srp
    wk = w.wk
    K = w.K
    ytmp = w.ytmp
    for s in range(first, last):
        for m in range(6):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, m]
            ytmp[m] = y[m] + h * acc
        rhs(t + _C[s] * h, ytmp, K[s], sp, gd, fo, ks, wk)


@njit(cache=True, inline="always")
def _rk_step(t: float, y: np.ndarray, h: float, tol: Tolerances, model: Model, w: Work) -> float:
    """One DOP853 step of size h from (t, y, w.f); fills w.K[0:13], w.ynew, w.fnew.

    Returns SciPy's error norm of the step.
    """
    K = w.K
    ynew = w.ynew
    fnew = w.fnew
    f = w.f
    atol = tol.atol
    rtol = tol.rtol
    for m in range(6):
        K[0, m] = f[m]
    _stages(t, y, h, 1, 12, model, w)
    for m in range(6):
        acc = 0.0
        for j in range(12):
            acc += _B[j] * K[j, m]
        ynew[m] = y[m] + h * acc
    rhs(t + h, ynew, fnew, model.spin, model.gdata, model.perturbations, model.k_srp, w.wk)
    for m in range(6):
        K[12, m] = fnew[m]
    e5 = 0.0
    e3 = 0.0
    for m in range(6):
        sc = atol[m] + rtol * max(abs(y[m]), abs(ynew[m]))
        a5 = 0.0
        a3 = 0.0
        for j in range(13):
            a5 += _E5[j] * K[j, m]
            a3 += _E3[j] * K[j, m]
        a5 /= sc
        a3 /= sc
        e5 += a5 * a5
        e3 += a3 * a3
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * 6.0)


@njit(cache=True)
def _dense_prepare(t: float, y: np.ndarray, h: float, model: Model, w: Work) -> None:
    """Three extra stages and the 7 coefficient rows w.F (7, 6) of the DOP853 interpolant."""
    K = w.K
    F = w.F
    ynew = w.ynew
    fnew = w.fnew
    _stages(t, y, h, 13, 16, model, w)
    for m in range(6):
        dy = ynew[m] - y[m]
        F[0, m] = dy
        F[1, m] = h * K[0, m] - dy
        F[2, m] = 2.0 * dy - h * (fnew[m] + K[0, m])
        for q in range(4):
            acc = 0.0
            for j in range(16):
                acc += _D[q, j] * K[j, m]
            F[3 + q, m] = h * acc


@njit(cache=True)
def _dense_eval(s: float, y: np.ndarray, F: np.ndarray, out: np.ndarray) -> None:
    """DOP853 dense output at fraction s of the step (0 -> y_old, 1 -> y_new)."""
    for m in range(6):
        acc = 0.0
        for i in range(7):
            acc += F[6 - i, m]
            if i % 2 == 0:
                acc *= s
            else:
                acc *= 1.0 - s
        out[m] = acc + y[m]


@njit(cache=True)
def _dense_body(
    s: float,
    t: float,
    h: float,
    y: np.ndarray,
    sp: Spin,
    F: np.ndarray,
    yd: np.ndarray,
    p: np.ndarray,
) -> None:
    """Body-fixed position on the dense output F at fraction s of the step into p (yd: scratch)."""
    _dense_eval(s, y, F, yd)
    _to_body(t + s * h, yd, sp, p)


@njit(cache=True)
def _hermite5(
    s: float,
    h: float,
    y0: np.ndarray,
    f0: np.ndarray,
    y1: np.ndarray,
    f1: np.ndarray,
    out: np.ndarray,
) -> None:
    """Quintic Hermite position at fraction s from (r, v, a) at both ends of a step of size h."""
    s2 = s * s
    s3 = s2 * s
    s4 = s3 * s
    s5 = s4 * s
    h0 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5
    h1 = s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5
    h2 = 0.5 * s2 - 1.5 * s3 + 1.5 * s4 - 0.5 * s5
    h3 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5
    h4 = -4.0 * s3 + 7.0 * s4 - 3.0 * s5
    h5 = 0.5 * s3 - s4 + 0.5 * s5
    hh = h * h
    for m in range(3):
        out[m] = (
            h0 * y0[m]
            + h1 * h * y0[3 + m]
            + h2 * hh * f0[3 + m]
            + h3 * y1[m]
            + h4 * h * y1[3 + m]
            + h5 * hh * f1[3 + m]
        )


@njit(cache=True, inline="always")
def _initial_step(
    t: float, y: np.ndarray, tend: float, tol: Tolerances, model: Model, w: Work
) -> float:
    """SciPy's ``select_initial_step`` (Hairer et al. Sec. II.4) for DOP853.

    SciPy passes the *error estimator's* order (7) to it, so the exponent is 1/8, not 1/9.
    """
    f = w.f
    ytmp = w.ytmp
    ftmp = w.ftmp
    atol = tol.atol
    rtol = tol.rtol
    length = tend - t
    d0 = 0.0
    d1 = 0.0
    for m in range(6):
        sc = atol[m] + abs(y[m]) * rtol
        d0 += (y[m] / sc) ** 2
        d1 += (f[m] / sc) ** 2
    d0 = np.sqrt(d0 / 6.0)
    d1 = np.sqrt(d1 / 6.0)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, length)
    for m in range(6):
        ytmp[m] = y[m] + h0 * f[m]
    rhs(t + h0, ytmp, ftmp, model.spin, model.gdata, model.perturbations, model.k_srp, w.wk)
    d2 = 0.0
    for m in range(6):
        sc = atol[m] + abs(y[m]) * rtol
        d2 += ((ftmp[m] - f[m]) / sc) ** 2
    d2 = np.sqrt(d2 / 6.0) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, length)


@njit(cache=True, inline="always")
def _accepted_step(
    t: float, y: np.ndarray, tend: float, h_abs: float, tol: Tolerances, model: Model, w: Work
) -> tuple:
    """Step control: try steps from ``h_abs`` down until one passes the error test.

    Returns ``(accepted, tn, h, h_next)``: the end time and size of the accepted step (its end
    state in w.ynew, w.fnew) and the proposed next step size; ``accepted`` is False when the
    step fell below 10 ulp of t.
    """
    min_step = 10.0 * (np.nextafter(t, np.inf) - t)
    if h_abs > tol.h_max:
        h_abs = tol.h_max
    if h_abs < min_step:
        h_abs = min_step
    accepted = False
    rejected = False
    h = 0.0
    h_next = 0.0
    tn = t
    while not accepted:
        if h_abs < min_step:
            break
        tn = t + h_abs
        if tn > tend:
            tn = tend
        h = tn - t
        h_abs = abs(h)
        err = _rk_step(t, y, h, tol, model, w)
        if err < 1.0:
            if err == 0.0:
                factor = MAX_FACTOR
            else:
                factor = min(MAX_FACTOR, SAFETY * err**ERR_EXP)
            if rejected:
                factor = min(1.0, factor)
            h_next = h_abs * factor
            accepted = True
        else:
            h_abs *= max(MIN_FACTOR, SAFETY * err**ERR_EXP)
            rejected = True
    return accepted, tn, h, h_next


# ----------------------------------------------------------------------------------------------
# Surface geometry


@njit(cache=True)
def _inside(p: np.ndarray, sg: tuple) -> bool:
    return _sf.inside(
        p[0], p[1], p[2], sg[0], sg[1], sg[2], sg[3], sg[4], sg[5], sg[6], sg[7], sg[8]
    )


@njit(cache=True)
def _radial_surface(p: np.ndarray, sg: tuple) -> tuple:
    """(facet, surface radius [m]) along the direction of the body-fixed point p."""
    return _sf.radial_surface(p[0], p[1], p[2], sg[0], sg[1], sg[2], sg[3], sg[4], sg[5])


@njit(cache=True)
def _facet_normal(verts: np.ndarray, faces: np.ndarray, f: int, n: np.ndarray) -> None:
    a = faces[f, 0]
    b = faces[f, 1]
    c = faces[f, 2]
    e1 = verts[b] - verts[a]
    e2 = verts[c] - verts[a]
    n[0] = e1[1] * e2[2] - e1[2] * e2[1]
    n[1] = e1[2] * e2[0] - e1[0] * e2[2]
    n[2] = e1[0] * e2[1] - e1[1] * e2[0]


# ----------------------------------------------------------------------------------------------
# Events: start on the surface, impact, escape


@njit(cache=True, inline="always")
def _start_on_surface(t: float, y: np.ndarray, sp: Spin, ev: Events, w: Work) -> tuple:
    """Classify a start point: ``(code, facet, armed)`` with code OK (outside the body, or on
    the surface moving out: not ``armed`` until it is outside), IMPACT (on the surface, not
    moving out: landed at once) or START_INSIDE (deeper than ``surf_tol``). Leaves the
    body-fixed start point in w.pb.
    """
    sg = ev.sg
    pb = w.pb
    nrm = w.nrm
    _to_body(t, y, sp, pb)
    if not _inside(pb, sg):
        return OK, -1, True
    fac0, rho = _radial_surface(pb, sg)
    rr = _norm3(pb)
    if fac0 < 0 or abs(rho - rr) > ev.surf_tol:
        return START_INSIDE, -1, True
    # Launched from (numerically just below) the surface: it leaves only if it moves
    # outward relative to the rotating surface; otherwise it lands at once.
    _facet_normal(sg[0], sg[1], fac0, nrm)
    if sp.frame == 0:
        th = sp.w0 * t + 0.5 * sp.wdot * t * t
        wr = sp.w0 + sp.wdot * t
        c = np.cos(th)
        s = np.sin(th)
        vbx = c * y[3] + s * y[4] + wr * pb[1]
        vby = -s * y[3] + c * y[4] - wr * pb[0]
        vbz = y[5]
    else:
        vbx = y[3]
        vby = y[4]
        vbz = y[5]
    nn = _norm3(nrm)
    if (vbx * nrm[0] + vby * nrm[1] + vbz * nrm[2]) / nn <= _LEAVE_SPEED:
        return IMPACT, fac0, True
    return OK, -1, False


@njit(cache=True, inline="always")
def _march(
    t: float, h: float, y: np.ndarray, armed: bool, path: float, sp: Spin, ev: Events, w: Work
) -> tuple:
    """Sample the step's path (quintic Hermite) from w.pa to w.pb for the first surface entry.

    Each sample is as far past the previous one as the clearance bound allows (never less than
    ``sample_len``), so the path cannot reach the surface between samples except in grazes
    shallower than ``sample_len``; ``path`` [m] bounds the path length. Returns ``(s_out, s_in,
    armed, nsamp)``: the fractions of the last outside and first inside sample (s_in < 0: none)
    and the sample count bound.
    """
    sg = ev.sg
    pm = w.pm
    yd = w.yd
    f = w.f
    ynew = w.ynew
    fnew = w.fnew
    pb = w.pb
    ds_min = ev.sample_len / path
    s_out = 0.0 if armed else -1.0
    s_in = -1.0
    sk = 0.0
    for m in range(3):
        pm[m] = w.pa[m]
    while sk < 1.0:
        gap = _sf.clearance(pm[0], pm[1], pm[2], sg[2], sg[3], sg[9], sg[8], sg[10])
        sk = min(1.0, sk + max(gap / path, ds_min))
        if sk >= 1.0:
            for m in range(3):
                pm[m] = pb[m]
        else:
            _hermite5(sk, h, y, f, ynew, fnew, yd)
            for m in range(3):
                yd[3 + m] = 0.0
            _to_body(t + sk * h, yd, sp, pm)
        if _inside(pm, sg):
            if s_out >= 0.0:
                s_in = sk
                break
        else:
            s_out = sk
            armed = True
    nsamp = max(1, int(np.ceil(1.0 / ds_min)))
    return s_out, s_in, armed, nsamp


@njit(cache=True, inline="always")
def _locate_impact(
    t: float,
    h: float,
    y: np.ndarray,
    sa: float,
    sb: float,
    nsamp: int,
    sp: Spin,
    ev: Events,
    w: Work,
) -> tuple:
    """Refine a bracket [sa, sb] of the surface entry on the dense output (prepared in w.F).

    The screening interpolant and the dense output differ by ~1e-5 m: the bracket is first made
    to hold for the dense output, then bisected to ``_BISECT_DT`` and closed with the exact
    segment/facet intersection. Returns ``(found, facet, s_ev)``.
    """
    sg = ev.sg
    pm = w.pm
    F = w.F
    yd = w.yd
    ds = 1.0 / nsamp
    while sa > 0.0:
        _dense_body(sa, t, h, y, sp, F, yd, pm)
        if not _inside(pm, sg):
            break
        sa = max(0.0, sa - ds)
    while True:
        _dense_body(sb, t, h, y, sp, F, yd, pm)
        if _inside(pm, sg):
            break
        if sb >= 1.0:
            return False, -1, 1.0
        sb = min(1.0, sb + ds)
    for _it in range(200):
        if (sb - sa) * h <= _BISECT_DT:
            break
        sm = 0.5 * (sa + sb)
        _dense_body(sm, t, h, y, sp, F, yd, pm)
        if _inside(pm, sg):
            sb = sm
        else:
            sa = sm
    pa = w.pa
    pb = w.pb
    _dense_body(sa, t, h, y, sp, F, yd, pa)
    _dense_body(sb, t, h, y, sp, F, yd, pb)
    fac, lam = _sf.segment_hit(
        pa[0], pa[1], pa[2], pb[0], pb[1], pb[2], sg[0], sg[1], sg[2], sg[3], sg[4], sg[5]
    )
    if fac < 0:
        fac, _rho = _radial_surface(pb, sg)
        lam = 1.0
    return True, fac, sa + lam * (sb - sa)


@njit(cache=True, inline="always")
def _impact_in_step(
    t: float, tn: float, h: float, y: np.ndarray, armed: bool, model: Model, ev: Events, w: Work
) -> tuple:
    """Impact detection over an accepted step (t, y) -> (tn = t + h, w.ynew).

    Returns ``(event, facet, s_ev, armed, dense)``: IMPACT or TIMEOUT, the landing facet, the
    fraction of the step at the impact, whether the particle has been outside the body, and
    whether the dense output w.F was prepared.
    """
    sp = model.spin
    pa = w.pa
    pb = w.pb
    event = TIMEOUT
    fac = -1
    s_ev = 1.0
    dense = False
    _to_body(t, y, sp, pa)
    _to_body(tn, w.ynew, sp, pb)
    ra = _norm3(pa)
    rb_ = _norm3(pb)
    chord = max(_rel_speed(t, y, sp), _rel_speed(tn, w.ynew, sp)) * h
    # 1.5: the speed may peak inside the step.
    if min(ra, rb_) - 1.5 * chord < ev.sg[8]:
        path = max(1.5 * chord, 1e-300)
        s_out, s_in, armed, nsamp = _march(t, h, y, armed, path, sp, ev, w)
        if s_in > 0.0:
            _dense_prepare(t, y, h, model, w)
            dense = True
            found, f_hit, s_hit = _locate_impact(t, h, y, s_out, s_in, nsamp, sp, ev, w)
            if found:
                event = IMPACT
                fac = f_hit
                s_ev = s_hit
    if not armed and event == TIMEOUT:
        # Started just below the surface and has not come out: once deeper than
        # surf_tol it cannot be a launch any more; it has landed.
        fac1, rho1 = _radial_surface(pb, ev.sg)
        if fac1 < 0 or rho1 - rb_ > ev.surf_tol:
            event = IMPACT
            fac = fac1
            s_ev = 1.0
    return event, fac, s_ev, armed, dense


@njit(cache=True, inline="always")
def _escape_in_step(
    t: float, tn: float, h: float, y: np.ndarray, dense: bool, model: Model, ev: Events, w: Work
) -> tuple:
    """Escape over an accepted step: beyond the escape radius with positive two-body energy.

    Returns ``(event, s_ev, dense)``; the crossing of the escape radius is bisected on the dense
    output when the step starts inside it.
    """
    sp = model.spin
    yn = w.yn
    esc = ev.esc_radius
    _to_inertial(tn, w.ynew, sp, yn)
    rr = _norm3(yn)
    if not (rr > esc and 0.5 * (yn[3] ** 2 + yn[4] ** 2 + yn[5] ** 2) - ev.mu / rr > 0.0):
        return TIMEOUT, 1.0, dense
    yd = w.yd
    F = w.F
    _to_inertial(t, y, sp, yd)
    if _norm3(yd) > esc:
        return ESCAPE, 1.0, dense
    if not dense:
        _dense_prepare(t, y, h, model, w)
        dense = True
    sa = 0.0
    sb = 1.0
    for _it in range(200):
        if (sb - sa) * h <= _BISECT_DT:
            break
        sm = 0.5 * (sa + sb)
        _dense_eval(sm, y, F, yd)
        # |r| is frame-invariant
        if yd[0] ** 2 + yd[1] ** 2 + yd[2] ** 2 > esc * esc:
            sb = sm
        else:
            sa = sm
    return ESCAPE, sb, dense


# ----------------------------------------------------------------------------------------------
# Outputs


@njit(cache=True, inline="always")
def _store_state(
    i: int, j: int, t: float, y: np.ndarray, sp: Spin, out: Outputs, yn: np.ndarray
) -> None:
    """Inertial state of y at t as output sample j of particle i (yn: scratch)."""
    _to_inertial(t, y, sp, yn)
    for m in range(6):
        out.traj[i, j, m] = yn[m]
    out.valid[i, j] = True


@njit(cache=True, inline="always")
def _outputs_in_step(
    i: int,
    t: float,
    h: float,
    t_hi: float,
    y: np.ndarray,
    jout: int,
    dense: bool,
    model: Model,
    out: Outputs,
    w: Work,
) -> tuple:
    """Dense output at the requested times in (t, t_hi]; returns ``(jout, dense)``."""
    times = out.times
    while jout < times.shape[0] and times[jout] <= t_hi:
        if not dense:
            _dense_prepare(t, y, h, model, w)
            dense = True
        _dense_eval((times[jout] - t) / h, y, w.F, w.ytmp)
        _store_state(i, jout, times[jout], w.ytmp, model.spin, out, w.yn)
        jout += 1
    return jout, dense


@njit(cache=True, inline="always")
def _sweep(
    t: float,
    y: np.ndarray,
    t_hi: float,
    y_hi: np.ndarray,
    sp: Spin,
    angle: float,
    rmax: float,
    w: Work,
) -> tuple:
    """Inertial angle swept from (t, y) to (t_hi, y_hi) added to ``angle``, and the running
    maximum radius; returns ``(angle, rmax)``."""
    a = w.ftmp
    b = w.yn
    _to_inertial(t, y, sp, a)
    _to_inertial(t_hi, y_hi, sp, b)
    cx = a[1] * b[2] - a[2] * b[1]
    cy = a[2] * b[0] - a[0] * b[2]
    cz = a[0] * b[1] - a[1] * b[0]
    dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    angle += np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), dot)
    return angle, max(rmax, _norm3(b))


@njit(cache=True, inline="always")
def _finish(
    i: int,
    event: int,
    t_ev: float,
    y_ev: np.ndarray,
    facet: int,
    rmax: float,
    angle: float,
    n: int,
    code: int,
    sp: Spin,
    out: Outputs,
    w: Work,
) -> None:
    """Write particle i's end state (y_ev at t_ev, integration frame) and summary."""
    yn = w.yn
    pb = w.pb
    _to_inertial(t_ev, y_ev, sp, yn)
    _to_body(t_ev, y_ev, sp, pb)
    out.outcome[i] = event
    out.t_end[i] = t_ev
    for m in range(6):
        out.x_end_n[i, m] = yn[m]
    for m in range(3):
        out.r_end_b[i, m] = pb[m]
    out.facet[i] = facet
    out.max_r[i] = rmax
    out.revs[i] = angle / (2.0 * np.pi)
    out.nsteps[i] = n
    out.status[i] = code


# ----------------------------------------------------------------------------------------------
# One particle, and the batch


@njit(cache=True, inline="always")
def _work() -> Work:
    return Work(
        np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6), np.empty(6),
        np.empty(6), np.zeros((16, 6)), np.empty((7, 6)), np.empty(15), np.empty(3),
        np.empty(3), np.empty(3), np.empty(3),
    )  # fmt: skip


@njit(cache=True, inline="always")
def _propagate_one(
    i: int, par: Particles, model: Model, ev: Events, tol: Tolerances, out: Outputs
) -> None:
    """Integrate particle i to its first event; writes row i of every output array."""
    spin = model.spin
    w = _work()
    y = par.x0[i].copy()
    f = w.f
    ynew = w.ynew
    fnew = w.fnew
    yd = w.yd
    F = w.F
    t = par.t0[i]
    tend = par.t_max[i]
    times = out.times
    rhs(t, y, f, spin, model.gdata, model.perturbations, model.k_srp, w.wk)
    _to_inertial(t, y, spin, w.yn)
    rmax = _norm3(w.yn)
    angle = 0.0
    jout = 0
    while jout < times.shape[0] and times[jout] < t:
        jout += 1

    event = TIMEOUT
    t_ev = tend
    fac = -1
    armed = True
    if ev.surface:
        code, fac, armed = _start_on_surface(t, y, spin, ev, w)
        if code == START_INSIDE:
            _finish(i, TIMEOUT, t, y, -1, rmax, 0.0, 0, START_INSIDE, spin, out, w)
            return
        if code == IMPACT:
            event = IMPACT
            t_ev = t
            for m in range(6):
                yd[m] = y[m]

    h_abs = 0.0
    if event == TIMEOUT and tend > t:
        h_abs = min(tol.h_max, _initial_step(t, y, tend, tol, model, w))
    n = 0
    st_code = OK
    while event == TIMEOUT and t < tend:
        if n >= tol.max_steps:
            st_code = MAX_STEPS
            break
        accepted, tn, h, h_next = _accepted_step(t, y, tend, h_abs, tol, model, w)
        if not accepted:
            st_code = STEP_TOO_SMALL
            break
        n += 1
        dense = False
        s_ev = 1.0
        if ev.surface:
            event, fac, s_ev, armed, dense = _impact_in_step(t, tn, h, y, armed, model, ev, w)
        if event == TIMEOUT:
            event, s_ev, dense = _escape_in_step(t, tn, h, y, dense, model, ev, w)

        t_hi = tn if event == TIMEOUT else t + s_ev * h
        if event != TIMEOUT:
            if s_ev >= 1.0:
                for m in range(6):
                    yd[m] = ynew[m]
            else:
                _dense_eval(s_ev, y, F, yd)
            t_ev = t_hi
        jout, dense = _outputs_in_step(i, t, h, t_hi, y, jout, dense, model, out, w)
        if event == TIMEOUT:
            angle, rmax = _sweep(t, y, tn, ynew, spin, angle, rmax, w)
            t = tn
            for m in range(6):
                y[m] = ynew[m]
                f[m] = fnew[m]
            h_abs = h_next
        else:
            angle, rmax = _sweep(t, y, t_hi, yd, spin, angle, rmax, w)

    if event == TIMEOUT:
        for m in range(6):
            yd[m] = y[m]
        t_ev = t
    # Initial-state output when the particle lands at t0 (zero relative speed on the surface).
    while jout < times.shape[0] and times[jout] <= t_ev:
        _store_state(i, jout, times[jout], yd, spin, out, w.yn)
        jout += 1
    _finish(i, event, t_ev, yd, fac, rmax, angle, n, st_code, spin, out, w)


@njit(cache=True, nogil=True)
def propagate_batch_kernel(
    idx: np.ndarray,
    par: Particles,
    spin: Spin,
    gdata: tuple,
    pert: Perturbations,
    ev: Events,
    tol: Tolerances,
    out: Outputs,
) -> None:
    """Propagate the particles ``idx`` of a batch; see the module docstring.

    Runs without the GIL, so the caller spreads chunks of ``idx`` over threads (dynamic load
    balancing: particle costs differ by orders of magnitude). A ``parallel=True`` prange version
    doubled the first-call compile time (~60 s instead of ~30 s here) for static scheduling.

    Parameters
    ----------
    idx : (K,) int64 indices of the particles to propagate.
    par, spin, ev, tol, pert : the input bundles of :mod:`ejecta.core.integrator_args`
        (particles, frame and spin, events, step control, perturbations).
    gdata : the gravity kernel's data tuple.
    out : the output bundle; row i for particle i.
    """
    for k in range(idx.shape[0]):
        i = idx[k]
        _propagate_one(i, par, Model(spin, gdata, pert, par.k_srp[i]), ev, tol, out)

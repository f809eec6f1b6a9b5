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
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ejecta.constants._body import AU
from ejecta.core import dop853_coefficients as _dc
from ejecta.core import surface as _sf
from ejecta.core.codes import ESCAPE, IMPACT, MAX_STEPS, OK, START_INSIDE, STEP_TOO_SMALL, TIMEOUT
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


@njit(cache=True)
def rhs(
    t: float,
    y: np.ndarray,
    out: np.ndarray,
    frame: int,
    w0: float,
    wdot: float,
    gdata: tuple,
    k_srp: float,
    tide: bool,
    pert: np.ndarray,
    st: np.ndarray,
    sr: np.ndarray,
    sv: np.ndarray,
    wk: np.ndarray,
) -> None:
    """Time derivative of the state y (6,) at t [s] into ``out`` (6,); ``wk`` (15,) scratch."""
    th = w0 * t + 0.5 * wdot * t * t
    c = np.cos(th)
    s = np.sin(th)
    rb = wk[0:3]
    ab = wk[3:6]
    rs = wk[6:9]
    rn = wk[9:12]
    ap = wk[12:15]
    if frame == 0:
        rb[0] = c * y[0] + s * y[1]
        rb[1] = -s * y[0] + c * y[1]
        rb[2] = y[2]
    else:
        rb[0] = y[0]
        rb[1] = y[1]
        rb[2] = y[2]
    _gravity_accel(rb, gdata, ab)
    ap[0] = 0.0
    ap[1] = 0.0
    ap[2] = 0.0
    if k_srp != 0.0 or tide:
        sun_position(t, st, sr, sv, rs)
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
        if tide:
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
    t: np.ndarray,
    y: np.ndarray,
    frame: int,
    w0: float,
    wdot: float,
    gdata: tuple,
    k_srp: float,
    tide: bool,
    pert: np.ndarray,
    st: np.ndarray,
    sr: np.ndarray,
    sv: np.ndarray,
) -> np.ndarray:
    """``rhs`` at (M,) times and (M, 6) states -> (M, 6) derivatives (for tests and checks)."""
    out = np.empty_like(y)
    wk = np.empty(15)
    for k in range(y.shape[0]):
        rhs(t[k], y[k], out[k], frame, w0, wdot, gdata, k_srp, tide, pert, st, sr, sv, wk)
    return out


@njit(cache=True)
def _to_body(t: float, y: np.ndarray, frame: int, w0: float, wdot: float, pb: np.ndarray) -> None:
    """Body-fixed position of state y (integration frame) at t into pb (3,)."""
    if frame == 0:
        th = w0 * t + 0.5 * wdot * t * t
        c = np.cos(th)
        s = np.sin(th)
        pb[0] = c * y[0] + s * y[1]
        pb[1] = -s * y[0] + c * y[1]
        pb[2] = y[2]
    else:
        pb[0] = y[0]
        pb[1] = y[1]
        pb[2] = y[2]


@njit(cache=True)
def _to_inertial(
    t: float, y: np.ndarray, frame: int, w0: float, wdot: float, yn: np.ndarray
) -> None:
    """Inertial state (6,) of state y (integration frame) at t into yn."""
    if frame == 0:
        for k in range(6):
            yn[k] = y[k]
        return
    th = w0 * t + 0.5 * wdot * t * t
    w = w0 + wdot * t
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


@njit(cache=True)
def _rel_speed(t: float, y: np.ndarray, frame: int, w0: float, wdot: float) -> float:
    """Speed relative to the rotating body [m/s] (rotation-invariant, so any axes)."""
    if frame == 1:
        return np.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    w = w0 + wdot * t
    vx = y[3] + w * y[1]
    vy = y[4] - w * y[0]
    return np.sqrt(vx * vx + vy * vy + y[5] * y[5])


@njit(cache=True)
def _rk_step(
    t: float,
    y: np.ndarray,
    f: np.ndarray,
    h: float,
    K: np.ndarray,
    ynew: np.ndarray,
    fnew: np.ndarray,
    ytmp: np.ndarray,
    rtol: float,
    atol: np.ndarray,
    frame: int,
    w0: float,
    wdot: float,
    gdata: tuple,
    k_srp: float,
    tide: bool,
    pert: np.ndarray,
    st: np.ndarray,
    sr: np.ndarray,
    sv: np.ndarray,
    wk: np.ndarray,
) -> float:
    """One DOP853 step of size h; fills K[0:13], ynew, fnew; returns SciPy's error norm."""
    for m in range(6):
        K[0, m] = f[m]
    for s in range(1, 12):
        for m in range(6):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, m]
            ytmp[m] = y[m] + h * acc
        rhs(t + _C[s] * h, ytmp, K[s], frame, w0, wdot, gdata, k_srp, tide, pert, st, sr, sv, wk)
    for m in range(6):
        acc = 0.0
        for j in range(12):
            acc += _B[j] * K[j, m]
        ynew[m] = y[m] + h * acc
    rhs(t + h, ynew, fnew, frame, w0, wdot, gdata, k_srp, tide, pert, st, sr, sv, wk)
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
def _dense_prepare(
    t: float,
    y: np.ndarray,
    ynew: np.ndarray,
    fnew: np.ndarray,
    h: float,
    K: np.ndarray,
    F: np.ndarray,
    ytmp: np.ndarray,
    frame: int,
    w0: float,
    wdot: float,
    gdata: tuple,
    k_srp: float,
    tide: bool,
    pert: np.ndarray,
    st: np.ndarray,
    sr: np.ndarray,
    sv: np.ndarray,
    wk: np.ndarray,
) -> None:
    """Three extra stages and the 7 coefficient rows F (7, 6) of the DOP853 interpolant."""
    for s in range(13, 16):
        for m in range(6):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, m]
            ytmp[m] = y[m] + h * acc
        rhs(t + _C[s] * h, ytmp, K[s], frame, w0, wdot, gdata, k_srp, tide, pert, st, sr, sv, wk)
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


@njit(cache=True)
def _inside(p: np.ndarray, sg: tuple) -> bool:
    return _sf.inside(
        p[0], p[1], p[2], sg[0], sg[1], sg[2], sg[3], sg[4], sg[5], sg[6], sg[7], sg[8]
    )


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


@njit(cache=True)
def _initial_step(
    t: float,
    y: np.ndarray,
    f: np.ndarray,
    tend: float,
    rtol: float,
    atol: np.ndarray,
    ytmp: np.ndarray,
    ftmp: np.ndarray,
    frame: int,
    w0: float,
    wdot: float,
    gdata: tuple,
    k_srp: float,
    tide: bool,
    pert: np.ndarray,
    st: np.ndarray,
    sr: np.ndarray,
    sv: np.ndarray,
    wk: np.ndarray,
) -> float:
    """SciPy's ``select_initial_step`` (Hairer et al. Sec. II.4) for order 8."""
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
    rhs(t + h0, ytmp, ftmp, frame, w0, wdot, gdata, k_srp, tide, pert, st, sr, sv, wk)
    d2 = 0.0
    for m in range(6):
        sc = atol[m] + abs(y[m]) * rtol
        d2 += ((ftmp[m] - f[m]) / sc) ** 2
    d2 = np.sqrt(d2 / 6.0) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 9.0)
    return min(100.0 * h0, h1, length)


@njit(cache=True)
def _propagate_one(
    i: int,
    x0: np.ndarray,
    t0: np.ndarray,
    tmax: np.ndarray,
    frame: int,
    w0: float,
    wdot: float,
    gdata: tuple,
    mu: float,
    k_srp: np.ndarray,
    tide: bool,
    pert: np.ndarray,
    st: np.ndarray,
    sr: np.ndarray,
    sv: np.ndarray,
    surf_on: bool,
    sg: tuple,
    surf_tol: float,
    sample_len: float,
    esc_radius: float,
    rtol: float,
    atol: np.ndarray,
    h_max: float,
    max_steps: int,
    out_times: np.ndarray,
    outcome: np.ndarray,
    t_end: np.ndarray,
    x_end_n: np.ndarray,
    r_end_b: np.ndarray,
    facet: np.ndarray,
    max_r: np.ndarray,
    revs: np.ndarray,
    traj: np.ndarray,
    valid: np.ndarray,
    nsteps: np.ndarray,
    status: np.ndarray,
) -> None:
    """Integrate particle i to its first event; writes row i of every output array."""
    y = x0[i].copy()
    f = np.empty(6)
    ynew = np.empty(6)
    fnew = np.empty(6)
    ytmp = np.empty(6)
    ftmp = np.empty(6)
    yd = np.empty(6)
    yn = np.empty(6)
    K = np.zeros((16, 6))
    F = np.empty((7, 6))
    wk = np.empty(15)
    pa = np.empty(3)
    pb = np.empty(3)
    pm = np.empty(3)
    nrm = np.empty(3)
    verts = sg[0]
    faces = sg[1]
    nlat = sg[2]
    nlon = sg[3]
    ks = k_srp[i]
    t = t0[i]
    tend = tmax[i]
    nout = out_times.shape[0]
    two_pi = 2.0 * np.pi

    rhs(t, y, f, frame, w0, wdot, gdata, ks, tide, pert, st, sr, sv, wk)
    _to_inertial(t, y, frame, w0, wdot, yn)
    rmax = np.sqrt(yn[0] ** 2 + yn[1] ** 2 + yn[2] ** 2)
    angle = 0.0
    jout = 0
    while jout < nout and out_times[jout] < t:
        jout += 1

    event = TIMEOUT
    t_ev = tend
    fac = -1
    armed = True
    if surf_on:
        _to_body(t, y, frame, w0, wdot, pb)
        if _inside(pb, sg):
            fac0, rho = _sf.radial_surface(
                pb[0], pb[1], pb[2], verts, faces, nlat, nlon, sg[4], sg[5]
            )
            rr = np.sqrt(pb[0] ** 2 + pb[1] ** 2 + pb[2] ** 2)
            if fac0 < 0 or abs(rho - rr) > surf_tol:
                status[i] = START_INSIDE
                outcome[i] = TIMEOUT
                t_end[i] = t
                for m in range(6):
                    x_end_n[i, m] = yn[m]
                for m in range(3):
                    r_end_b[i, m] = pb[m]
                facet[i] = -1
                max_r[i] = rmax
                revs[i] = 0.0
                nsteps[i] = 0
                return
            # Launched from (numerically just below) the surface: it leaves only if it moves
            # outward relative to the rotating surface; otherwise it lands at once.
            _facet_normal(verts, faces, fac0, nrm)
            if frame == 0:
                th = w0 * t + 0.5 * wdot * t * t
                w = w0 + wdot * t
                c = np.cos(th)
                s = np.sin(th)
                vbx = c * y[3] + s * y[4] + w * pb[1]
                vby = -s * y[3] + c * y[4] - w * pb[0]
                vbz = y[5]
            else:
                vbx = y[3]
                vby = y[4]
                vbz = y[5]
            nn = np.sqrt(nrm[0] ** 2 + nrm[1] ** 2 + nrm[2] ** 2)
            if (vbx * nrm[0] + vby * nrm[1] + vbz * nrm[2]) / nn <= _LEAVE_SPEED:
                event = IMPACT
                t_ev = t
                fac = fac0
                for m in range(6):
                    yd[m] = y[m]
            else:
                armed = False

    h_abs = 0.0
    if event == TIMEOUT and tend > t:
        h_abs = min(
            h_max,
            _initial_step(
                t,
                y,
                f,
                tend,
                rtol,
                atol,
                ytmp,
                ftmp,
                frame,
                w0,
                wdot,
                gdata,
                ks,
                tide,
                pert,
                st,
                sr,
                sv,
                wk,
            ),
        )
    n = 0
    st_code = OK
    while event == TIMEOUT and t < tend:
        if n >= max_steps:
            st_code = MAX_STEPS
            break
        min_step = 10.0 * (np.nextafter(t, np.inf) - t)
        if h_abs > h_max:
            h_abs = h_max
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
            err = _rk_step(
                t,
                y,
                f,
                h,
                K,
                ynew,
                fnew,
                ytmp,
                rtol,
                atol,
                frame,
                w0,
                wdot,
                gdata,
                ks,
                tide,
                pert,
                st,
                sr,
                sv,
                wk,
            )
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
        if not accepted:
            st_code = STEP_TOO_SMALL
            break
        n += 1
        dense = False
        s_ev = 1.0

        # ---- impact on the surface
        if surf_on:
            _to_body(t, y, frame, w0, wdot, pa)
            _to_body(tn, ynew, frame, w0, wdot, pb)
            ra = np.sqrt(pa[0] ** 2 + pa[1] ** 2 + pa[2] ** 2)
            rb_ = np.sqrt(pb[0] ** 2 + pb[1] ** 2 + pb[2] ** 2)
            chord = (
                max(_rel_speed(t, y, frame, w0, wdot), _rel_speed(tn, ynew, frame, w0, wdot)) * h
            )
            # 1.5: the speed may peak inside the step.
            if min(ra, rb_) - 1.5 * chord < sg[8]:
                # March along the step: each sample is as far past the previous one as the
                # clearance bound allows (never less than sample_len), so the path cannot reach
                # the surface between samples except in grazes shallower than sample_len.
                path = max(1.5 * chord, 1e-300)
                ds_min = sample_len / path
                s_out = 0.0 if armed else -1.0
                s_in = -1.0
                sk = 0.0
                for m in range(3):
                    pm[m] = pa[m]
                while sk < 1.0:
                    gap = _sf.clearance(pm[0], pm[1], pm[2], nlat, nlon, sg[9], sg[8], sg[10])
                    sk = min(1.0, sk + max(gap / path, ds_min))
                    if sk >= 1.0:
                        for m in range(3):
                            pm[m] = pb[m]
                    else:
                        _hermite5(sk, h, y, f, ynew, fnew, yd)
                        for m in range(3):
                            yd[3 + m] = 0.0
                        _to_body(t + sk * h, yd, frame, w0, wdot, pm)
                    if _inside(pm, sg):
                        if s_out >= 0.0:
                            s_in = sk
                            break
                    else:
                        s_out = sk
                        armed = True
                nsamp = max(1, int(np.ceil(1.0 / ds_min)))
                if s_in > 0.0:
                    _dense_prepare(
                        t,
                        y,
                        ynew,
                        fnew,
                        h,
                        K,
                        F,
                        ytmp,
                        frame,
                        w0,
                        wdot,
                        gdata,
                        ks,
                        tide,
                        pert,
                        st,
                        sr,
                        sv,
                        wk,
                    )
                    dense = True
                    sa = s_out
                    sb = s_in
                    ds = 1.0 / nsamp
                    # The screening interpolant and the dense output differ by ~1e-5 m; make sure
                    # the bracket holds for the dense output before bisecting on it.
                    while sa > 0.0:
                        _dense_eval(sa, y, F, yd)
                        _to_body(t + sa * h, yd, frame, w0, wdot, pm)
                        if not _inside(pm, sg):
                            break
                        sa = max(0.0, sa - ds)
                    found = True
                    while True:
                        _dense_eval(sb, y, F, yd)
                        _to_body(t + sb * h, yd, frame, w0, wdot, pm)
                        if _inside(pm, sg):
                            break
                        if sb >= 1.0:
                            found = False
                            break
                        sb = min(1.0, sb + ds)
                    if found:
                        for _it in range(200):
                            if (sb - sa) * h <= _BISECT_DT:
                                break
                            sm = 0.5 * (sa + sb)
                            _dense_eval(sm, y, F, yd)
                            _to_body(t + sm * h, yd, frame, w0, wdot, pm)
                            if _inside(pm, sg):
                                sb = sm
                            else:
                                sa = sm
                        _dense_eval(sa, y, F, yd)
                        _to_body(t + sa * h, yd, frame, w0, wdot, pa)
                        _dense_eval(sb, y, F, yd)
                        _to_body(t + sb * h, yd, frame, w0, wdot, pb)
                        fac, lam = _sf.segment_hit(
                            pa[0],
                            pa[1],
                            pa[2],
                            pb[0],
                            pb[1],
                            pb[2],
                            verts,
                            faces,
                            nlat,
                            nlon,
                            sg[4],
                            sg[5],
                        )
                        if fac < 0:
                            fac, _rho = _sf.radial_surface(
                                pb[0], pb[1], pb[2], verts, faces, nlat, nlon, sg[4], sg[5]
                            )
                            lam = 1.0
                        s_ev = sa + lam * (sb - sa)
                        event = IMPACT

            if not armed and event == TIMEOUT:
                # Started just below the surface and has not come out: once deeper than
                # surf_tol it cannot be a launch any more; it has landed.
                fac1, rho1 = _sf.radial_surface(
                    pb[0], pb[1], pb[2], verts, faces, nlat, nlon, sg[4], sg[5]
                )
                if fac1 < 0 or rho1 - rb_ > surf_tol:
                    event = IMPACT
                    fac = fac1
                    s_ev = 1.0

        # ---- escape: beyond the escape radius with positive two-body energy
        if event == TIMEOUT:
            _to_inertial(tn, ynew, frame, w0, wdot, yn)
            rr = np.sqrt(yn[0] ** 2 + yn[1] ** 2 + yn[2] ** 2)
            if rr > esc_radius and 0.5 * (yn[3] ** 2 + yn[4] ** 2 + yn[5] ** 2) - mu / rr > 0.0:
                event = ESCAPE
                _to_inertial(t, y, frame, w0, wdot, yd)
                r_old = np.sqrt(yd[0] ** 2 + yd[1] ** 2 + yd[2] ** 2)
                if r_old <= esc_radius:
                    if not dense:
                        _dense_prepare(
                            t,
                            y,
                            ynew,
                            fnew,
                            h,
                            K,
                            F,
                            ytmp,
                            frame,
                            w0,
                            wdot,
                            gdata,
                            ks,
                            tide,
                            pert,
                            st,
                            sr,
                            sv,
                            wk,
                        )
                        dense = True
                    sa = 0.0
                    sb = 1.0
                    for _it in range(200):
                        if (sb - sa) * h <= _BISECT_DT:
                            break
                        sm = 0.5 * (sa + sb)
                        _dense_eval(sm, y, F, yd)
                        # |r| is frame-invariant
                        if yd[0] ** 2 + yd[1] ** 2 + yd[2] ** 2 > esc_radius * esc_radius:
                            sb = sm
                        else:
                            sa = sm
                    s_ev = sb

        t_hi = tn if event == TIMEOUT else t + s_ev * h
        if event != TIMEOUT:
            if s_ev >= 1.0:
                for m in range(6):
                    yd[m] = ynew[m]
            else:
                _dense_eval(s_ev, y, F, yd)
            t_ev = t_hi

        # ---- requested output times inside this step (up to the event)
        while jout < nout and out_times[jout] <= t_hi:
            if not dense:
                _dense_prepare(
                    t,
                    y,
                    ynew,
                    fnew,
                    h,
                    K,
                    F,
                    ytmp,
                    frame,
                    w0,
                    wdot,
                    gdata,
                    ks,
                    tide,
                    pert,
                    st,
                    sr,
                    sv,
                    wk,
                )
                dense = True
            so = (out_times[jout] - t) / h
            _dense_eval(so, y, F, ytmp)
            _to_inertial(out_times[jout], ytmp, frame, w0, wdot, yn)
            for m in range(6):
                traj[i, jout, m] = yn[m]
            valid[i, jout] = True
            jout += 1

        # ---- max radius and inertial angle swept over the step
        _to_inertial(t, y, frame, w0, wdot, ftmp)
        if event == TIMEOUT:
            _to_inertial(tn, ynew, frame, w0, wdot, yn)
        else:
            _to_inertial(t_hi, yd, frame, w0, wdot, yn)
        cx = ftmp[1] * yn[2] - ftmp[2] * yn[1]
        cy = ftmp[2] * yn[0] - ftmp[0] * yn[2]
        cz = ftmp[0] * yn[1] - ftmp[1] * yn[0]
        dot = ftmp[0] * yn[0] + ftmp[1] * yn[1] + ftmp[2] * yn[2]
        angle += np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), dot)
        rmax = max(rmax, np.sqrt(yn[0] ** 2 + yn[1] ** 2 + yn[2] ** 2))

        if event != TIMEOUT:
            break
        t = tn
        for m in range(6):
            y[m] = ynew[m]
            f[m] = fnew[m]
        h_abs = h_next

    if event == TIMEOUT:
        for m in range(6):
            yd[m] = y[m]
        t_ev = t
    # Initial-state output when the particle lands at t0 (zero relative speed on the surface).
    while jout < nout and out_times[jout] <= t_ev:
        _to_inertial(out_times[jout], yd, frame, w0, wdot, yn)
        for m in range(6):
            traj[i, jout, m] = yn[m]
        valid[i, jout] = True
        jout += 1
    _to_inertial(t_ev, yd, frame, w0, wdot, yn)
    _to_body(t_ev, yd, frame, w0, wdot, pb)
    outcome[i] = event
    t_end[i] = t_ev
    for m in range(6):
        x_end_n[i, m] = yn[m]
    for m in range(3):
        r_end_b[i, m] = pb[m]
    facet[i] = fac
    max_r[i] = rmax
    revs[i] = angle / two_pi
    nsteps[i] = n
    status[i] = st_code


@njit(cache=True, nogil=True)
def propagate_batch_kernel(
    idx: np.ndarray,
    x0: np.ndarray,
    t0: np.ndarray,
    tmax: np.ndarray,
    frame: int,
    w0: float,
    wdot: float,
    gdata: tuple,
    mu: float,
    k_srp: np.ndarray,
    tide: bool,
    pert: np.ndarray,
    st: np.ndarray,
    sr: np.ndarray,
    sv: np.ndarray,
    surf_on: bool,
    sg: tuple,
    surf_tol: float,
    sample_len: float,
    esc_radius: float,
    rtol: float,
    atol: np.ndarray,
    h_max: float,
    max_steps: int,
    out_times: np.ndarray,
    outcome: np.ndarray,
    t_end: np.ndarray,
    x_end_n: np.ndarray,
    r_end_b: np.ndarray,
    facet: np.ndarray,
    max_r: np.ndarray,
    revs: np.ndarray,
    traj: np.ndarray,
    valid: np.ndarray,
    nsteps: np.ndarray,
    status: np.ndarray,
) -> None:
    """Propagate the particles ``idx`` of a batch; see the module docstring.

    Runs without the GIL, so the caller spreads chunks of ``idx`` over threads (dynamic load
    balancing: particle costs differ by orders of magnitude). A ``parallel=True`` prange version
    doubled the first-call compile time (~60 s instead of ~30 s here) for static scheduling.

    Parameters
    ----------
    idx : (K,) int64 indices of the particles to propagate.
    x0 : (N, 6) initial states in the integration frame [m, m/s]; t0, tmax : (N,) [s].
    frame : 0 inertial N, 1 body-fixed B.  w0 [rad/s], wdot [rad/s^2]: spin.
    gdata : gravity kernel data; mu [m^3/s^2] for the escape energy.
    k_srp : (N,) SRP acceleration at 1 au [m/s^2] (0: off); tide : bool.
    pert : perturbation constants (``perturbations.pert_vector``: Sun's GM, thermal, shadow).
    st, sr, sv : Sun table in N (see ``perturbations.sun_position``).
    surf_on : impact detection on; sg : (verts, faces, nlat, nlon, cell_start, cell_facets,
        cell_rmin, cell_rmax, r_bound, rmax_nb, sin_alpha); surf_tol [m]: start depth accepted
        as "on the surface";
        sample_len [m]: spacing of the surface samples along the path.
    esc_radius [m]; rtol; atol (6,); h_max [s]; max_steps; out_times (T,) [s].
    The remaining arguments are outputs, row i for particle i.
    """
    for k in range(idx.shape[0]):
        i = idx[k]
        _propagate_one(
            i,
            x0,
            t0,
            tmax,
            frame,
            w0,
            wdot,
            gdata,
            mu,
            k_srp,
            tide,
            pert,
            st,
            sr,
            sv,
            surf_on,
            sg,
            surf_tol,
            sample_len,
            esc_radius,
            rtol,
            atol,
            h_max,
            max_steps,
            out_times,
            outcome,
            t_end,
            x_end_n,
            r_end_b,
            facet,
            max_r,
            revs,
            traj,
            valid,
            nsteps,
            status,
        )

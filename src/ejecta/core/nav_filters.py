"""The navigation filters in jitted code: one kernel per filter model, sharing the time update
(STM and covariance), the measurement update and the health checks, plus the batch
least-squares normal equations.

Kernels (:data:`ejecta.nav.filters` maps each registered filter onto one):

* :func:`run_ekf18`: the paper's 18 states, velocity-Verlet propagation with its exact Jacobian,
  Q = q I per step (paper eqs. 6-10, section 2.1);
* :func:`run_ekf12`: 12 states, RK4 + variational STM (point mass or a body-fixed field),
  white-acceleration (SNC) noise, optionally iterated updates (Bell & Cathey 1993);
* :func:`run_cg18`, :func:`run_cg12`: constant-gain variants using a precomputed gain schedule
  instead of the optimal gain; P is still propagated (Joseph form, valid for any gain).

State layouts: ``ekf18`` ``[r_s, v_s, a_s, r_p, v_p, a_p]`` (18), ``ekf12`` ``[r_s, v_s, r_p,
v_p]`` (12), spacecraft s and particle p, inertial, Bennu-centred [m, m/s, m/s^2]. Measurement
forms: :mod:`ejecta.core.nav_geometry`. Arguments: the bundles of :mod:`ejecta.core.nav_args`.

The field-model filters call the module global ``_gravity_accel``; ``ejecta.nav.kernels_for``
writes a copy of this module with the marked line pointing at another gravity kernel, so that
numba's on-disk cache works for every kernel (a dispatcher passed as an argument would be
recompiled in every process). Keep that line exactly as it is.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ejecta.core.linalg import chol_solve, chol_solve_rows, cholesky_inplace
from ejecta.core.nav_args import (
    M_MAX,
    STATUS_LOST_GATE,
    STATUS_LOST_NAN,
    STATUS_LOST_PD,
    STATUS_OK,
    FilterArgs,
    FilterField,
    FilterOutput,
    FilterWork,
    MeasurementModel,
    Prediction,
    Track,
    UpdateRules,
)
from ejecta.core.nav_dynamics import (
    axpy_stage,
    matmul_into,
    pm_accel_grad,
    rk4_combine,
    stm_rows,
    verlet_jac,
)
from ejecta.core.nav_geometry import measure, measurement_vector, tangent_axes
from ejecta.core.point_mass import accel_into as _gravity_accel  # NAV-GRAVITY-KERNEL-LINE

#: outcomes of one measurement update
UPDATE_ACCEPTED = 0
UPDATE_REJECTED = 1
UPDATE_NOT_PD = 2

# ----------------------------------------------------------------------------------------------
# dynamics in the filter's gravity model


@njit(cache=True)
def field_accel_grad(
    kdata: tuple,
    t: float,
    spin: np.ndarray,
    r: np.ndarray,
    a: np.ndarray,
    G: np.ndarray,
    work: np.ndarray,
) -> None:
    """Inertial acceleration and gradient of a body-fixed gravity kernel on a spinning body.

    a_N = C g_B(C^T r_N), G_N = C G_B C^T with C = Rz(theta), theta = w t + wdot t^2 / 2
    (``spin = [w, wdot]``). G_B by central differences of the kernel with 1 cm steps (the
    kernels of :mod:`ejecta.gravity` give accelerations only); ``work`` is scratch (>= 12,).
    """
    th = spin[0] * t + 0.5 * spin[1] * t * t
    c = np.cos(th)
    s = np.sin(th)
    rb = work[0:3]
    gp = work[3:6]
    gm = work[6:9]
    ab = work[9:12]
    rb[0] = c * r[0] + s * r[1]
    rb[1] = -s * r[0] + c * r[1]
    rb[2] = r[2]
    _gravity_accel(rb, kdata, ab)
    a[0] = c * ab[0] - s * ab[1]
    a[1] = s * ab[0] + c * ab[1]
    a[2] = ab[2]
    d = 0.01
    GB = np.empty((3, 3))
    for j in range(3):
        rb[j] += d
        _gravity_accel(rb, kdata, gp)
        rb[j] -= 2.0 * d
        _gravity_accel(rb, kdata, gm)
        rb[j] += d
        for i in range(3):
            GB[i, j] = (gp[i] - gm[i]) / (2.0 * d)
    for i in range(3):
        for j in range(i + 1, 3):
            v = 0.5 * (GB[i, j] + GB[j, i])  # a gradient field has a symmetric Jacobian
            GB[i, j] = v
            GB[j, i] = v
    # G_N = C G_B C^T
    C = np.empty((3, 3))
    C[0, 0] = c
    C[0, 1] = -s
    C[0, 2] = 0.0
    C[1, 0] = s
    C[1, 1] = c
    C[1, 2] = 0.0
    C[2, 0] = 0.0
    C[2, 1] = 0.0
    C[2, 2] = 1.0
    for i in range(3):
        for j in range(3):
            acc = 0.0
            for p in range(3):
                for q in range(3):
                    acc += C[i, p] * GB[p, q] * C[j, q]
            G[i, j] = acc


@njit(cache=True, inline="always")
def accel_grad(
    t: float,
    r: np.ndarray,
    fld: FilterField,
    a: np.ndarray,
    G: np.ndarray,
    work: np.ndarray,
) -> None:
    """Inertial acceleration a (3,) and gradient G (3, 3) at r[0:3] [m], time t [s], in the
    filter's gravity model (point mass ``fld.mu`` or the bound field kernel, field_accel_grad)."""
    if fld.use_field:
        field_accel_grad(fld.kdata, t, fld.spin, r, a, G, work)
    else:
        pm_accel_grad(r, fld.mu, a, G)


@njit(cache=True, inline="always")
def _stm_deriv(
    t: float,
    y: np.ndarray,
    F: np.ndarray,
    fld: FilterField,
    dy: np.ndarray,
    dF: np.ndarray,
    s: int,
    a: np.ndarray,
    G: np.ndarray,
    work: np.ndarray,
) -> None:
    accel_grad(t, y, fld, a, G, work)  # reads y[0:3]
    stm_rows(y, a, G, F, dy, dF, s)


@njit(cache=True)
def rk4_stm_steps(
    y: np.ndarray, t0: float, dt: float, n_sub: int, fld: FilterField, Phi: np.ndarray
) -> None:
    """Propagate y = [r, v] (6,) from t0 by dt with n_sub RK4 steps, and its 6x6 STM (into Phi).

    The STM comes from the variational equations integrated alongside the state with the same
    steps (so Phi is the exact Jacobian of the discrete propagation map to RK4 accuracy); the
    derivative is the filter's gravity model ``fld`` (point mass or field), the only difference
    between the two.
    """
    h = dt / n_sub
    F = np.eye(6)
    k = np.empty((4, 6))
    Kd = np.empty((4, 6, 6))
    yt = np.empty(6)
    Ft = np.empty((6, 6))
    a = np.empty(3)
    G = np.empty((3, 3))
    work = np.empty(12)
    t = t0
    for _ in range(n_sub):
        _stm_deriv(t, y, F, fld, k, Kd, 0, a, G, work)
        axpy_stage(y, F, 0.5 * h, k, Kd, 0, yt, Ft)
        _stm_deriv(t + 0.5 * h, yt, Ft, fld, k, Kd, 1, a, G, work)
        axpy_stage(y, F, 0.5 * h, k, Kd, 1, yt, Ft)
        _stm_deriv(t + 0.5 * h, yt, Ft, fld, k, Kd, 2, a, G, work)
        axpy_stage(y, F, h, k, Kd, 2, yt, Ft)
        _stm_deriv(t + h, yt, Ft, fld, k, Kd, 3, a, G, work)
        rk4_combine(y, F, h, k, Kd)
        t += h
    Phi[:, :] = F


@njit(cache=True)
def rk4_stm(y: np.ndarray, dt: float, n_sub: int, mu: float, Phi: np.ndarray) -> None:
    """:func:`rk4_stm_steps` in the point mass ``mu`` [m^3/s^2]."""
    rk4_stm_steps(y, 0.0, dt, n_sub, FilterField(mu, False, (mu,), np.zeros(2)), Phi)


@njit(cache=True)
def rk4_stm_field(
    kdata: tuple,
    t0: float,
    spin: np.ndarray,
    y: np.ndarray,
    dt: float,
    n_sub: int,
    Phi: np.ndarray,
) -> None:
    """:func:`rk4_stm_steps` in the bound body-fixed field on a body spinning at ``spin``."""
    rk4_stm_steps(y, t0, dt, n_sub, FilterField(0.0, True, kdata, spin), Phi)


# ----------------------------------------------------------------------------------------------
# time update


@njit(cache=True)
def propagate_covariance(P: np.ndarray, Phi: np.ndarray, nb: int, tmp: np.ndarray) -> None:
    """P <- Phi P Phi^T for a Phi of two diagonal blocks of size nb (tmp: (n, n) scratch)."""
    n = P.shape[0]
    for i in range(n):
        bi = (i // nb) * nb
        for j in range(n):
            s = 0.0
            for k in range(bi, bi + nb):
                s += Phi[i, k] * P[k, j]
            tmp[i, j] = s
    for i in range(n):
        for j in range(i, n):
            bj = (j // nb) * nb
            s = 0.0
            for k in range(bj, bj + nb):
                s += tmp[i, k] * Phi[j, k]
            P[i, j] = s
            P[j, i] = s


@njit(cache=True)
def _fade(P: np.ndarray, qpar: np.ndarray, dt: float) -> None:
    # fading memory (Sorenson & Sacks 1971): P <- alpha P, with alpha = qpar[2] ** dt, covers
    # linearisation errors that scale with the current uncertainty
    if qpar.shape[0] > 2 and qpar[2] != 1.0:
        fade = qpar[2] ** dt
        n = P.shape[0]
        for i in range(n):
            for j in range(n):
                P[i, j] *= fade


@njit(cache=True)
def predict_verlet(
    x: np.ndarray,
    P: np.ndarray,
    dt: float,
    fld: FilterField,
    pr: Prediction,
    Phi: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """The paper's 18-state time update: Verlet steps, Phi their Jacobian, Q = qpar[0] I.

    ``Phi``, ``tmp`` (18, 18): scratch (``FilterWork.Phi``, ``.tmp``).
    """
    for b in range(2):
        o = b * 9
        verlet_jac(x[o : o + 9], dt, pr.n_sub, fld.mu, Phi[o : o + 9, o : o + 9])
    propagate_covariance(P, Phi, 9, tmp)
    qpar = pr.qpar
    _fade(P, qpar, dt)
    # the paper's Q = q I (q = 1e-30 by default)
    for i in range(P.shape[0]):
        P[i, i] += qpar[0]


@njit(cache=True)
def predict_rk4(
    x: np.ndarray,
    P: np.ndarray,
    t0: float,
    dt: float,
    fld: FilterField,
    pr: Prediction,
    Phi: np.ndarray,
    tmp: np.ndarray,
) -> None:
    """12-state time update: RK4 + variational STM per body, white-acceleration (SNC) noise
    Q = q [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]] per body, q = qpar[b] [m^2/s^3].

    ``Phi``, ``tmp`` (12, 12): scratch (``FilterWork.Phi``, ``.tmp``).
    """
    for b in range(2):
        o = b * 6
        rk4_stm_steps(x[o : o + 6], t0, dt, pr.n_sub, fld, Phi[o : o + 6, o : o + 6])
    propagate_covariance(P, Phi, 6, tmp)
    qpar = pr.qpar
    _fade(P, qpar, dt)
    for b in range(2):
        q = qpar[b]
        o = 6 * b
        for i in range(3):
            P[o + i, o + i] += q * dt * dt * dt / 3.0
            P[o + i, o + 3 + i] += q * dt * dt / 2.0
            P[o + 3 + i, o + i] += q * dt * dt / 2.0
            P[o + 3 + i, o + 3 + i] += q * dt


# ----------------------------------------------------------------------------------------------
# measurement update


@njit(cache=True, inline="always")
def _p_ht(P: np.ndarray, H: np.ndarray, m: int, i_p: int, out: np.ndarray) -> None:
    """out (n, m) = P H^T, using that only the position columns 0-2 and i_p.. of H are nonzero."""
    for i in range(P.shape[0]):
        for r_ in range(m):
            s = 0.0
            for j in range(3):
                s += P[i, j] * H[r_, j] + P[i, i_p + j] * H[r_, i_p + j]
            out[i, r_] = s


@njit(cache=True, inline="always")
def _innovation_cov(
    H: np.ndarray, R: np.ndarray, PHt: np.ndarray, m: int, i_p: int, S: np.ndarray
) -> None:
    """S = H P H^T + R (symmetrised) from PHt = P H^T."""
    for r_ in range(m):
        for c in range(m):
            s = R[r_, c]
            for j in range(3):
                s += H[r_, j] * PHt[j, c] + H[r_, i_p + j] * PHt[i_p + j, c]
            S[r_, c] = s
    for r_ in range(m):
        for c in range(r_ + 1, m):
            v = 0.5 * (S[r_, c] + S[c, r_])
            S[r_, c] = v
            S[c, r_] = v


@njit(cache=True, inline="always")
def _prepare_update(
    k: int, x: np.ndarray, trk: Track, mm: MeasurementModel, i_p: int, ws: FilterWork
) -> bool:
    """Fix the tangent axes at the prediction, keep it as xbar, and check the frame's direction.

    A unit vector cannot tell u from -u in its tangent components: frames more than 60 deg off
    the prediction are rejected before the NIS gate (a reflection, another object). Returns
    False for such a frame.
    """
    if mm.form == 1:
        tangent_axes(x, 0, i_p, mm.use_bennu, ws.E, ws.Tf, ws.uu)
    ws.xbar[:] = x
    z_p = trk.z_p
    cz = 0.0
    dn = 0.0
    for i in range(3):
        d_i = x[i_p + i] - x[i]
        cz += d_i * z_p[k, i]
        dn += d_i * d_i
    return not (cz < 0.5 * np.sqrt(dn))


@njit(cache=True, inline="always")
def _linearise(
    k: int,
    x: np.ndarray,
    P: np.ndarray,
    trk: Track,
    mm: MeasurementModel,
    i_p: int,
    ws: FilterWork,
) -> tuple:
    """Measurement model at the iterate x: h, H, R, the innovation nu relinearised about it
    (IEKF, Bell & Cathey 1993), PHt = Pbar H^T and the Cholesky factor of S (in ws.S).

    Returns ``(m, positive_definite)``.
    """
    h = ws.h
    H = ws.H
    nu = ws.nu
    xbar = ws.xbar
    zvec = ws.zvec
    m = measure(x, 0, i_p, mm.form, mm.use_bennu, mm.eps_p, mm.eps_b, ws.E, h, H, ws.R)
    measurement_vector(k, trk.z_p, trk.z_b, mm.form, mm.use_bennu, ws.E, zvec)
    n = x.shape[0]
    for r_ in range(m):
        s = zvec[r_] - h[r_]
        for j in range(n):
            s -= H[r_, j] * (xbar[j] - x[j])
        nu[r_] = s
    _p_ht(P, H, m, i_p, ws.PHt)
    _innovation_cov(H, ws.R, ws.PHt, m, i_p, ws.S)
    return m, cholesky_inplace(ws.S, m)


@njit(cache=True, inline="always")
def _gate(k: int, m: int, up: UpdateRules, ws: FilterWork, out: FilterOutput) -> bool:
    """Record the NIS of epoch k (S factored in ws.S) and return whether it passes the gate."""
    nu = ws.nu
    w = ws.w
    chol_solve(ws.S, m, nu, w)
    d2 = 0.0
    for r_ in range(m):
        d2 += nu[r_] * w[r_]
    out.nis[k] = d2
    out.nrows[k] = m
    return not (up.gate > 0.0 and d2 > up.gate)


@njit(cache=True, inline="always")
def _apply_gain(x: np.ndarray, m: int, ws: FilterWork) -> None:
    """x = xbar + K nu."""
    xbar = ws.xbar
    K = ws.K
    nu = ws.nu
    for i in range(x.shape[0]):
        s = xbar[i]
        for r_ in range(m):
            s += K[i, r_] * nu[r_]
        x[i] = s


@njit(cache=True, inline="always")
def ekf_update(
    k: int,
    x: np.ndarray,
    P: np.ndarray,
    fa: FilterArgs,
    i_p: int,
    ws: FilterWork,
    out: FilterOutput,
) -> tuple:
    """(Iterated) EKF update of x with the optimal gain K = P H^T S^-1; returns ``(code, m)``."""
    if not _prepare_update(k, x, fa.track, fa.measurement, i_p, ws):
        return UPDATE_REJECTED, 0
    m = 0
    trk = fa.track
    mm = fa.measurement
    for it in range(max(1, fa.rules.n_iter)):
        m, pd = _linearise(k, x, P, trk, mm, i_p, ws)
        if not pd:
            return UPDATE_NOT_PD, m
        chol_solve_rows(ws.S, m, ws.PHt, x.shape[0], ws.K)  # K = P H^T S^-1
        if it == 0 and not _gate(k, m, fa.rules, ws, out):
            return UPDATE_REJECTED, m
        _apply_gain(x, m, ws)
    return UPDATE_ACCEPTED, m


@njit(cache=True, inline="always")
def cg_update(
    k: int,
    x: np.ndarray,
    P: np.ndarray,
    fa: FilterArgs,
    Ks: np.ndarray,
    i_p: int,
    ws: FilterWork,
    out: FilterOutput,
) -> tuple:
    """Constant-gain update of x with K = Ks[k] (one pass, scheduled before flight); returns
    ``(code, m)`` like :func:`ekf_update`."""
    if not _prepare_update(k, x, fa.track, fa.measurement, i_p, ws):
        return UPDATE_REJECTED, 0
    m, pd = _linearise(k, x, P, fa.track, fa.measurement, i_p, ws)
    if not pd:
        return UPDATE_NOT_PD, m
    K = ws.K
    for i in range(x.shape[0]):
        for r_ in range(m):
            K[i, r_] = Ks[k, i, r_]
    if not _gate(k, m, fa.rules, ws, out):
        return UPDATE_REJECTED, m
    _apply_gain(x, m, ws)
    return UPDATE_ACCEPTED, m


@njit(cache=True)
def joseph_update(
    P: np.ndarray,
    m: int,
    i_p: int,
    K: np.ndarray,
    H: np.ndarray,
    R: np.ndarray,
    PHt: np.ndarray,
    tmp: np.ndarray,
    A: np.ndarray,
) -> None:
    """Joseph form P = (I - K H) P (I - K H)^T + K R K^T with the gain K (any gain).

    Evaluated with the structure of H (only the 6 position columns are non-zero):
    A P = P - K (H P), then (A P) A^T = A P - (A P H^T) K^T. H P = (P H^T)^T is PHt^T, computed
    at the (final) iterate's H. ``PHt`` (n, M_MAX), ``tmp`` (n, n), ``A`` (n, n): scratch.
    """
    n = P.shape[0]
    _p_ht(P, H, m, i_p, PHt)
    for i in range(n):
        for j in range(n):
            s = P[i, j]
            for r_ in range(m):
                s -= K[i, r_] * PHt[j, r_]
            tmp[i, j] = s
    _p_ht(tmp, H, m, i_p, A)
    for i in range(n):
        for r_ in range(m):
            col_ = 0.0
            for c in range(m):
                col_ += K[i, c] * R[c, r_]
            A[i, r_] = col_ - A[i, r_]  # K R - A P H^T  (n x m), reusing A's storage
    for i in range(n):
        for j in range(i, n):
            s = tmp[i, j]
            for r_ in range(m):
                s += A[i, r_] * K[j, r_]
            P[i, j] = s
            P[j, i] = s


# ----------------------------------------------------------------------------------------------
# the filter runs


@njit(cache=True)
def _health(
    k: int, x: np.ndarray, P: np.ndarray, updated: bool, status: int, t_lost: int, tmp: np.ndarray
) -> tuple:
    """Checks after epoch k: a finite estimate with positive variances, and (12 states, after
    an update) a positive-definite P (Cholesky of a copy; the 18-state P is singular by
    construction: accelerations are functions of positions). Returns ``(status, t_lost)``."""
    n = x.shape[0]
    if status == STATUS_OK:
        for i in range(n):
            if not (np.isfinite(x[i]) and P[i, i] > 0.0):
                status = STATUS_LOST_NAN if not np.isfinite(x[i]) else STATUS_LOST_PD
                t_lost = k
                break
    if status == STATUS_OK and updated and n == 12:
        tmp[:, :] = P
        if not cholesky_inplace(tmp, n):
            status = STATUS_LOST_PD
            t_lost = k
    return status, t_lost


@njit(cache=True)
def _work(n: int) -> FilterWork:
    return FilterWork(
        np.empty((n, n)), np.empty((n, n)), np.empty(M_MAX), np.empty((M_MAX, n)),
        np.empty((M_MAX, M_MAX)), np.empty((M_MAX, M_MAX)), np.empty((n, M_MAX)),
        np.empty((n, M_MAX)), np.empty(M_MAX), np.empty(M_MAX), np.zeros((4, 3)),
        np.empty((3, 3)), np.empty(M_MAX), np.empty(n), np.empty((n, n)), np.empty(3),
    )  # fmt: skip


@njit(cache=True)
def _filter_loop(
    x0: np.ndarray,
    P0: np.ndarray,
    fa: FilterArgs,
    K_sched: np.ndarray,
    store_K: bool,
    nb: int,
    cg: bool,
) -> tuple:
    """The epoch loop shared by the four kernels: ``nb`` picks the time update (9: the paper's
    Verlet block, 6: RK4 + STM) and ``cg`` the gain (scheduled or optimal).

    The kernels pass ``nb`` and ``cg`` as constants, so numba compiles one specialisation per
    kernel with the other branches pruned: the 12-state filters run ~3 % faster than with ``nb``
    shared, and sharing does not shorten the first compile (measured 75 s vs 70 s CPU for the
    four kernels). Non-inlined helpers take the arrays they need rather than the
    :class:`FilterWork` bundle: a tuple argument costs a reference-count increment and
    decrement per array in it per call (~4 % of ``iekf12``'s time, measured).
    """
    trk = fa.track
    fld = fa.field
    pr = fa.prediction
    up = fa.rules
    n = x0.shape[0]
    times = trk.times
    valid = trk.valid
    T = times.shape[0]
    out = FilterOutput(
        np.empty((T, n)), np.empty((T, n, n)), np.full(T, np.nan), np.zeros(T, dtype=np.int64),
        np.zeros(T, dtype=np.bool_), np.zeros((T if store_K else 1, n, M_MAX)),
    )  # fmt: skip
    ws = _work(n)
    x = x0.copy()
    P = P0.copy()
    status = STATUS_OK
    t_lost = -1
    rejects = 0
    for k in range(T):
        if k > 0:
            if nb == 9:
                predict_verlet(x, P, times[k] - times[k - 1], fld, pr, ws.Phi, ws.tmp)
            else:
                predict_rk4(x, P, times[k - 1], times[k] - times[k - 1], fld, pr, ws.Phi, ws.tmp)
        if valid[k] and status == STATUS_OK:
            if cg:
                code, m = cg_update(k, x, P, fa, K_sched, nb, ws, out)
            else:
                code, m = ekf_update(k, x, P, fa, nb, ws, out)
            if code == UPDATE_REJECTED:
                rejects += 1
                if rejects > up.max_rejects:
                    status = STATUS_LOST_GATE
                    t_lost = k
            elif code == UPDATE_NOT_PD:
                status = STATUS_LOST_PD
                t_lost = k
            else:
                rejects = 0
                out.accepted[k] = True
                joseph_update(P, m, nb, ws.K, ws.H, ws.R, ws.PHt, ws.tmp, ws.A)
                if store_K:
                    out.K[k, :, :m] = ws.K[:, :m]
        status, t_lost = _health(k, x, P, out.accepted[k], status, t_lost, ws.tmp)
        out.X[k] = x
        out.P[k] = P
    return out.X, out.P, out.nis, out.nrows, out.accepted, status, t_lost, out.K


@njit(cache=True)
def run_ekf18(x0: np.ndarray, P0: np.ndarray, fa: FilterArgs, store_K: bool) -> tuple:
    """The paper's 18-state EKF over a track (Verlet propagation, Q = qpar[0] I).

    Parameters
    ----------
    x0, P0 : (18,), (18, 18)
        Initial estimate and covariance at the track's first epoch.
    fa : FilterArgs
        Track, gravity model, prediction, measurement model and update rules.
    store_K : bool
        Keep the gain history (for a constant-gain schedule).

    Returns
    -------
    X (T, n), P_hist (T, n, n), nis (T,) (NaN where no update), n_rows (T,) measurement
    dimension used (0 where none), accepted (T,) bool, status (int), t_lost_index (int, -1 if
    not lost), K_hist (T, n, M_MAX) when store_K (else (1, n, M_MAX)).
    """
    return _filter_loop(x0, P0, fa, np.zeros((1, 1, M_MAX)), store_K, 9, False)


@njit(cache=True)
def run_ekf12(x0: np.ndarray, P0: np.ndarray, fa: FilterArgs, store_K: bool) -> tuple:
    """12-state (iterated) EKF: RK4 + variational STM in ``fa.field``, SNC noise; see run_ekf18."""
    return _filter_loop(x0, P0, fa, np.zeros((1, 1, M_MAX)), store_K, 6, False)


@njit(cache=True)
def run_cg18(x0: np.ndarray, P0: np.ndarray, fa: FilterArgs, K_sched: np.ndarray) -> tuple:
    """The paper's constant-gain proposal, 18 states, gains ``K_sched`` (T, 18, m); as run_ekf18."""
    return _filter_loop(x0, P0, fa, K_sched, False, 9, True)


@njit(cache=True)
def run_cg12(x0: np.ndarray, P0: np.ndarray, fa: FilterArgs, K_sched: np.ndarray) -> tuple:
    """Constant-gain 12-state filter with gains ``K_sched`` (T, 12, m); as run_ekf18."""
    return _filter_loop(x0, P0, fa, K_sched, False, 6, True)


# ----------------------------------------------------------------------------------------------
# batch least squares


@njit(cache=True)
def batch_normal(
    x0: np.ndarray, trk: Track, k_end: int, fld: FilterField, n_sub: int, mm: MeasurementModel
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """Normal equations of the batch least-squares problem over epochs 0..k_end (inclusive).

    12-state [r_s, v_s, r_p, v_p] at times[0]; tangent-plane measurements (2 per LOS) with
    R = eps^2 I (``mm.form`` is not used). Returns (Lambda (12, 12) = sum Phi^T H^T R^-1 H Phi,
    b (12,) = sum Phi^T H^T R^-1 nu, cost = sum nu^T R^-1 nu, x_end (12,) state at
    times[k_end], Phi_end (12, 12) STM from times[0] to times[k_end]). The Gauss-Newton step of
    the prior-weighted problem is dx0 = (P0^-1 + Lambda)^-1 (b + P0^-1 (xbar0 - x0)) (Tapley,
    Schutz & Born 2004, Statistical Orbit Determination, ch. 4).
    """
    n = 12
    times = trk.times
    valid = trk.valid
    Lam = np.zeros((n, n))
    b = np.zeros(n)
    cost = 0.0
    y1 = x0[0:6].copy()
    y2 = x0[6:12].copy()
    F1 = np.eye(6)
    F2 = np.eye(6)
    S1 = np.empty((6, 6))
    S2 = np.empty((6, 6))
    tmp = np.empty((6, 6))
    x = np.empty(n)
    h = np.empty(6)
    H = np.empty((6, n))
    R = np.empty((6, 6))
    E = np.zeros((4, 3))
    Tf = np.empty((3, 3))
    uu = np.empty(3)
    HF = np.empty((6, n))
    zv = np.empty(6)
    for k in range(k_end + 1):
        if k > 0:
            dt = times[k] - times[k - 1]
            rk4_stm_steps(y1, 0.0, dt, n_sub, fld, S1)
            rk4_stm_steps(y2, 0.0, dt, n_sub, fld, S2)
            matmul_into(S1, F1, tmp)  # F <- S F
            F1[:, :] = tmp
            matmul_into(S2, F2, tmp)
            F2[:, :] = tmp
        if not valid[k]:
            continue
        x[0:6] = y1
        x[6:12] = y2
        tangent_axes(x, 0, 6, mm.use_bennu, E, Tf, uu)
        m = measure(x, 0, 6, 1, mm.use_bennu, mm.eps_p, mm.eps_b, E, h, H, R)
        measurement_vector(k, trk.z_p, trk.z_b, 1, mm.use_bennu, E, zv)
        # H Phi(t_k, t_0), with Phi block-diagonal (spacecraft, particle)
        for r_ in range(m):
            for j in range(6):
                s1 = 0.0
                s2 = 0.0
                for c in range(6):
                    s1 += H[r_, c] * F1[c, j]
                    s2 += H[r_, 6 + c] * F2[c, j]
                HF[r_, j] = s1
                HF[r_, 6 + j] = s2
        for r_ in range(m):
            w = 1.0 / R[r_, r_]
            nu = zv[r_] - h[r_]
            cost += nu * nu * w
            for i in range(n):
                b[i] += HF[r_, i] * w * nu
                for j in range(n):
                    Lam[i, j] += HF[r_, i] * w * HF[r_, j]
    Phi = np.zeros((n, n))
    Phi[0:6, 0:6] = F1
    Phi[6:12, 6:12] = F2
    x[0:6] = y1
    x[6:12] = y2
    return Lam, b, cost, x.copy(), Phi

"""Navigation kernels: point-mass dynamics with transition matrices, line-of-sight measurements,
and one complete EKF run (predict + Joseph update + health checks) in a single jitted call.

Plain float64 arrays only; the classes in :mod:`ejecta.nav` wrap these. Everything the hot loop
needs is preallocated so that one filter cycle stays in the microsecond range.

State layouts
-------------
``ekf18`` (the paper's): ``[r_s, v_s, a_s, r_p, v_p, a_p]`` (18), spacecraft s and particle p,
inertial, Bennu-centred [m, m/s, m/s^2].
``ekf12`` and variants: ``[r_s, v_s, r_p, v_p]`` (12).

Measurement forms (``form`` code)
---------------------------------
0 ``los3``: the paper's 3-component unit line of sight, R = T^T diag(1, eps^2, eps^2) T with T the
  inertial-to-LOS rotation whose FIRST row is the line of sight (the paper's T_los has -sin(theta)
  there, a sign error; see REFERENCES.md section 4). The paper also writes R_N = T R T^T; with T
  mapping inertial to LOS the similarity transform to inertial is T^T R T.
1 ``tangent``: the two components of the measured unit vector on the tangent-plane axes (rows 2
  and 3 of T) of the predicted line of sight, R = eps^2 I_2.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# The field-model filters call the module global ``_gravity_accel``; ``ejecta.nav.kernels_for``
# writes a copy of this module with the line below pointing at another gravity kernel, so that
# numba's on-disk cache works for every kernel (a dispatcher passed as an argument would be
# recompiled in every process). Keep the line exactly as it is.
from ejecta.core.point_mass import accel_into as _gravity_accel  # NAV-GRAVITY-KERNEL-LINE

# ----------------------------------------------------------------------------------------------
# point-mass dynamics


@njit(cache=True)
def pm_accel_grad(r: np.ndarray, mu: float, a: np.ndarray, G: np.ndarray) -> None:
    """Point-mass acceleration a = -mu r/|r|^3 and its gradient G = da/dr (3x3), into a, G."""
    d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    d = np.sqrt(d2)
    k = -mu / (d2 * d)
    for i in range(3):
        a[i] = k * r[i]
        for j in range(3):
            G[i, j] = -3.0 * k * r[i] * r[j] / d2
        G[i, i] += k


@njit(cache=True)
def _pm_deriv(y: np.ndarray, mu: float, dy: np.ndarray) -> None:
    d2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2]
    k = -mu / (d2 * np.sqrt(d2))
    dy[0] = y[3]
    dy[1] = y[4]
    dy[2] = y[5]
    dy[3] = k * y[0]
    dy[4] = k * y[1]
    dy[5] = k * y[2]


@njit(cache=True)
def rk4_pm_step(y: np.ndarray, h: float, mu: float) -> None:
    """One classical RK4 step of point-mass motion, in place on y = [r, v] (6,)."""
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    yt = np.empty(6)
    _pm_deriv(y, mu, k1)
    for i in range(6):
        yt[i] = y[i] + 0.5 * h * k1[i]
    _pm_deriv(yt, mu, k2)
    for i in range(6):
        yt[i] = y[i] + 0.5 * h * k2[i]
    _pm_deriv(yt, mu, k3)
    for i in range(6):
        yt[i] = y[i] + h * k3[i]
    _pm_deriv(yt, mu, k4)
    for i in range(6):
        y[i] += h * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) / 6.0


@njit(cache=True)
def propagate_pm(
    y0: np.ndarray, times: np.ndarray, mu: float, h_max: float, r_stop: float
) -> tuple[np.ndarray, int]:
    """Point-mass trajectory sampled at ``times`` (RK4, steps <= h_max), stopping below r_stop.

    Returns the (T, 6) states and the number of valid samples (samples after the first one with
    |r| < r_stop, a landing, are NaN).
    """
    T = times.shape[0]
    out = np.full((T, 6), np.nan)
    y = y0.copy()
    out[0] = y
    for k in range(1, T):
        dt = times[k] - times[k - 1]
        n = max(1, int(np.ceil(dt / h_max)))
        h = dt / n
        for _ in range(n):
            rk4_pm_step(y, h, mu)
        if np.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2]) < r_stop:
            return out, k
        out[k] = y
    return out, T


@njit(cache=True)
def _stm_deriv(y: np.ndarray, F: np.ndarray, mu: float, dy: np.ndarray, dF: np.ndarray) -> None:
    # variational equations dPhi/dt = A Phi, A = [[0, I], [G, 0]]
    d2 = y[0] * y[0] + y[1] * y[1] + y[2] * y[2]
    k = -mu / (d2 * np.sqrt(d2))
    a = (k * y[0], k * y[1], k * y[2])
    G = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            G[i, j] = -3.0 * k * y[i] * y[j] / d2
        G[i, i] += k
    for i in range(3):
        dy[i] = y[3 + i]
        dy[3 + i] = a[i]
    for j in range(6):
        for i in range(3):
            dF[i, j] = F[3 + i, j]
            dF[3 + i, j] = G[i, 0] * F[0, j] + G[i, 1] * F[1, j] + G[i, 2] * F[2, j]


@njit(cache=True)
def _axpy_stage(
    y: np.ndarray,
    F: np.ndarray,
    c: float,
    k: np.ndarray,
    Kd: np.ndarray,
    yt: np.ndarray,
    Ft: np.ndarray,
) -> None:
    for i in range(6):
        yt[i] = y[i] + c * k[i]
        for j in range(6):
            Ft[i, j] = F[i, j] + c * Kd[i, j]


@njit(cache=True)
def rk4_stm(y: np.ndarray, dt: float, n_sub: int, mu: float, Phi: np.ndarray) -> None:
    """Propagate y = [r, v] (6,) by dt with n_sub RK4 steps, and its 6x6 STM (into Phi).

    The STM comes from the variational equations integrated alongside the state with the same
    steps (so Phi is the exact Jacobian of the discrete propagation map to RK4 accuracy).
    """
    h = dt / n_sub
    F = np.eye(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    K1 = np.empty((6, 6))
    K2 = np.empty((6, 6))
    K3 = np.empty((6, 6))
    K4 = np.empty((6, 6))
    yt = np.empty(6)
    Ft = np.empty((6, 6))
    for _ in range(n_sub):
        _stm_deriv(y, F, mu, k1, K1)
        _axpy_stage(y, F, 0.5 * h, k1, K1, yt, Ft)
        _stm_deriv(yt, Ft, mu, k2, K2)
        _axpy_stage(y, F, 0.5 * h, k2, K2, yt, Ft)
        _stm_deriv(yt, Ft, mu, k3, K3)
        _axpy_stage(y, F, h, k3, K3, yt, Ft)
        _stm_deriv(yt, Ft, mu, k4, K4)
        c = h / 6.0
        for i in range(6):
            y[i] += c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            for j in range(6):
                F[i, j] += c * (K1[i, j] + 2.0 * K2[i, j] + 2.0 * K3[i, j] + K4[i, j])
    Phi[:, :] = F


@njit(cache=True)
def verlet_jac(y: np.ndarray, dt: float, n_sub: int, mu: float, Phi: np.ndarray) -> None:
    """The paper's 9-state block [r, v, a]: velocity-Verlet steps and their exact Jacobian.

    r+ = r + h v + h^2/2 a;  a+ = g(r+);  v+ = v + h/2 (a + a+). The acceleration state is what
    the step carries between calls, so Phi (9x9, written into Phi) is the Jacobian of this map
    ("Phi as the Jacobian of the propagation", paper section 2.1).
    """
    h = dt / n_sub
    # with one step the Jacobian goes straight into Phi; more steps chain products
    J = Phi if n_sub == 1 else np.empty((9, 9))
    G = np.empty((3, 3))
    a_new = np.empty(3)
    Ftot = Phi
    tmp = np.empty((9, 9)) if n_sub > 1 else Phi
    for step in range(n_sub):
        for i in range(3):
            y[i] += h * y[3 + i] + 0.5 * h * h * y[6 + i]
        pm_accel_grad(y[:3], mu, a_new, G)
        for i in range(3):
            y[3 + i] += 0.5 * h * (y[6 + i] + a_new[i])
            y[6 + i] = a_new[i]
        J[:, :] = 0.0
        for i in range(3):
            J[i, i] = 1.0
            J[i, 3 + i] = h
            J[i, 6 + i] = 0.5 * h * h
            for j in range(3):
                g = G[i, j]
                J[6 + i, j] = g
                J[6 + i, 3 + j] = h * g
                J[6 + i, 6 + j] = 0.5 * h * h * g
                J[3 + i, j] = 0.5 * h * g
                J[3 + i, 3 + j] = 0.5 * h * h * g
                J[3 + i, 6 + j] = 0.25 * h * h * h * g
            J[3 + i, 3 + i] += 1.0
            J[3 + i, 6 + i] += 0.5 * h
        if n_sub == 1:
            return
        if step == 0:
            Ftot[:, :] = J
        else:
            for i in range(9):
                for j in range(9):
                    s = 0.0
                    for m in range(9):
                        s += J[i, m] * Ftot[m, j]
                    tmp[i, j] = s
            Ftot[:, :] = tmp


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


@njit(cache=True)
def _stm_deriv_field(
    kdata: tuple,
    t: float,
    spin: np.ndarray,
    y: np.ndarray,
    F: np.ndarray,
    dy: np.ndarray,
    dF: np.ndarray,
    work: np.ndarray,
) -> None:
    a = np.empty(3)
    G = np.empty((3, 3))
    field_accel_grad(kdata, t, spin, y[:3], a, G, work)
    for i in range(3):
        dy[i] = y[3 + i]
        dy[3 + i] = a[i]
    for j in range(6):
        for i in range(3):
            dF[i, j] = F[3 + i, j]
            dF[3 + i, j] = G[i, 0] * F[0, j] + G[i, 1] * F[1, j] + G[i, 2] * F[2, j]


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
    """:func:`rk4_stm` in a body-fixed gravity field on a spinning body (see field_accel_grad)."""
    h = dt / n_sub
    F = np.eye(6)
    k1 = np.empty(6)
    k2 = np.empty(6)
    k3 = np.empty(6)
    k4 = np.empty(6)
    K1 = np.empty((6, 6))
    K2 = np.empty((6, 6))
    K3 = np.empty((6, 6))
    K4 = np.empty((6, 6))
    yt = np.empty(6)
    Ft = np.empty((6, 6))
    work = np.empty(12)
    t = t0
    for _ in range(n_sub):
        _stm_deriv_field(kdata, t, spin, y, F, k1, K1, work)
        _axpy_stage(y, F, 0.5 * h, k1, K1, yt, Ft)
        _stm_deriv_field(kdata, t + 0.5 * h, spin, yt, Ft, k2, K2, work)
        _axpy_stage(y, F, 0.5 * h, k2, K2, yt, Ft)
        _stm_deriv_field(kdata, t + 0.5 * h, spin, yt, Ft, k3, K3, work)
        _axpy_stage(y, F, h, k3, K3, yt, Ft)
        _stm_deriv_field(kdata, t + h, spin, yt, Ft, k4, K4, work)
        c = h / 6.0
        for i in range(6):
            y[i] += c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            for j in range(6):
                F[i, j] += c * (K1[i, j] + 2.0 * K2[i, j] + 2.0 * K3[i, j] + K4[i, j])
        t += h
    Phi[:, :] = F


# ----------------------------------------------------------------------------------------------
# line-of-sight geometry


@njit(cache=True)
def los_frame(u: np.ndarray, T: np.ndarray) -> None:
    """Inertial-to-LOS rotation T (3x3) whose first row is the unit line of sight u.

    Rotation about z by psi = atan2(u_y, u_x), then about the new y by -theta with
    theta = atan2(u_z, hypot(u_x, u_y)) (the elevation). Rows: u; the azimuth direction
    (-sin psi, cos psi, 0); the elevation direction (-cos psi sin theta, -sin psi sin theta,
    cos theta). This corrects the paper's T_los (whose first row has -sin theta).
    """
    psi = np.arctan2(u[1], u[0])
    th = np.arctan2(u[2], np.sqrt(u[0] * u[0] + u[1] * u[1]))
    cp = np.cos(psi)
    sp = np.sin(psi)
    ct = np.cos(th)
    st = np.sin(th)
    T[0, 0] = cp * ct
    T[0, 1] = sp * ct
    T[0, 2] = st
    T[1, 0] = -sp
    T[1, 1] = cp
    T[1, 2] = 0.0
    T[2, 0] = -cp * st
    T[2, 1] = -sp * st
    T[2, 2] = ct


@njit(cache=True)
def unit_los_jac(rho: np.ndarray, u: np.ndarray, M: np.ndarray) -> None:
    """u = rho/|rho| (into u) and du/drho = (I - u u^T)/|rho| (into M)."""
    d = np.sqrt(rho[0] * rho[0] + rho[1] * rho[1] + rho[2] * rho[2])
    for i in range(3):
        u[i] = rho[i] / d
    for i in range(3):
        for j in range(3):
            M[i, j] = -u[i] * u[j] / d
        M[i, i] += 1.0 / d


@njit(cache=True)
def perturb_los(u: np.ndarray, eps: float, n1: float, n2: float, out: np.ndarray) -> None:
    """Measured unit LOS: u tilted by eps*n1, eps*n2 along its tangent axes, renormalised."""
    T = np.empty((3, 3))
    los_frame(u, T)
    s = 0.0
    for i in range(3):
        out[i] = u[i] + eps * (n1 * T[1, i] + n2 * T[2, i])
        s += out[i] * out[i]
    s = np.sqrt(s)
    for i in range(3):
        out[i] /= s


@njit(cache=True)
def measure(
    x: np.ndarray,
    i_s: int,
    i_p: int,
    form: int,
    use_bennu: bool,
    eps_p: float,
    eps_b: float,
    E: np.ndarray,
    h: np.ndarray,
    H: np.ndarray,
    R: np.ndarray,
) -> int:
    """Predicted measurement h, Jacobian H (m x n) and noise R (m x m) at state x.

    ``i_s``, ``i_p``: offsets of the spacecraft and particle positions in x. ``E`` (4, 3): the
    tangent-plane axes (rows) for the particle LOS (rows 0-1) and the Bennu LOS (rows 2-3); used
    by the tangent form only (held fixed during iterations so that z and h share one frame).
    Returns m, the number of rows written.
    """
    H[:, :] = 0.0
    R[:, :] = 0.0
    rho = np.empty(3)
    u = np.empty(3)
    M = np.empty((3, 3))
    T = np.empty((3, 3))
    for i in range(3):
        rho[i] = x[i_p + i] - x[i_s + i]
    unit_los_jac(rho, u, M)
    m = 0
    nblk = 2 if use_bennu else 1
    for blk in range(nblk):
        eps = eps_p
        if blk == 1:
            eps = eps_b
            for i in range(3):
                rho[i] = -x[i_s + i]
            unit_los_jac(rho, u, M)
        if form == 0:
            los_frame(u, T)
            for i in range(3):
                h[m + i] = u[i]
                for j in range(3):
                    if blk == 0:
                        H[m + i, i_p + j] = M[i, j]
                    H[m + i, i_s + j] = -M[i, j]
                    # R_N = T^T diag(1, eps^2, eps^2) T
                    R[m + i, m + j] = T[0, i] * T[0, j] + eps * eps * (
                        T[1, i] * T[1, j] + T[2, i] * T[2, j]
                    )
            m += 3
        else:
            for a in range(2):
                row = E[2 * blk + a]
                s = 0.0
                for i in range(3):
                    s += row[i] * u[i]
                h[m + a] = s
                for j in range(3):
                    g = row[0] * M[0, j] + row[1] * M[1, j] + row[2] * M[2, j]
                    if blk == 0:
                        H[m + a, i_p + j] = g
                    H[m + a, i_s + j] = -g
                R[m + a, m + a] = eps * eps
            m += 2
    return m


# ----------------------------------------------------------------------------------------------
# small dense linear algebra


@njit(cache=True)
def cholesky_inplace(A: np.ndarray, m: int) -> bool:
    """Lower Cholesky factor of the leading m x m block of A, in place; False if not PD."""
    for j in range(m):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        A[j, j] = d
        for i in range(j + 1, m):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
        for i in range(j):
            A[i, j] = 0.0
    return True


@njit(cache=True)
def chol_solve(L: np.ndarray, m: int, b: np.ndarray, out: np.ndarray) -> None:
    """Solve (L L^T) out = b for the leading m x m factor L."""
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * out[k]
        out[i] = s / L[i, i]
    for i in range(m - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, m):
            s -= L[k, i] * out[k]
        out[i] = s / L[i, i]


# ----------------------------------------------------------------------------------------------
# the filter run

KIND_EKF18 = 0
KIND_EKF12 = 1
KIND_CG12 = 2
KIND_CG18 = 3

STATUS_OK = 0
STATUS_LOST_GATE = 1
STATUS_LOST_PD = 2
STATUS_LOST_NAN = 3


@njit(cache=True)
def _predict(
    kind: int,
    x: np.ndarray,
    P: np.ndarray,
    t0: float,
    dt: float,
    n_sub: int,
    mu: float,
    Qpar: np.ndarray,
    Phi: np.ndarray,
    tmp: np.ndarray,
    use_field: bool,
    kdata: tuple,
    spin: np.ndarray,
) -> None:
    n = x.shape[0]
    nb = 9 if (kind == KIND_EKF18 or kind == KIND_CG18) else 6
    for b in range(2):
        o = b * nb
        blk = Phi[o : o + nb, o : o + nb]
        if nb == 9:
            verlet_jac(x[o : o + nb], dt, n_sub, mu, blk)
        elif use_field:
            rk4_stm_field(kdata, t0, spin, x[o : o + nb], dt, n_sub, blk)
        else:
            rk4_stm(x[o : o + nb], dt, n_sub, mu, blk)
    # P <- Phi P Phi^T exploiting the block-diagonal Phi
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
    # fading memory (Sorenson & Sacks 1971): P <- alpha P, with alpha = Qpar[2] ** dt, covers
    # linearisation errors that scale with the current uncertainty
    if Qpar.shape[0] > 2 and Qpar[2] != 1.0:
        fade = Qpar[2] ** dt
        for i in range(n):
            for j in range(n):
                P[i, j] *= fade
    if nb == 9:
        # the paper's Q = q I (q = 1e-30 by default)
        for i in range(n):
            P[i, i] += Qpar[0]
    else:
        # white-acceleration (SNC) discrete noise per body, q [m^2/s^3]:
        # Q = q [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]]
        for b in range(2):
            q = Qpar[b]
            o = 6 * b
            for i in range(3):
                P[o + i, o + i] += q * dt * dt * dt / 3.0
                P[o + i, o + 3 + i] += q * dt * dt / 2.0
                P[o + 3 + i, o + i] += q * dt * dt / 2.0
                P[o + 3 + i, o + 3 + i] += q * dt


@njit(cache=True)
def run_filter(
    kind: int,
    x0: np.ndarray,
    P0: np.ndarray,
    times: np.ndarray,
    z_p: np.ndarray,
    z_b: np.ndarray,
    valid: np.ndarray,
    mu: float,
    n_sub: int,
    Qpar: np.ndarray,
    form: int,
    use_bennu: bool,
    eps_p: float,
    eps_b: float,
    n_iter: int,
    gate: float,
    max_rejects: int,
    K_sched: np.ndarray,
    store_K: bool,
    use_field: bool,
    kdata: tuple,
    spin: np.ndarray,
) -> tuple:
    """Run one filter over a measurement history (paper eqs. 6-10, Joseph-form update).

    Parameters
    ----------
    kind : int
        KIND_EKF18 (paper: 18 states, Verlet propagation, Q = Qpar[0] I), KIND_EKF12 (12 states,
        RK4 + variational STM, SNC noise Qpar[0] spacecraft, Qpar[1] particle [m^2/s^3]),
        KIND_CG12 / KIND_CG18 (constant-gain variants using K_sched (T, n, m) instead of the
        optimal gain; P is propagated with the Joseph form, valid for any gain).
    x0, P0 : (n,), (n, n)
        Initial estimate and covariance at times[0].
    times : (T,) [s]
        Filter epochs; the estimate is reported at each.
    z_p, z_b : (T, 3)
        Measured unit LOS spacecraft->particle and spacecraft->Bennu centre (inertial).
    valid : (T,) bool
        Whether a particle measurement exists at each epoch (dropouts, occultation, track end).
    n_sub : int
        Integration substeps between epochs.
    form : int
        0 = los3 (paper), 1 = tangent plane.
    n_iter : int
        Measurement-update iterations (1 = EKF, >1 = iterated EKF).
    gate : float
        NIS threshold above which a measurement is rejected (<= 0 disables gating).
    max_rejects : int
        Consecutive rejections after which the track is declared lost.
    use_field, kdata, spin
        12-state models: propagate with the module's body-fixed gravity kernel
        ``_gravity_accel(r_B, kdata, out)``
        on a body spinning at ``spin = [w, wdot]`` (times are from the epoch where N = B)
        instead of the point mass ``mu``.

    Returns
    -------
    X (T, n), P_hist (T, n, n), nis (T,) (NaN where no update), n_rows (T,) measurement
    dimension used (0 where none), accepted (T,) bool, status (int), t_lost_index (int, -1 if
    not lost), K_hist (T, n, m_max) when store_K (else (1, n, m_max)).
    """
    n = x0.shape[0]
    T = times.shape[0]
    i_s = 0
    i_p = 9 if (kind == KIND_EKF18 or kind == KIND_CG18) else 6
    cg = kind == KIND_CG12 or kind == KIND_CG18
    mmax = 6
    X = np.empty((T, n))
    Ph = np.empty((T, n, n))
    nis = np.full(T, np.nan)
    nrows = np.zeros(T, dtype=np.int64)
    accepted = np.zeros(T, dtype=np.bool_)
    Kh = np.zeros((T if store_K else 1, n, mmax))
    x = x0.copy()
    P = P0.copy()
    Phi = np.empty((n, n))
    tmp = np.empty((n, n))
    h = np.empty(mmax)
    H = np.empty((mmax, n))
    R = np.empty((mmax, mmax))
    S = np.empty((mmax, mmax))
    PHt = np.empty((n, mmax))
    K = np.empty((n, mmax))
    nu = np.empty(mmax)
    w = np.empty(mmax)
    col = np.empty(mmax)
    E = np.zeros((4, 3))
    Tf = np.empty((3, 3))
    zvec = np.empty(mmax)
    xbar = np.empty(n)
    A = np.empty((n, n))
    status = STATUS_OK
    t_lost = -1
    rejects = 0
    uu = np.empty(3)
    for k in range(T):
        if k > 0:
            _predict(
                kind,
                x,
                P,
                times[k - 1],
                times[k] - times[k - 1],
                n_sub,
                mu,
                Qpar,
                Phi,
                tmp,
                use_field,
                kdata,
                spin,
            )
        if valid[k] and status == STATUS_OK:
            # tangent axes at the predicted line(s) of sight, fixed for the iterations
            if form == 1:
                for blk in range(2 if use_bennu else 1):
                    s = 0.0
                    for i in range(3):
                        if blk == 0:
                            uu[i] = x[i_p + i] - x[i_s + i]
                        else:
                            uu[i] = -x[i_s + i]
                        s += uu[i] * uu[i]
                    s = np.sqrt(s)
                    for i in range(3):
                        uu[i] /= s
                    los_frame(uu, Tf)
                    E[2 * blk] = Tf[1]
                    E[2 * blk + 1] = Tf[2]
            xbar[:] = x
            m = 0
            ok = True
            # a unit vector cannot tell u from -u in its tangent components: reject frames more
            # than 60 deg off the prediction before the NIS gate (a reflection, another object)
            cz = 0.0
            dn = 0.0
            for i in range(3):
                d_i = x[i_p + i] - x[i_s + i]
                cz += d_i * z_p[k, i]
                dn += d_i * d_i
            if cz < 0.5 * np.sqrt(dn):
                ok = False
                rejects += 1
                if rejects > max_rejects:
                    status = STATUS_LOST_GATE
                    t_lost = k
            for it in range(max(1, n_iter) if ok else 0):
                m = measure(x, i_s, i_p, form, use_bennu, eps_p, eps_b, E, h, H, R)
                # measurement vector in the form's coordinates
                if form == 0:
                    for i in range(3):
                        zvec[i] = z_p[k, i]
                        if use_bennu:
                            zvec[3 + i] = z_b[k, i]
                else:
                    for a in range(2):
                        zvec[a] = E[a, 0] * z_p[k, 0] + E[a, 1] * z_p[k, 1] + E[a, 2] * z_p[k, 2]
                        if use_bennu:
                            zvec[2 + a] = (
                                E[2 + a, 0] * z_b[k, 0]
                                + E[2 + a, 1] * z_b[k, 1]
                                + E[2 + a, 2] * z_b[k, 2]
                            )
                # innovation, relinearised about the iterate (IEKF, Bell & Cathey 1993)
                for r_ in range(m):
                    s = zvec[r_] - h[r_]
                    for j in range(n):
                        s -= H[r_, j] * (xbar[j] - x[j])
                    nu[r_] = s
                # PHt = Pbar H^T, S = H Pbar H^T + R (only position columns of H are nonzero)
                for i in range(n):
                    for r_ in range(m):
                        s = 0.0
                        for j in range(3):
                            s += P[i, i_s + j] * H[r_, i_s + j] + P[i, i_p + j] * H[r_, i_p + j]
                        PHt[i, r_] = s
                for r_ in range(m):
                    for c in range(m):
                        s = R[r_, c]
                        for j in range(3):
                            s += H[r_, i_s + j] * PHt[i_s + j, c] + H[r_, i_p + j] * PHt[i_p + j, c]
                        S[r_, c] = s
                for r_ in range(m):
                    for c in range(r_ + 1, m):
                        v = 0.5 * (S[r_, c] + S[c, r_])
                        S[r_, c] = v
                        S[c, r_] = v
                if not cholesky_inplace(S, m):
                    ok = False
                    status = STATUS_LOST_PD
                    t_lost = k
                    break
                if cg:
                    for i in range(n):
                        for r_ in range(m):
                            K[i, r_] = K_sched[k, i, r_]
                else:
                    # K = P H^T S^-1, row by row
                    for i in range(n):
                        for r_ in range(m):
                            col[r_] = PHt[i, r_]
                        chol_solve(S, m, col, w)
                        for r_ in range(m):
                            K[i, r_] = w[r_]
                if it == 0:
                    chol_solve(S, m, nu, w)
                    d2 = 0.0
                    for r_ in range(m):
                        d2 += nu[r_] * w[r_]
                    nis[k] = d2
                    nrows[k] = m
                    if gate > 0.0 and d2 > gate:
                        ok = False
                        rejects += 1
                        if rejects > max_rejects:
                            status = STATUS_LOST_GATE
                            t_lost = k
                        break
                for i in range(n):
                    s = xbar[i]
                    for r_ in range(m):
                        s += K[i, r_] * nu[r_]
                    x[i] = s
                if cg:
                    break
            if ok:
                rejects = 0
                accepted[k] = True
                # Joseph form P = (I - K H) P (I - K H)^T + K R K^T, evaluated with the
                # structure of H (only the 6 position columns are non-zero):
                # A P = P - K (H P), then (A P) A^T = A P - (A P H^T) K^T.
                # H P = (P H^T)^T is PHt^T, computed at the (final) iterate's H.
                for i in range(n):
                    for r_ in range(m):
                        s = 0.0
                        for j in range(3):
                            s += P[i, i_s + j] * H[r_, i_s + j] + P[i, i_p + j] * H[r_, i_p + j]
                        PHt[i, r_] = s
                for i in range(n):
                    for j in range(n):
                        s = P[i, j]
                        for r_ in range(m):
                            s -= K[i, r_] * PHt[j, r_]
                        tmp[i, j] = s
                for i in range(n):
                    for r_ in range(m):
                        s = 0.0
                        for j in range(3):
                            s += tmp[i, i_s + j] * H[r_, i_s + j] + tmp[i, i_p + j] * H[r_, i_p + j]
                        col_ = 0.0
                        for c in range(m):
                            col_ += K[i, c] * R[c, r_]
                        A[i, r_] = col_ - s  # K R - A P H^T  (n x m), reusing A's storage
                for i in range(n):
                    for j in range(i, n):
                        s = tmp[i, j]
                        for r_ in range(m):
                            s += A[i, r_] * K[j, r_]
                        P[i, j] = s
                        P[j, i] = s
                if store_K:
                    for i in range(n):
                        for r_ in range(m):
                            Kh[k, i, r_] = K[i, r_]
        if status == STATUS_OK:
            for i in range(n):
                if not (np.isfinite(x[i]) and P[i, i] > 0.0):
                    status = STATUS_LOST_NAN if not np.isfinite(x[i]) else STATUS_LOST_PD
                    t_lost = k
                    break
        if status == STATUS_OK and accepted[k] and n == 12:
            # full positive-definiteness check after each update (Cholesky of a copy; the
            # 18-state P is singular by construction: accelerations are functions of positions)
            tmp[:, :] = P
            if not cholesky_inplace(tmp, n):
                status = STATUS_LOST_PD
                t_lost = k
        X[k] = x
        Ph[k] = P
    return X, Ph, nis, nrows, accepted, status, t_lost, Kh


@njit(cache=True)
def simulate_measurements(
    r_s: np.ndarray,
    r_p: np.ndarray,
    eps_p: float,
    eps_b: float,
    noise: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Noisy unit LOS s->p and s->Bennu centre for (T, 3) truths; noise (T, 4) standard normals."""
    T = r_s.shape[0]
    zp = np.empty((T, 3))
    zb = np.empty((T, 3))
    u = np.empty(3)
    for k in range(T):
        d = 0.0
        for i in range(3):
            u[i] = r_p[k, i] - r_s[k, i]
            d += u[i] * u[i]
        d = np.sqrt(d)
        for i in range(3):
            u[i] /= d
        perturb_los(u, eps_p, noise[k, 0], noise[k, 1], zp[k])
        d = np.sqrt(r_s[k, 0] ** 2 + r_s[k, 1] ** 2 + r_s[k, 2] ** 2)
        for i in range(3):
            u[i] = -r_s[k, i] / d
        perturb_los(u, eps_b, noise[k, 2], noise[k, 3], zb[k])
    return zp, zb


@njit(cache=True)
def occulted(r_s: np.ndarray, r_p: np.ndarray, radius: float) -> np.ndarray:
    """(T,) bool: the segment spacecraft->particle passes through the sphere of ``radius``."""
    T = r_s.shape[0]
    out = np.zeros(T, dtype=np.bool_)
    for k in range(T):
        dx0 = r_p[k, 0] - r_s[k, 0]
        dx1 = r_p[k, 1] - r_s[k, 1]
        dx2 = r_p[k, 2] - r_s[k, 2]
        L2 = dx0 * dx0 + dx1 * dx1 + dx2 * dx2
        s = -(r_s[k, 0] * dx0 + r_s[k, 1] * dx1 + r_s[k, 2] * dx2) / L2
        s = min(1.0, max(0.0, s))
        c0 = r_s[k, 0] + s * dx0
        c1 = r_s[k, 1] + s * dx1
        c2 = r_s[k, 2] + s * dx2
        out[k] = c0 * c0 + c1 * c1 + c2 * c2 < radius * radius * (1.0 - 1e-9)
    return out


@njit(cache=True)
def batch_normal(
    x0: np.ndarray,
    times: np.ndarray,
    z_p: np.ndarray,
    z_b: np.ndarray,
    valid: np.ndarray,
    k_end: int,
    mu: float,
    n_sub: int,
    use_bennu: bool,
    eps_p: float,
    eps_b: float,
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """Normal equations of the batch least-squares problem over epochs 0..k_end (inclusive).

    12-state [r_s, v_s, r_p, v_p] at times[0]; tangent-plane measurements (2 per LOS) with
    R = eps^2 I. Returns (Lambda (12, 12) = sum Phi^T H^T R^-1 H Phi, b (12,) = sum
    Phi^T H^T R^-1 nu, cost = sum nu^T R^-1 nu, x_end (12,) state at times[k_end], Phi_end
    (12, 12) STM from times[0] to times[k_end]). The Gauss-Newton step of the prior-weighted
    problem is dx0 = (P0^-1 + Lambda)^-1 (b + P0^-1 (xbar0 - x0)) (Tapley, Schutz & Born 2004,
    Statistical Orbit Determination, ch. 4).
    """
    n = 12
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
            rk4_stm(y1, dt, n_sub, mu, S1)
            rk4_stm(y2, dt, n_sub, mu, S2)
            for i in range(6):
                for j in range(6):
                    s = 0.0
                    for m in range(6):
                        s += S1[i, m] * F1[m, j]
                    tmp[i, j] = s
            F1[:, :] = tmp
            for i in range(6):
                for j in range(6):
                    s = 0.0
                    for m in range(6):
                        s += S2[i, m] * F2[m, j]
                    tmp[i, j] = s
            F2[:, :] = tmp
        if not valid[k]:
            continue
        x[0:6] = y1
        x[6:12] = y2
        for blk in range(2 if use_bennu else 1):
            s = 0.0
            for i in range(3):
                uu[i] = (x[6 + i] - x[i]) if blk == 0 else -x[i]
                s += uu[i] * uu[i]
            s = np.sqrt(s)
            for i in range(3):
                uu[i] /= s
            los_frame(uu, Tf)
            E[2 * blk] = Tf[1]
            E[2 * blk + 1] = Tf[2]
        m = measure(x, 0, 6, 1, use_bennu, eps_p, eps_b, E, h, H, R)
        for a in range(2):
            zv[a] = E[a, 0] * z_p[k, 0] + E[a, 1] * z_p[k, 1] + E[a, 2] * z_p[k, 2]
            if use_bennu:
                zv[2 + a] = (
                    E[2 + a, 0] * z_b[k, 0] + E[2 + a, 1] * z_b[k, 1] + E[2 + a, 2] * z_b[k, 2]
                )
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

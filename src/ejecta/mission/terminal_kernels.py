"""Numba kernels of the simulated terminal approach (:mod:`ejecta.mission.terminal`).

Plain float64 arrays grouped in the named tuples of :mod:`ejecta.mission.terminal_args`, no
classes. One call of :func:`run_chunk` advances the closed loop by a whole number of control
periods (a "chunk"): the target's truth is the cubic Hermite interpolant between two samples of
its truth function, the craft feels the target's acceleration (the interpolant's second
derivative) plus the craft-minus-target gravity sampled from the caller's field at the chunk
start. Each control period (one helper per step below, called from :func:`_run_chunk`; the
three that read the bundles every period, :func:`_actuate`, :func:`_ekf_predict` and
:func:`_fly_period`, are inlined by numba, ``inline="always"``: as calls they cost about 5% of
the kernel, measured side by side with the former single function; the others are cheaper as
calls):

1. sense (truth -> measurement): camera bearing (unit line of sight, two perpendicular Gaussian
   angle errors) and, inside ``range_max``, laser range (Gaussian, absolute + fractional sigma);
2. estimate: 6-state relative EKF (target minus craft, inertial; constant-velocity model with the
   craft's own commanded thrust and the on-board model of the differential gravity as known
   inputs, and a white-acceleration process noise);
3. guide: ZEM/ZEV feedback ``a = 6 ZEM / t_go^2 - 2 ZEV / t_go`` (Ebrahimi, Bahrami & Roshanian
   2008, Acta Astronautica 62, 556-562; Guo, Hawkins & Wie 2013, JGCD 36(3), 810-820) on the
   *estimated* relative state with the on-board differential gravity. Leg 1 flies to a gate on
   the estimated spin axis at a time-to-go fixed in advance (re-planned only when infeasible),
   arriving at the glideslope's speed there; leg 2 flies along the axis with the time-to-go from
   the estimated axial distance along an exponential glideslope ``v = v_close + k (D - L)``
   whose last ``L`` metres are flown at the commanded closing speed (Hablani, Tapper &
   Dana-Bashian 2002, JGCD 25(2), 248-260); guidance is off for the last ``t_coast`` seconds;
4. attitude: PD on the quaternion error to the reference (grappler axis = body +z along the
   estimated approach axis; Wie 2008, Space Vehicle Dynamics and Control, 2nd ed., sec. 7.3);
5. allocate the body wrench [F; L] to thrusters (the thrusters room's minimum-fuel LP through
   :func:`ejecta.core.thrusters.lp_box`, or pseudo-inverse + positive null vector), then PWM with
   a minimum impulse bit and error carry (as :func:`ejecta.thrusters.simulate.pwm_quantize`);
6. propagate the truth over the period piecewise between the thrusters' switch-off instants
   (pulses start together at the period start): attitude with constant angular acceleration per
   piece (gyroscopic term at the piece start), thrust velocity and displacement increments per
   piece with the current mass, rotated by the mid-period attitude, gravity constant over the
   period; mass by the mass flow of the open valves (Tsiolkovsky per piece for the Delta-v).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ejecta.core.thrusters import lp_box
from ejecta.mission.terminal_args import Approach, Chunk, LoopState, Thrusters

# status codes returned by run_chunk
RUNNING = 0
CONTACT = 1
EXHAUSTED = 2
MISS = 3

# indices of the float parameter vector ``prm``
P_DT = 0
P_C = 1  # effective exhaust speed Isp g0 [m/s]
P_TMIN = 2  # minimum pulse [s]
P_SIGB = 3
P_SIGR_ABS = 4
P_SIGR_FRAC = 5
P_RMAX = 6
P_SIGA = 7
P_THRSIG = 8
P_WATT = 9
P_ZATT = 10
P_DGATE = 11
P_DCONT = 12
P_VCLOSE = 13
P_T1 = 14  # absolute end of leg 1 [s]
P_T2 = 15  # planned contact [s] (reported; leg 2's time-to-go comes from the distance)
P_TCOAST = 16
P_MMIN = 17  # mass at which the propellant is exhausted [kg]
P_MISS = 18
P_ACAP = 19  # largest commanded acceleration [m/s^2]
P_ALLOC = 20  # 0: lp, 1: pinv_null
P_GD = 21  # 21:24 on-board model of the craft-minus-target gravity [m/s^2]
P_MU = 24  # > 0: point-mass differential gravity with this GM [m^3/s^2] (truth)
P_MU_EST = 25  # the on-board model's GM [m^3/s^2]
P_NAV = 26  # 26:29 the craft's own navigation error [m] (on-board absolute position - truth)
P_GSK = 29  # glideslope rate k [1/s] of leg 2 (0: constant closing speed)
P_VGATE = 30  # leg-1 arrival speed at the gate [m/s]
P_GSL = 31  # length of the constant-speed end of the glideslope [m]
P_NPRM = 32

# accumulators ``acc``
A_T = 0
A_DV = 1
A_PROP = 2
A_IMP = 3
A_LPFAIL = 4
A_STEPS = 5
A_DPREV = 6  # true axial distance at the previous period (leg 2), nan before
A_SAT = 7
A_N = 8

# contact output ``out``
O_T = 0
O_LAT = 1
O_CLOSE = 2
O_ALIGN = 3
O_SPIN = 4
O_R = 5  # 5:8 craft position, 8:11 craft velocity
O_DAX = 11
O_N = 12

HIST_COLS = 12  # t, rel_true (3), rel_est (3), mass, leg, |a_cmd|, att_err_rad, range_used


@njit(cache=True)
def quat_to_dcm(q: np.ndarray) -> np.ndarray:
    """C_NB (body -> inertial) of the scalar-first unit quaternion ``q``."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    c = np.empty((3, 3))
    c[0, 0] = 1 - 2 * (y * y + z * z)
    c[0, 1] = 2 * (x * y - w * z)
    c[0, 2] = 2 * (x * z + w * y)
    c[1, 0] = 2 * (x * y + w * z)
    c[1, 1] = 1 - 2 * (x * x + z * z)
    c[1, 2] = 2 * (y * z - w * x)
    c[2, 0] = 2 * (x * z - w * y)
    c[2, 1] = 2 * (y * z + w * x)
    c[2, 2] = 1 - 2 * (x * x + y * y)
    return c


@njit(cache=True)
def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    out[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3]
    out[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2]
    out[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1]
    out[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]
    return out


@njit(cache=True)
def _qexp(phi: np.ndarray) -> np.ndarray:
    """Quaternion of the body-frame rotation vector ``phi`` [rad]."""
    ang = np.sqrt(phi[0] ** 2 + phi[1] ** 2 + phi[2] ** 2)
    out = np.empty(4)
    out[0] = np.cos(0.5 * ang)
    s = 0.5 if ang < 1e-12 else np.sin(0.5 * ang) / ang
    out[1] = s * phi[0]
    out[2] = s * phi[1]
    out[3] = s * phi[2]
    return out


@njit(cache=True)
def _perp_pair(u: np.ndarray) -> tuple:
    """Two unit vectors completing ``u`` to a right-handed orthonormal triad."""
    ref = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(u, ref)
    e1 /= np.sqrt(_dot(e1, e1))
    e2 = np.cross(u, e1)
    return e1, e2


@njit(cache=True)
def _lp_warm(
    wn: np.ndarray, a_act: np.ndarray, c_lp: np.ndarray, ws: np.ndarray, wsi: np.ndarray
) -> tuple:
    """Re-use the last optimal LP basis for a new right-hand side.

    For ``min c.x  s.t.  A x = w, 0 <= x <= 1`` the reduced costs of a basis do not depend on
    ``w``: the basis of the last solve stays optimal as long as its basic values
    ``x_B = B^-1 (w - A_U 1)`` stay within their bounds (the saturation variable of the
    allocator's LP staying non-basic at 0 needs its reduced cost ``c_s - y.w >= 0``). The
    result is then the LP optimum itself (Chvatal 1983, ch. 10, sensitivity to the right-hand
    side). ``ws`` holds [valid, B^-1 (36), y (6)]; ``wsi`` the basic columns (6) and the
    at-upper flags (na). Returns (x, ok).
    """
    na = a_act.shape[1]
    x = np.zeros(na)
    if ws[0] == 0.0:
        return x, False
    # the saturation column (= w) must price out
    ys = 0.0
    for r in range(6):
        ys += ws[37 + r] * wn[r]
    if c_lp[na] - ys < 0.0:
        return x, False
    rhs = wn.copy()
    for j in range(na):
        if wsi[6 + j] == 1:
            x[j] = 1.0
            for r in range(6):
                rhs[r] -= a_act[r, j]
    for i in range(6):
        v = 0.0
        for r in range(6):
            v += ws[1 + 6 * i + r] * rhs[r]
        if v < -1e-12 or v > 1.0 + 1e-12:
            return x, False
        x[wsi[i]] = min(max(v, 0.0), 1.0)
    return x, True


@njit(cache=True)
def _lp_store(
    x: np.ndarray, a_act: np.ndarray, c_lp: np.ndarray, ws: np.ndarray, wsi: np.ndarray
) -> None:
    """Record the basis of an LP solution ``x`` (6 strictly interior columns) for
    :func:`_lp_warm`; a degenerate solution (fewer interior columns) is not recorded."""
    na = a_act.shape[1]
    ws[0] = 0.0
    cnt = 0
    for j in range(na):
        if 1e-9 < x[j] < 1.0 - 1e-9:
            if cnt == 6:
                return
            wsi[cnt] = j
            cnt += 1
    if cnt != 6:
        return
    B = np.empty((6, 6))
    for i in range(6):
        for r in range(6):
            B[r, i] = a_act[r, wsi[i]]
    if abs(np.linalg.det(B)) < 1e-12:
        return
    Binv = np.linalg.inv(B)
    for j in range(na):
        wsi[6 + j] = 1 if x[j] >= 1.0 - 1e-9 else 0
    for i in range(6):
        for r in range(6):
            ws[1 + 6 * i + r] = Binv[i, r]
    for r in range(6):
        y = 0.0
        for i in range(6):
            y += c_lp[wsi[i]] * Binv[i, r]
        ws[37 + r] = y
    ws[0] = 1.0


@njit(cache=True)
def allocate(
    wn: np.ndarray,
    a_act: np.ndarray,
    c_lp: np.ndarray,
    pinv: np.ndarray,
    nullv: np.ndarray,
    kind: int,
    ws: np.ndarray,
    wsi: np.ndarray,
) -> tuple:
    """Active thrust fractions in [0, 1] and delivered scale for the normalised wrench ``wn``.

    ``kind`` 0: the thrusters room's minimum-fuel LP with direction-preserving saturation (the
    formulation of :class:`ejecta.thrusters.LPAllocator`, solved by ``lp_box``, warm-started
    from the last optimal basis by :func:`_lp_warm`; a failed solve returns zero thrust and
    ``ok = False``); 1: pseudo-inverse plus the least positive null-vector shift, scaled down
    along the command when a thrust exceeds 1 (:class:`ejecta.thrusters.PinvNullAllocator`).
    ``ws`` (43,) / ``wsi`` (6 + na,) int64: the LP warm-start workspace (``ws[0] = 0``: empty).
    """
    na = a_act.shape[1]
    nrm = 0.0
    for r in range(6):
        nrm += wn[r] * wn[r]
    if nrm == 0.0:
        return np.zeros(na), 1.0, True
    if kind == 0:
        x, ok = _lp_warm(wn, a_act, c_lp, ws, wsi)
        if ok:
            return x, 1.0, True
        a_eq = np.empty((6, na + 1))
        for r in range(6):
            for j in range(na):
                a_eq[r, j] = a_act[r, j]
            a_eq[r, na] = wn[r]
        x, status = lp_box(c_lp, a_eq, wn, np.ones(na + 1), 50 * (na + 7))
        if status != 0:
            ws[0] = 0.0
            return np.zeros(na), 0.0, False
        if x[na] <= 1e-12:
            _lp_store(x[:na], a_act, c_lp, ws, wsi)
        else:
            ws[0] = 0.0
        return x[:na].copy(), 1.0 - x[na], True
    x = np.empty(na)
    for j in range(na):
        acc = 0.0
        for r in range(6):
            acc += pinv[j, r] * wn[r]
        x[j] = acc
    alpha = 0.0
    for j in range(na):
        alpha = max(alpha, -x[j] / nullv[j])
    peak = 0.0
    for j in range(na):
        x[j] += alpha * nullv[j]
        peak = max(peak, x[j])
    scale = 1.0
    if peak > 1.0:
        scale = 1.0 / peak
        x *= scale
    return x, scale, True


@njit(cache=True)
def pwm(on: np.ndarray, carry: np.ndarray, t_min: float, dt: float) -> None:
    """Minimum-impulse-bit PWM with error carry, in place (as ``pwm_quantize``)."""
    for i in range(on.shape[0]):
        want = on[i] + carry[i]
        out = min(max(want, 0.0), dt)
        if out < t_min:
            out = t_min if want >= 0.5 * t_min else 0.0
        if t_min > dt:
            out = 0.0
        carry[i] = min(max(want - out, -t_min), max(t_min, 0.0))
        on[i] = out


@njit(cache=True)
def _hermite(t: float, t0: float, t1: float, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """Cubic Hermite interpolant of a state (6,) known with its derivative at two times."""
    h = t1 - t0
    s = (t - t0) / h
    s2 = s * s
    s3 = s2 * s
    h00 = 2 * s3 - 3 * s2 + 1
    h10 = s3 - 2 * s2 + s
    h01 = -2 * s3 + 3 * s2
    h11 = s3 - s2
    d00 = 6 * s2 - 6 * s
    d10 = 3 * s2 - 4 * s + 1
    d01 = -6 * s2 + 6 * s
    d11 = 3 * s2 - 2 * s
    out = np.empty(6)
    for k in range(3):
        p0, v0, p1, v1 = x0[k], x0[3 + k], x1[k], x1[3 + k]
        out[k] = h00 * p0 + h10 * h * v0 + h01 * p1 + h11 * h * v1
        out[3 + k] = (d00 * p0 + d10 * h * v0 + d01 * p1 + d11 * h * v1) / h
    return out


@njit(cache=True)
def _hermite_acc(t: float, t0: float, t1: float, x0: np.ndarray, x1: np.ndarray) -> np.ndarray:
    """Second derivative (acceleration) of the Hermite interpolant of :func:`_hermite`."""
    h = t1 - t0
    s = (t - t0) / h
    e00 = 12 * s - 6
    e10 = 6 * s - 4
    e01 = -12 * s + 6
    e11 = 6 * s - 2
    out = np.empty(3)
    for k in range(3):
        out[k] = (e00 * x0[k] + e10 * h * x0[3 + k] + e01 * x1[k] + e11 * h * x1[3 + k]) / (h * h)
    return out


@njit(cache=True)
def _scalar_update(x: np.ndarray, P: np.ndarray, H: np.ndarray, z: float, R: float) -> None:
    """EKF scalar measurement update in place: ``K = P H / (H P H + R)``,
    ``P <- P - K (P H)^T`` (symmetric by construction); explicit loops (no BLAS calls)."""
    PH = np.empty(6)
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += P[i, j] * H[j]
        PH[i] = acc
    S = R
    for i in range(6):
        S += H[i] * PH[i]
    if S <= 0.0:
        return
    for i in range(6):
        x[i] += PH[i] * z / S
    for i in range(6):
        for j in range(6):
            P[i, j] -= PH[i] * PH[j] / S


@njit(cache=True)
def _predict_cov(P: np.ndarray, dt: float, sa2: float) -> None:
    """``P <- F P F^T + Q`` for the constant-velocity model, ``F = [[I, dt I], [0, I]]``,
    discrete white acceleration ``Q = sa2 [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]`` per axis."""
    # P = [[A, B], [B^T, D]] -> A + dt (B + B^T) + dt^2 D, B + dt D, D
    for i in range(3):
        for j in range(3):
            P[i, j] += dt * (P[i, 3 + j] + P[3 + i, j]) + dt * dt * P[3 + i, 3 + j]
    for i in range(3):
        for j in range(3):
            P[i, 3 + j] += dt * P[3 + i, 3 + j]
            P[3 + j, i] = P[i, 3 + j]
    q11 = sa2 * dt**4 / 4.0
    q12 = sa2 * dt**3 / 2.0
    q22 = sa2 * dt * dt
    for a in range(3):
        P[a, a] += q11
        P[a, 3 + a] += q12
        P[3 + a, a] += q12
        P[3 + a, 3 + a] += q22


@njit(cache=True)
def glide_tgo(dd: float, v_close: float, k: float, length: float) -> float:
    """Time [s] to fly ``dd`` [m] on the glideslope ``v = v_close + k max(0, D - length)``."""
    if dd <= length or k <= 0.0:
        return dd / v_close
    return length / v_close + np.log(1.0 + k * (dd - length) / v_close) / k


@njit(cache=True)
def pm_diff(mu: float, r_a: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Point-mass gravity at ``r_a`` minus that at ``r_b`` [m/s^2]."""
    na = np.sqrt(_dot(r_a, r_a))
    nb = np.sqrt(_dot(r_b, r_b))
    return -mu * (r_a / (na * na * na) - r_b / (nb * nb * nb))


@njit(cache=True)
def peak_accel(
    p: np.ndarray, u: np.ndarray, p_f: np.ndarray, u_f: np.ndarray, gd: np.ndarray, T: float
) -> float:
    """Peak commanded acceleration [m/s^2] of the open-loop ZEM/ZEV arc of duration ``T``
    (linear in time without gravity variation, so the peak is at an end)."""
    a0 = 0.0
    a1 = 0.0
    for k in range(3):
        zem = p_f[k] - (p[k] + u[k] * T + 0.5 * gd[k] * T * T)
        zev = u_f[k] - (u[k] + gd[k] * T)
        c0 = 6 * zem / T**2 - 2 * zev / T
        c1 = 6 * zev / T**2 - 12 * zem / T**3
        a0 += c0 * c0
        a1 += (c0 + c1 * T) ** 2
    return np.sqrt(max(a0, a1))


@njit(cache=True)
def _dot(a: np.ndarray, b: np.ndarray) -> float:
    out = 0.0
    for i in range(a.shape[0]):
        out += a[i] * b[i]
    return out


@njit(cache=True)
def _mv(C: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    for i in range(3):
        out[i] = C[i, 0] * x[0] + C[i, 1] * x[1] + C[i, 2] * x[2]
    return out


@njit(cache=True)
def _mtv(C: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.empty(3)
    for i in range(3):
        out[i] = C[0, i] * x[0] + C[1, i] * x[1] + C[2, i] * x[2]
    return out


@njit(cache=True)
def _sense_and_update(
    xe: np.ndarray,
    P: np.ndarray,
    rel_r: np.ndarray,
    meas_bias: np.ndarray,
    noise_k: np.ndarray,
    prm: np.ndarray,
) -> float:
    """Sense (truth -> measurement) and update the relative EKF ``xe`` / ``P`` in place: the
    camera bearing to the photocentre (two scalar updates on the axes perpendicular to the
    estimated line of sight) and, inside ``P_RMAX``, the laser range. Returns 1.0 when the
    range was used, else 0.0."""
    sig_b = max(prm[P_SIGB], 1e-9)
    rho = np.sqrt(_dot(rel_r, rel_r))
    los = rel_r + meas_bias
    u_t = los / np.sqrt(_dot(los, los))
    e1, e2 = _perp_pair(u_t)
    u_m = u_t + sig_b * (noise_k[0] * e1 + noise_k[1] * e2)
    u_m /= np.sqrt(_dot(u_m, u_m))
    rho_e = np.sqrt(_dot(xe[0:3], xe[0:3]))
    ue = xe[0:3] / rho_e
    f1, f2 = _perp_pair(ue)
    H = np.zeros(6)
    H[0:3] = f1 / rho_e
    _scalar_update(xe, P, H, _dot(f1, u_m), sig_b * sig_b)
    H[0:3] = f2 / rho_e
    _scalar_update(xe, P, H, _dot(f2, u_m), sig_b * sig_b)
    if not rho <= prm[P_RMAX]:
        return 0.0
    sr = np.sqrt(prm[P_SIGR_ABS] ** 2 + (prm[P_SIGR_FRAC] * rho) ** 2)
    rho_m = rho + sr * noise_k[2]
    sr = max(sr, 1e-9)
    rho_e = np.sqrt(_dot(xe[0:3], xe[0:3]))
    H[0:3] = xe[0:3] / rho_e
    _scalar_update(xe, P, H, rho_m - rho_e, sr * sr)
    return 1.0


@njit(cache=True)
def _differential_gravity(
    prm: np.ndarray, r: np.ndarray, r_tgt: np.ndarray, xe: np.ndarray, g_diff: np.ndarray
) -> tuple:
    """Craft-minus-target gravity of the period: (truth [m/s^2], on-board model [m/s^2]).

    With ``prm[P_MU] > 0`` the point-mass differences (truth at the true positions, the
    on-board model at the estimated ones, the craft's own navigation error ``P_NAV`` held);
    else the chunk's held field sample and the on-board ``P_GD``."""
    if prm[P_MU] > 0.0:
        r_ce = r + prm[P_NAV : P_NAV + 3]
        return pm_diff(prm[P_MU], r, r_tgt), pm_diff(prm[P_MU_EST], r_ce, r_ce + xe[0:3])
    return g_diff, prm[P_GD : P_GD + 3].copy()


@njit(cache=True)
def _guidance(
    t: float, xe: np.ndarray, gd_k: np.ndarray, axis_hat: np.ndarray, prm: np.ndarray
) -> tuple:
    """ZEM/ZEV command on the estimate: (a_cmd (3,) [m/s^2], leg 1.0 or 2.0).

    Leg 1 flies to the gate at the fixed time ``P_T1``; leg 2 takes its time-to-go from the
    estimated axial distance D beyond the contact plane (not a clock) along the glideslope
    v(D) = v_close + k max(0, D - L): the last L metres at the constant closing speed, beyond
    them an exponential approach (so t_go = L / v_close + ln(1 + k (D - L) / v_close) / k); an
    approach that is too fast is braked before the contact plane and a slow one is sped up.
    Guidance is off for the last ``P_TCOAST`` seconds; the command is capped at ``P_ACAP``."""
    t_coast = prm[P_TCOAST]
    p = -xe[0:3]
    u = -xe[3:6]
    leg = 1.0 if t < prm[P_T1] - t_coast else 2.0
    if leg == 1.0:
        tgo = prm[P_T1] - t
        d_aim = prm[P_DGATE]
        v_aim = prm[P_VGATE]
    else:
        d_ax_est = _dot(p, axis_hat)
        tgo = glide_tgo(d_ax_est - prm[P_DCONT], prm[P_VCLOSE], prm[P_GSK], prm[P_GSL])
        d_aim = prm[P_DCONT]
        v_aim = prm[P_VCLOSE]
    a_cmd = np.zeros(3)
    if tgo > t_coast:
        zem = axis_hat * d_aim - (p + u * tgo + 0.5 * gd_k * tgo * tgo)
        zev = -axis_hat * v_aim - (u + gd_k * tgo)
        a_cmd = 6.0 * zem / (tgo * tgo) - 2.0 * zev / tgo
        an = np.sqrt(_dot(a_cmd, a_cmd))
        if an > prm[P_ACAP]:
            a_cmd *= prm[P_ACAP] / an
    return a_cmd, leg


@njit(cache=True)
def _attitude_torque(
    q_ref_c: np.ndarray, q: np.ndarray, w: np.ndarray, J: np.ndarray, prm: np.ndarray
) -> tuple:
    """PD torque [N m] on the quaternion error to the reference (``q_ref_c`` its conjugate)
    plus the gyroscopic term: (l_B (3,), q_err (4,))."""
    wa = prm[P_WATT]
    za = prm[P_ZATT]
    qe = _qmul(q_ref_c, q)
    if qe[0] < 0.0:
        qe = -qe
    Jw = J * w
    l_B = -(J * (2.0 * za * wa * w + wa * wa * 2.0 * qe[1:])) + np.cross(w, Jw)
    return l_B, qe


@njit(cache=True, inline="always")
def _actuate(
    f_B: np.ndarray,
    l_B: np.ndarray,
    m: float,
    thr: Thrusters,
    st: LoopState,
    prm: np.ndarray,
) -> tuple:
    """Allocate the body wrench, PWM it, and close the valves when the tank runs dry:
    (on-times (n,) [s], exhausted). Counts failed allocations and saturations in ``st.acc``."""
    dt = prm[P_DT]
    acc = st.acc
    act_idx, f_true = thr.act_idx, thr.f_true  # read once: each tuple read is a reference count
    n = thr.W.shape[1]
    wn = np.empty(6)
    wn[0:3] = f_B / thr.wscale[0:3]
    wn[3:6] = l_B / thr.wscale[3:6]
    x, scale, ok = allocate(
        wn, thr.a_act, thr.c_lp, thr.pinv, thr.nullv, int(prm[P_ALLOC]), st.ws, st.wsi
    )
    if not ok:
        acc[A_LPFAIL] += 1.0
    if scale < 1.0 - 1e-9:
        acc[A_SAT] += 1.0
    on = np.zeros(n)
    for j in range(act_idx.shape[0]):
        on[act_idx[j]] = min(max(x[j], 0.0), 1.0) * dt
    pwm(on, st.carry, prm[P_TMIN], dt)
    # propellant limit: the valves close when the tank is empty
    flow = 0.0
    for i in range(n):
        flow += f_true[i] * on[i]
    need = flow / prm[P_C]
    if m - need < prm[P_MMIN]:
        frac = max(m - prm[P_MMIN], 0.0) / need
        for i in range(n):
            on[i] *= frac
        return on, True
    return on, False


@njit(cache=True, inline="always")
def _ekf_predict(
    xe: np.ndarray,
    P: np.ndarray,
    on: np.ndarray,
    C: np.ndarray,
    m: float,
    gd_k: np.ndarray,
    thr: Thrusters,
    prm: np.ndarray,
) -> None:
    """EKF prediction over the period in place, the craft's commanded (nominal) thrust and the
    on-board differential gravity as known inputs; process noise from ``P_SIGA`` plus
    ``P_THRSIG`` of the thrust acceleration."""
    dt = prm[P_DT]
    W, f_nom = thr.W, thr.f_nom
    dv_k = np.zeros(3)
    dr_k = np.zeros(3)
    for i in range(W.shape[1]):
        if on[i] > 0.0:
            fi = f_nom[i] * on[i] / m
            for a in range(3):
                dv_k[a] += W[a, i] * fi
                dr_k[a] += W[a, i] * fi * (dt - 0.5 * on[i])
    dv_k = _mv(C, dv_k)
    dr_k = _mv(C, dr_k)
    for a in range(3):
        gda = gd_k[a]
        xe[a] += xe[3 + a] * dt - dr_k[a] - 0.5 * gda * dt * dt
        xe[3 + a] -= dv_k[a] + gda * dt
    thr_acc = np.sqrt(_dot(dv_k, dv_k)) / dt
    sa2 = prm[P_SIGA] ** 2 + (prm[P_THRSIG] * thr_acc) ** 2
    _predict_cov(P, dt, sa2)


@njit(cache=True, inline="always")
def _fly_period(
    y: np.ndarray,
    on: np.ndarray,
    thr: Thrusters,
    J: np.ndarray,
    a_g: np.ndarray,
    acc: np.ndarray,
    prm: np.ndarray,
) -> None:
    """Propagate the truth ``y`` over one period in place (module docstring, item 6).

    Pieces between the switch-off instants (pulses start together at the period start):
    attitude with constant angular acceleration per piece, body-frame velocity / displacement
    increments per piece with the current mass (Tsiolkovsky per piece into ``acc``); the
    translation increment is rotated by the mid-period attitude; ``a_g`` (3,) the gravity
    [m/s^2], constant over the period."""
    dt = prm[P_DT]
    c_ex = prm[P_C]
    f_true, W = thr.f_true, thr.W
    n = on.shape[0]
    r = y[0:3].copy()
    v = y[3:6].copy()
    q = y[6:10].copy()
    w = y[10:13].copy()
    m = y[13]
    times = np.sort(on)
    ta = 0.0
    dvb0 = 0.0
    dvb1 = 0.0
    dvb2 = 0.0
    drb0 = 0.0
    drb1 = 0.0
    drb2 = 0.0
    q0 = q.copy()
    for s in range(n + 1):
        tb = times[s] if s < n else dt
        h = tb - ta
        if h <= 0.0:
            continue
        # the open thrusters' wrench and the attitude over the piece, written out here: a
        # helper call per piece costs about 5% of the kernel (measured)
        mid = 0.5 * (ta + tb)
        fb0 = 0.0
        fb1 = 0.0
        fb2 = 0.0
        lb0 = 0.0
        lb1 = 0.0
        lb2 = 0.0
        fsum = 0.0
        for i in range(n):
            if on[i] > mid:
                fi = f_true[i]
                fsum += fi
                fb0 += W[0, i] * fi
                fb1 += W[1, i] * fi
                fb2 += W[2, i] * fi
                lb0 += W[3, i] * fi
                lb1 += W[4, i] * fi
                lb2 += W[5, i] * fi
        h0 = J[0] * w[0]
        h1 = J[1] * w[1]
        h2 = J[2] * w[2]
        al0 = (lb0 - (w[1] * h2 - w[2] * h1)) / J[0]
        al1 = (lb1 - (w[2] * h0 - w[0] * h2)) / J[1]
        al2 = (lb2 - (w[0] * h1 - w[1] * h0)) / J[2]
        phi = np.empty(3)
        phi[0] = h * (w[0] + 0.5 * h * al0)
        phi[1] = h * (w[1] + 0.5 * h * al1)
        phi[2] = h * (w[2] + 0.5 * h * al2)
        q = _qmul(q, _qexp(phi))
        w[0] += h * al0
        w[1] += h * al1
        w[2] += h * al2
        if fsum > 0.0:
            rest = dt - tb
            k1 = h / m
            k2 = h * (rest + 0.5 * h) / m
            dvb0 += fb0 * k1
            dvb1 += fb1 * k1
            dvb2 += fb2 * k1
            drb0 += fb0 * k2
            drb1 += fb1 * k2
            drb2 += fb2 * k2
            dm = fsum * h / c_ex
            acc[A_DV] += c_ex * np.log(m / (m - dm))
            acc[A_PROP] += dm
            acc[A_IMP] += fsum * h
            m -= dm
        ta = tb
    q /= np.sqrt(_dot(q, q))
    qm = q0 + q
    qm /= np.sqrt(_dot(qm, qm))
    Cm = quat_to_dcm(qm)
    for i in range(3):
        dvn = Cm[i, 0] * dvb0 + Cm[i, 1] * dvb1 + Cm[i, 2] * dvb2
        drn = Cm[i, 0] * drb0 + Cm[i, 1] * drb1 + Cm[i, 2] * drb2
        r[i] += v[i] * dt + 0.5 * a_g[i] * dt * dt + drn
        v[i] += a_g[i] * dt + dvn
    y[0:3] = r
    y[3:6] = v
    y[6:10] = q
    y[10:13] = w
    y[13] = m


@njit(cache=True)
def _record(
    hist: np.ndarray,
    k: int,
    t: float,
    rel_r: np.ndarray,
    rel_est: tuple,
    m: float,
    leg: float,
    a_cmd: np.ndarray,
    qe: np.ndarray,
    ranged: float,
) -> None:
    """History row ``k`` (see ``HIST_COLS``)."""
    hist[k, 0] = t
    hist[k, 1:4] = rel_r
    hist[k, 4] = rel_est[0]
    hist[k, 5] = rel_est[1]
    hist[k, 6] = rel_est[2]
    hist[k, 7] = m
    hist[k, 8] = leg
    hist[k, 9] = np.sqrt(_dot(a_cmd, a_cmd))
    hist[k, 10] = 2.0 * np.arccos(min(1.0, abs(qe[0])))
    hist[k, 11] = ranged


@njit(cache=True)
def _contact_check(
    st: LoopState,
    ch: Chunk,
    app: Approach,
    prm: np.ndarray,
    t: float,
    rel_r: np.ndarray,
    rel_v: np.ndarray,
    tgt: np.ndarray,
) -> int:
    """Leg 2, judged by truth: has the craft crossed the contact plane during the period that
    started at ``t`` (``rel_r`` / ``rel_v`` / ``tgt`` at its start, ``st.y`` at its end)?

    On a crossing the contact state is interpolated into ``st.out`` and CONTACT (or MISS beyond
    ``P_MISS``) returned; RUNNING otherwise (the axial distance kept in ``A_DPREV``)."""
    dt = prm[P_DT]
    y, acc, out = st.y, st.acc, st.out
    r = y[0:3]
    v = y[3:6]
    q = y[6:10]
    tgt_n = _hermite(t + dt, ch.tc0, ch.tc1, ch.tg0, ch.tg1)
    rel_n = tgt_n[0:3] - r
    reln_v = tgt_n[3:6] - v
    zb = np.ascontiguousarray(quat_to_dcm(q)[:, 2])
    d_now = _dot(rel_n, zb)
    d_prev = acc[A_DPREV]
    if np.isnan(d_prev):
        d_prev = _dot(rel_r, zb)
        if d_prev <= prm[P_DCONT]:
            out[O_T] = t
            out[O_DAX] = d_prev
            return MISS
    if not d_now <= prm[P_DCONT]:
        acc[A_DPREV] = d_now
        return RUNNING
    f = (d_prev - prm[P_DCONT]) / max(d_prev - d_now, 1e-300)
    f = min(max(f, 0.0), 1.0)
    rc = rel_r + f * (rel_n - rel_r)
    vc = rel_v + f * (reln_v - rel_v)
    ax = _dot(rc, zb)
    lat = rc - ax * zb
    out[O_T] = t + f * dt
    out[O_LAT] = np.sqrt(_dot(lat, lat))
    out[O_CLOSE] = -(_dot(vc, zb))
    out[O_ALIGN] = np.arccos(min(1.0, abs(_dot(zb, app.spin_true))))
    w_N = _mv(quat_to_dcm(q), y[10:13])
    out[O_SPIN] = abs(_dot(app.spin_vec - w_N, zb))
    out[O_R : O_R + 3] = tgt[0:3] + f * (tgt_n[0:3] - tgt[0:3]) - rc
    out[O_R + 3 : O_R + 6] = tgt[3:6] + f * (tgt_n[3:6] - tgt[3:6]) - vc
    out[O_DAX] = ax
    if out[O_LAT] > prm[P_MISS]:
        return MISS
    return CONTACT


@njit(cache=True)
def run_chunk(st: tuple, ch: tuple, thr: tuple, app: tuple, prm: np.ndarray) -> int:
    """Advance the closed loop by up to ``n_steps`` control periods (module docstring).

    The bundles of :mod:`ejecta.mission.terminal_args` arrive as plain tuples in their fields'
    order (``tuple(bundle)``) and are named here: numba types a plain tuple argument from its
    fast C fingerprint, a named tuple in Python (about 0.2 us per field and call, 48 calls per
    run). ``st`` (:class:`~ejecta.mission.terminal_args.LoopState`) is updated in place: the
    craft truth, the relative estimate, the accumulators and the contact state; ``ch``
    (:class:`~ejecta.mission.terminal_args.Chunk`) the chunk's target truth, held gravity, noise
    and history rows (written in place); ``thr`` (:class:`~ejecta.mission.terminal_args.Thrusters`)
    the thrusters and allocator; ``app`` (:class:`~ejecta.mission.terminal_args.Approach`) the
    run's fixed geometry; ``prm`` the float parameters (``P_*``). Returns a status code
    (RUNNING, CONTACT, EXHAUSTED, MISS).
    """
    return _run_chunk(LoopState(*st), Chunk(*ch), Thrusters(*thr), Approach(*app), prm)


@njit(cache=True)
def _run_chunk(st: LoopState, ch: Chunk, thr: Thrusters, app: Approach, prm: np.ndarray) -> int:
    """The loop of :func:`run_chunk` over the control periods of one chunk: sense and update,
    guide, attitude, actuate, predict, fly the truth, record, check for contact. The target's
    own acceleration comes from its truth interpolant; the craft-minus-target gravity from
    :func:`_differential_gravity`."""
    dt = prm[P_DT]
    # read the bundles' arrays once (each read of a tuple field is a reference count)
    y, xe, P, acc, out = st.y, st.xe, st.P, st.acc, st.out
    noise, hist, g_diff = ch.noise, ch.hist, ch.g_diff
    J, axis_hat, meas_bias = app.J, app.axis_hat, app.meas_bias
    q_ref_c = app.q_ref.copy()
    q_ref_c[1:] = -q_ref_c[1:]
    for k in range(ch.n_steps):
        t = acc[A_T]
        # views of the state at the period start (y changes only in _fly_period)
        r = y[0:3]
        q = y[6:10]
        m = y[13]
        tgt = _hermite(t, ch.tc0, ch.tc1, ch.tg0, ch.tg1)
        a_tg = _hermite_acc(t + 0.5 * dt, ch.tc0, ch.tc1, ch.tg0, ch.tg1)
        rel_r = tgt[0:3] - r
        rel_v = tgt[3:6] - y[3:6]
        ranged = _sense_and_update(xe, P, rel_r, meas_bias, noise[k], prm)
        rel_est = (xe[0], xe[1], xe[2])
        g_diff_k, gd_k = _differential_gravity(prm, r, tgt[0:3], xe, g_diff)
        a_cmd, leg = _guidance(t, xe, gd_k, axis_hat, prm)
        C = quat_to_dcm(q)
        f_B = m * _mtv(C, a_cmd)
        l_B, qe = _attitude_torque(q_ref_c, q, y[10:13], J, prm)
        on, exhausted = _actuate(f_B, l_B, m, thr, st, prm)
        _ekf_predict(xe, P, on, C, m, gd_k, thr, prm)
        _fly_period(y, on, thr, J, g_diff_k + a_tg, acc, prm)
        acc[A_T] = t + dt
        acc[A_STEPS] += 1.0
        if hist.shape[0] > k:  # recorded
            _record(hist, k, t, rel_r, rel_est, y[13], leg, a_cmd, qe, ranged)
        if leg == 2.0:
            status = _contact_check(st, ch, app, prm, t, rel_r, rel_v, tgt)
            if status != RUNNING:
                return status
        if exhausted:
            out[O_T] = t + dt
            return EXHAUSTED
    return RUNNING

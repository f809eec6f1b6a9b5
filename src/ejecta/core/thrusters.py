"""Thruster-set kernels: exact command-ball radii of the attainable (zonotope) set.

The thrusts ``x_i in [0, 1]`` (fractions of a reference maximum) map to the normalised wrench
``w = A x`` with columns ``a_i = (F_i / F_ref) [u_i ; (r_i x u_i) / R]``. The attainable set is the
zonotope ``Z = sum_i [0, a_i]``. Its facets are parallel to hyperplanes spanned by 5 linearly
independent columns (Durham 1993, JGCD 16(2) 330-336, the attainable moment set; Bodson 2002), so
the radius of the largest origin-centred ball inside ``Z`` is

    r = min over 5-subsets S of rank 5, sign s, of  h(s n_S),   h(n) = sum_i max(0, n . a_i)

where ``n_S`` is the unit normal of the hyperplane through the columns of ``S``. Removing column j
(a failed thruster) only removes its term from ``h``, so every single-failure radius comes out of
the same pass. Any extra unit direction only adds a value ``>= r``, so a numerically doubtful
subset is harmless to include; only the true facet normals must not be skipped.

Plain float64 arrays, no classes, no units.
"""

from __future__ import annotations

from itertools import combinations

import numpy as np
from numba import njit, prange

# Below this |n_S| / prod |a_i| a 5-subset is treated as rank-deficient (no facet).
_DEGENERATE = 1e-10
# Value of the "k-th largest projection" when fewer than k columns are off the hyperplane.
_NO_COLUMN = -2.0

_SUBSET_CACHE: dict[tuple[int, int], np.ndarray] = {}


def subsets(n: int, k: int = 5) -> np.ndarray:
    """All k-subsets of range(n) as an (C(n,k), k) int64 array (cached)."""
    key = (n, k)
    if key not in _SUBSET_CACHE:
        if n < k:
            _SUBSET_CACHE[key] = np.zeros((0, k), dtype=np.int64)
        else:
            _SUBSET_CACHE[key] = np.array(list(combinations(range(n), k)), dtype=np.int64)
    return _SUBSET_CACHE[key]


@njit(cache=True)
def _normal_of(A: np.ndarray, s: np.ndarray, out: np.ndarray) -> bool:
    """Unit normal of the hyperplane through columns ``A[:, s]`` (6x5), sign arbitrary.

    Modified Gram-Schmidt with one re-orthogonalisation pass, then the residual of the basis
    vector e_k least covered by the 5 columns. Returns False when a column is (numerically) in
    the span of the previous ones (relative residual < 1e-10): the subset spans no hyperplane.
    """
    q = np.empty((5, 6))
    v = np.empty(6)
    for c in range(5):
        n0 = 0.0
        for r in range(6):
            v[r] = A[r, s[c]]
            n0 += v[r] * v[r]
        if n0 == 0.0:
            return False
        for _ in range(2):
            for k in range(c):
                d = 0.0
                for r in range(6):
                    d += q[k, r] * v[r]
                for r in range(6):
                    v[r] -= d * q[k, r]
        nv = 0.0
        for r in range(6):
            nv += v[r] * v[r]
        if nv < _DEGENERATE * _DEGENERATE * n0:
            return False
        nv = np.sqrt(nv)
        for r in range(6):
            q[c, r] = v[r] / nv
    kbest = 0
    cover_best = 2.0
    for k in range(6):
        cov = 0.0
        for c in range(5):
            cov += q[c, k] * q[c, k]
        if cov < cover_best:
            cover_best = cov
            kbest = k
    for r in range(6):
        out[r] = 0.0
    out[kbest] = 1.0
    for _ in range(2):
        for c in range(5):
            d = out @ q[c]
            for r in range(6):
                out[r] -= d * q[c, r]
    nrm = np.sqrt(np.sum(out * out))
    for r in range(6):
        out[r] /= nrm
    return True


@njit(cache=True, inline="always")
def _facet_support(
    A: np.ndarray, s: np.ndarray, nvec: np.ndarray, on: np.ndarray, p: np.ndarray
) -> tuple[float, float, float, float, float, float]:
    """Support of the columns off facet ``s`` (5 indices) along its normal ``nvec`` (6,).

    Marks the facet's columns in ``on`` (N,), writes each column's projection ``p[i] = n . A_i``
    (0 on the facet) and returns ``(h+, h-, b1+, b2+, b1-, b2-)``: the sums of the positive
    projections and of the magnitudes of the negative ones (the command-ball extents on the two
    sides of the facet), and the largest and second-largest projection on each side
    (``_NO_COLUMN`` where there is none). Inlined, so a caller that drops the last four pays
    nothing for them.
    """
    N = A.shape[1]
    for i in range(N):
        on[i] = False
    for c in range(5):
        on[s[c]] = True
    hp = 0.0
    hm = 0.0
    b1p = _NO_COLUMN
    b2p = _NO_COLUMN
    b1m = _NO_COLUMN
    b2m = _NO_COLUMN
    for i in range(N):
        if on[i]:
            p[i] = 0.0
            continue
        v = 0.0
        for r in range(6):
            v += nvec[r] * A[r, i]
        p[i] = v
        if v > 0.0:
            hp += v
        else:
            hm -= v
        if v > b1p:
            b2p = b1p
            b1p = v
        elif v > b2p:
            b2p = v
        if -v > b1m:
            b2m = b1m
            b1m = -v
        elif -v > b2m:
            b2m = -v
    return hp, hm, b1p, b2p, b1m, b2m


@njit(cache=True)
def radius_stats(A: np.ndarray, subs: np.ndarray) -> tuple:
    """Exact nominal and single-failure command-ball radii of ``Z = A [0,1]^N``.

    Parameters
    ----------
    A : (6, N) float64
        Normalised wrench columns (force in units of F_ref, torque in F_ref R).
    subs : (S, 5) int64
        All 5-subsets of range(N) (from :func:`subsets`).

    Returns
    -------
    r_nom : float
        Radius of the largest origin-centred ball inside Z (0 if not positively spanning).
    r_fail : (N,) float64
        The same with column j removed, for each j.
    margin1, margin2 : float
        min over facet hyperplanes and sides of the largest / second-largest signed projection of
        the off-hyperplane columns. ``margin1 > 0`` iff positive spanning and ``margin2 > 0`` iff
        positive 2-spanning (single-failure tolerance, Marcus 1984); negative values measure how
        far a layout is from it, which the design search uses as a graded penalty.
    """
    N = A.shape[1]
    S = subs.shape[0]
    nvec = np.empty(6)
    p = np.empty(N)
    on = np.zeros(N, dtype=np.bool_)
    r_nom = np.inf
    r_fail = np.full(N, np.inf)
    margin1 = np.inf
    margin2 = np.inf
    for si in range(S):
        s = subs[si]
        if not _normal_of(A, s, nvec):
            continue
        hp, hm, b1p, b2p, b1m, b2m = _facet_support(A, s, nvec, on, p)
        r_nom = min(r_nom, hp, hm)
        margin1 = min(margin1, b1p, b1m)
        margin2 = min(margin2, b2p, b2m)
        for j in range(N):
            if on[j]:
                continue
            v = p[j]
            rj = min(hp - max(v, 0.0), hm - max(-v, 0.0))
            if rj < r_fail[j]:
                r_fail[j] = rj
    # No facet at all means rank < 5: nothing is attainable in some directions.
    if r_nom == np.inf:
        r_nom = 0.0
    if margin1 == np.inf:
        margin1 = _NO_COLUMN
        margin2 = _NO_COLUMN
    for j in range(N):
        if r_fail[j] == np.inf:
            r_fail[j] = 0.0
        r_fail[j] = max(r_fail[j], 0.0)
    return max(r_nom, 0.0), r_fail, margin1, margin2


@njit(cache=True, parallel=True)
def radius_stats_batch(As: np.ndarray, subs: np.ndarray) -> tuple:
    """:func:`radius_stats` over a population ``As`` (P, 6, N) -> (P,), (P, N), (P,), (P,)."""
    P = As.shape[0]
    N = As.shape[2]
    r_nom = np.empty(P)
    r_fail = np.empty((P, N))
    m1 = np.empty(P)
    m2 = np.empty(P)
    for k in prange(P):
        a, b, c, d = radius_stats(As[k], subs)
        r_nom[k] = a
        r_fail[k, :] = b
        m1[k] = c
        m2[k] = d
    return r_nom, r_fail, m1, m2


@njit(cache=True)
def layout_columns(
    pos: np.ndarray, dirs: np.ndarray, fmax: np.ndarray, f_ref: float, radius: float
) -> np.ndarray:
    """Normalised wrench columns (6, N): ``(F_i/F_ref) [u_i ; (r_i x u_i)/R]``."""
    N = pos.shape[0]
    A = np.empty((6, N))
    for i in range(N):
        ux, uy, uz = dirs[i, 0], dirs[i, 1], dirs[i, 2]
        rx, ry, rz = pos[i, 0], pos[i, 1], pos[i, 2]
        k = fmax[i] / f_ref
        A[0, i] = k * ux
        A[1, i] = k * uy
        A[2, i] = k * uz
        A[3, i] = k * (ry * uz - rz * uy) / radius
        A[4, i] = k * (rz * ux - rx * uz) / radius
        A[5, i] = k * (rx * uy - ry * ux) / radius
    return A


@njit(cache=True)
def failure_terms(A: np.ndarray, subs: np.ndarray, objective: int) -> np.ndarray:
    """Every candidate value whose minimum is the (failure) command-ball radius.

    ``objective = 0``: terms ``h_{-j}(s n_S)`` for facet S, side s and failed column j not in S
    (shape (S, 2, N); ``inf`` where j is in S or S is degenerate); the worst single-failure radius
    is their minimum. ``objective = 1``: the nominal terms ``h(s n_S)`` in ``[:, :, 0]`` (others
    ``inf``). Each term is a smooth function of the layout away from degeneracy, which the design
    search's sequential linear programming uses (minimax by linearised active terms).
    """
    N = A.shape[1]
    S = subs.shape[0]
    out = np.full((S, 2, N), np.inf)
    nvec = np.empty(6)
    p = np.empty(N)
    on = np.zeros(N, dtype=np.bool_)
    for si in range(S):
        s = subs[si]
        if not _normal_of(A, s, nvec):
            continue
        hp, hm, _, _, _, _ = _facet_support(A, s, nvec, on, p)
        if objective == 1:
            out[si, 0, 0] = min(hp, hm)
            out[si, 1, 0] = max(hp, hm)
            continue
        for j in range(N):
            if on[j]:
                continue
            # Sides in canonical (sorted) order: the normal's sign is arbitrary, and a sign
            # flip between neighbouring layouts must not swap terms under finite differences.
            ta = hp - max(p[j], 0.0)
            tb = hm - max(-p[j], 0.0)
            out[si, 0, j] = min(ta, tb)
            out[si, 1, j] = max(ta, tb)
    return out


@njit(cache=True, parallel=True)
def failure_terms_batch(As: np.ndarray, subs: np.ndarray, objective: int) -> np.ndarray:
    """:func:`failure_terms` over a batch ``As`` (P, 6, N) -> (P, S*2*N) flattened terms."""
    P = As.shape[0]
    N = As.shape[2]
    S = subs.shape[0]
    out = np.empty((P, S * 2 * N))
    for k in prange(P):
        out[k, :] = failure_terms(As[k], subs, objective).ravel()
    return out


# ---------------------------------------------------------------------- 6-DOF rigid body
# State y (16,): r_N (3) [m], v_N (3) [m/s], q_NB (4, scalar first, body -> inertial),
# w_B (3) [rad/s], h_w_B (3) wheel momentum [N m s].


@njit(cache=True)
def _quat_to_dcm(q: np.ndarray) -> np.ndarray:
    w, x, y, z = q[0], q[1], q[2], q[3]
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@njit(cache=True)
def _rb_deriv(
    y: np.ndarray,
    f_B: np.ndarray,
    l_B: np.ndarray,
    tau_w: np.ndarray,
    mass: float,
    J: np.ndarray,
    Jinv: np.ndarray,
) -> np.ndarray:
    """Euler's rigid-body equations with a wheel cluster (Hughes 1986, Spacecraft Attitude
    Dynamics, eq. for gyrostats): J dw/dt = L - tau_w - w x (J w + h_w), dh_w/dt = tau_w."""
    d = np.empty(16)
    q = y[6:10]
    C = _quat_to_dcm(q)
    a = C @ f_B / mass
    d[0:3] = y[3:6]
    d[3:6] = a
    w = y[10:13]
    d[6] = -0.5 * (q[1] * w[0] + q[2] * w[1] + q[3] * w[2])
    d[7] = 0.5 * (q[0] * w[0] + q[2] * w[2] - q[3] * w[1])
    d[8] = 0.5 * (q[0] * w[1] + q[3] * w[0] - q[1] * w[2])
    d[9] = 0.5 * (q[0] * w[2] + q[1] * w[1] - q[2] * w[0])
    H = J @ w + y[13:16]
    gyro = np.array(
        [w[1] * H[2] - w[2] * H[1], w[2] * H[0] - w[0] * H[2], w[0] * H[1] - w[1] * H[0]]
    )
    d[10:13] = Jinv @ (l_B - tau_w - gyro)
    d[13:16] = tau_w
    return d


@njit(cache=True)
def pwm_period(
    y: np.ndarray,
    on_time: np.ndarray,
    W: np.ndarray,
    thrust: np.ndarray,
    dt: float,
    tau_w: np.ndarray,
    mass: float,
    J: np.ndarray,
    Jinv: np.ndarray,
    max_step: float,
) -> np.ndarray:
    """Advance the 6-DOF state over one PWM period with exact switching instants.

    Thruster i fires at ``thrust[i]`` [N] during ``[0, on_time[i]]`` of the period ``dt`` [s]
    (pulses start together, the usual PWM convention); the wrench is piecewise constant between
    switching times, each piece integrated by classical RK4 with steps <= ``max_step`` [s].
    ``W`` (6, N) is the wrench matrix [u; r x u]. Returns the new state (16,), quaternion
    renormalised.
    """
    n = on_time.shape[0]
    times = np.empty(n + 2)
    times[0] = 0.0
    for i in range(n):
        times[i + 1] = min(max(on_time[i], 0.0), dt)
    times[n + 1] = dt
    times = np.sort(times)
    x = y.copy()
    for k in range(n + 1):
        t_a = times[k]
        t_b = times[k + 1]
        span = t_b - t_a
        if span <= 0.0:
            continue
        mid = 0.5 * (t_a + t_b)
        wr = np.zeros(6)
        for i in range(n):
            if on_time[i] > mid:
                for r in range(6):
                    wr[r] += W[r, i] * thrust[i]
        f_B = wr[0:3].copy()
        l_B = wr[3:6].copy()
        m = int(np.ceil(span / max_step))
        h = span / m
        for _ in range(m):
            k1 = _rb_deriv(x, f_B, l_B, tau_w, mass, J, Jinv)
            k2 = _rb_deriv(x + 0.5 * h * k1, f_B, l_B, tau_w, mass, J, Jinv)
            k3 = _rb_deriv(x + 0.5 * h * k2, f_B, l_B, tau_w, mass, J, Jinv)
            k4 = _rb_deriv(x + h * k3, f_B, l_B, tau_w, mass, J, Jinv)
            x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        qn = np.sqrt(np.sum(x[6:10] * x[6:10]))
        x[6:10] = x[6:10] / qn
    return x


# ---------------------------------------------------------------------- small box-bounded LP
@njit(cache=True)
def _basic_values(
    M: np.ndarray,
    rhs: np.ndarray,
    Binv: np.ndarray,
    is_basic: np.ndarray,
    at_upper: np.ndarray,
    upper: np.ndarray,
) -> np.ndarray:
    r = rhs.copy()
    for j in range(M.shape[1]):
        if not is_basic[j] and at_upper[j]:
            for i in range(M.shape[0]):
                r[i] -= M[i, j] * upper[j]
    return Binv @ r


@njit(cache=True)
def lp_box(c: np.ndarray, A: np.ndarray, b: np.ndarray, ub: np.ndarray, max_iter: int) -> tuple:
    """``min c.x  s.t.  A x = b, 0 <= x <= ub`` by a two-phase bounded-variable revised simplex.

    Dense, for the tiny allocation LPs (6 rows, ~10-20 columns) solved every control period,
    where a scipy HiGHS call costs milliseconds of overhead. Nonbasic variables sit at a bound and
    the ratio test includes bound flips (the upper-bounding technique, Chvatal 1983, Linear
    Programming, ch. 8). Dantzig pricing, switching to Bland's rule after ``max_iter // 2``
    iterations against cycling. Phase 1 minimises the sum of artificial variables.

    Returns
    -------
    x : (n,) ndarray
    status : int
        0 optimal, 1 infeasible, 2 iteration limit or unbounded.
    """
    m, n = A.shape
    ntot = n + m
    M = np.zeros((m, ntot))
    rhs = b.copy()
    for i in range(m):
        sg = 1.0 if rhs[i] >= 0.0 else -1.0
        for j in range(n):
            M[i, j] = sg * A[i, j]
        rhs[i] *= sg
        M[i, n + i] = 1.0
    upper = np.empty(ntot)
    upper[:n] = ub
    upper[n:] = np.inf
    scale = 1.0
    for i in range(m):
        scale = max(scale, abs(rhs[i]))
    basis = np.arange(n, ntot)
    is_basic = np.zeros(ntot, dtype=np.bool_)
    is_basic[n:] = True
    at_upper = np.zeros(ntot, dtype=np.bool_)
    Binv = np.eye(m)
    cost = np.zeros(ntot)
    it = 0
    for phase in range(2):
        if phase == 0:
            cost[n:] = 1.0
        else:
            xB = _basic_values(M, rhs, Binv, is_basic, at_upper, upper)
            art = 0.0
            for i in range(m):
                if basis[i] >= n:
                    art += xB[i]
            if art > 1e-9 * scale:
                return np.zeros(n), 1
            cost[:n] = c
            cost[n:] = 0.0
            # Artificials may no longer move off zero.
            for k in range(n, ntot):
                upper[k] = 0.0
        optimal = False
        while it < max_iter:
            it += 1
            xB = _basic_values(M, rhs, Binv, is_basic, at_upper, upper)
            cB = np.empty(m)
            for i in range(m):
                cB[i] = cost[basis[i]]
            y = cB @ Binv
            enter = -1
            best = 0.0
            bland = it > max_iter // 2
            for j in range(ntot):
                if is_basic[j] or upper[j] <= 0.0:
                    continue
                d = cost[j]
                for i in range(m):
                    d -= y[i] * M[i, j]
                viol = d if at_upper[j] else -d
                if viol > 1e-11:
                    if bland:
                        enter = j
                        break
                    if viol > best:
                        best = viol
                        enter = j
            if enter < 0:
                optimal = True
                break
            alpha = Binv @ np.ascontiguousarray(M[:, enter])
            # The entering variable rises from 0 (sgn = +1) or falls from its upper bound (-1);
            # basic variables then move by -sgn * alpha * t.
            sgn = -1.0 if at_upper[enter] else 1.0
            t_max = upper[enter]
            leave = -1
            leave_to_upper = False
            for i in range(m):
                di = -sgn * alpha[i]
                if di < -1e-12:
                    t = max(xB[i], 0.0) / -di
                    if t < t_max:
                        t_max, leave, leave_to_upper = t, i, False
                elif di > 1e-12:
                    ubi = upper[basis[i]]
                    if ubi < np.inf:
                        t = max(ubi - xB[i], 0.0) / di
                        if t < t_max:
                            t_max, leave, leave_to_upper = t, i, True
            if t_max == np.inf:
                return np.zeros(n), 2
            if leave < 0:
                at_upper[enter] = not at_upper[enter]
                continue
            out_var = basis[leave]
            row = Binv[leave, :] / alpha[leave]
            for i in range(m):
                if i != leave:
                    Binv[i, :] -= alpha[i] * row
            Binv[leave, :] = row
            is_basic[out_var] = False
            at_upper[out_var] = leave_to_upper
            is_basic[enter] = True
            at_upper[enter] = False
            basis[leave] = enter
        if not optimal:
            return np.zeros(n), 2
    x = np.zeros(ntot)
    for j in range(ntot):
        if not is_basic[j] and at_upper[j]:
            x[j] = upper[j]
    xB = _basic_values(M, rhs, Binv, is_basic, at_upper, upper)
    for i in range(m):
        x[basis[i]] = xB[i]
    out = np.empty(n)
    for j in range(n):
        out[j] = min(max(x[j], 0.0), ub[j])
    return out, 0

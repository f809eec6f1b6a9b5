"""Line-of-sight filters for the spacecraft and the particle together, behind one interface.

Every filter in :data:`FILTERS` takes the 12-element initial estimate ``[r_s, v_s, r_p, v_p]``
(inertial, Bennu-centred [m, m/s]) with its covariance and a measurement history, and returns a
:class:`FilterResult` holding the 12-state estimate and covariance at every epoch (the paper's
18-state filter reports its position/velocity part). The filter's internal dynamics are Bennu's
point mass (paper eq. 11) with the filter's own ``mu``.

Filters
-------
``ekf18_paper``
    The paper's EKF (section 2.1): 18 states (position, velocity, acceleration of both bodies),
    Phi the exact Jacobian of the propagation step (velocity Verlet, the acceleration state is
    what the step carries), Q = 1e-30 I, the paper's 3-component R = T^T diag(1, eps^2, eps^2) T,
    Joseph-form update (the paper prints the short form, eq. 10; Joseph is the same in exact
    arithmetic and keeps P symmetric PD, Carpenter & D'Souza 2018).
``ekf12``
    12 states, Phi from the variational equations integrated with the state (RK4), tangent-plane
    measurements, white-acceleration process noise q [m^2/s^3] (default 0).
``iekf12`` (default, the consistent one)
    ``ekf12`` with an iterated measurement update (3 Gauss-Newton iterations, Bell & Cathey
    1993) and white-acceleration noise on the particle only, q_p = 1e-15 m^2/s^3 (q_s = 0).
    Why (measured on the paper scenario, 50 runs, band [10.7, 13.4]): with 10 m / 1 mm/s
    initial errors, range (scale) in this angles-only problem is observable only through the
    curvature of the gravity field (Woffinden & Geller 2009), and a one-shot linearisation
    about a wrong estimate invents information. The plain EKF with Q = 0, or the paper's
    1e-30 I, reaches ANEES ~1e3 (it grows through the track). Causes ruled out: integration
    error (truth and filter agree to 5e-7 m over 10 h) and the 18-state form (``ekf18_paper``
    and ``ekf12`` give the same ANEES). With 0.1 m / 0.01 mm/s initial errors the same EKF is
    consistent (ANEES 12.5), so the cause is linearisation error. Iterating the update cuts
    ANEES to ~100; what is left sits in the JOINT spacecraft-particle error (each body's own
    6-state NEES stays near 6-11) and comes from the particle, whose gravity gradient near the
    surface is ~35x the spacecraft's; a small particle process noise absorbs it and leaves the
    run-averaged NEES flat at 11-13 over the 10 h. Noise on the spacecraft too makes it
    underconfident late in the track (ANEES 7-9 at 10 h).
``iekf12_field``
    ``iekf12`` with q_p = 3e-15 m^2/s^3, meant to run with the filter's own body-fixed field
    (``NavFilter(..., gravity=body.gravity_model("harmonics"), spin=...)``) when the truth is
    the polyhedron: the point-mass filter there ends 7-17 m off with ANEES ~1e4-1e5, the
    harmonic model brings it to ~0.5 m / 1.6 m with ANEES ~13-15 (10 runs; the residual
    near-surface mismatch between harmonics and polyhedron is what q_p covers).
``cg18_paper``, ``cg12``
    Constant-gain variants for low processor load (the paper's closing proposal): the gain is a
    schedule K(t_k) precomputed before flight by running the matching EKF on the nominal
    (initial-estimate) trajectory with noise-free measurements; on board only the state is
    propagated and updated with K. The covariance is still propagated (Joseph form, valid for
    any gain) so that the flight covariance is honest; a pure flight build would drop it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats

from ejecta.core import nav_args as _a
from ejecta.core import nav_dynamics as _dyn
from ejecta.core import nav_filters as _k
from ejecta.core import nav_geometry as _geo
from ejecta.nav.measurements import form_code

#: kernel (name in :mod:`ejecta.core.nav_filters`) by state model
_KINDS = {
    "ekf18": "run_ekf18",
    "ekf12": "run_ekf12",
    "cg18": "run_cg18",
    "cg12": "run_cg12",
}

STATUS_NAMES = {
    _a.STATUS_OK: "ok",
    _a.STATUS_LOST_GATE: "lost: innovations rejected repeatedly",
    _a.STATUS_LOST_PD: "lost: covariance not positive definite",
    _a.STATUS_LOST_NAN: "lost: non-finite estimate",
}


@dataclass(frozen=True)
class FilterSpec:
    """Settings of one registered filter.

    Attributes
    ----------
    name : str
    model : {"ekf18", "ekf12", "cg18", "cg12"}
        State model and gain (EKF or constant-gain schedule).
    form : {"los3", "tangent"}
        Measurement form (see :mod:`ejecta.nav.measurements`).
    q : float
        ekf18/cg18: the diagonal of the discrete Q added per step (paper: 1e-30).
        ekf12/cg12: white-acceleration spectral density of the spacecraft [m^2/s^3].
    q_particle : float or None
        12-state models: the particle's [m^2/s^3] (default ``q``).
    n_iter : int
        Measurement-update iterations (1 = EKF).
    fade : float
        Fading-memory factor per second (P <- fade**dt P in the prediction), 1 = off.
    max_step : float [s]
        Largest internal integration step.
    warmup_s : float [s]
        Constant-gain models only: the matching EKF runs for this long (acquisition), then the
        gain schedule is computed once from its estimate and covariance and frozen.
    description : str
    """

    name: str
    model: str
    form: str = "tangent"
    q: float = 0.0
    q_particle: float | None = None
    n_iter: int = 1
    fade: float = 1.0
    max_step: float = 10.0
    warmup_s: float = 3600.0
    description: str = ""

    def __post_init__(self) -> None:
        if self.model not in _KINDS:
            raise ValueError(f"model must be one of {sorted(_KINDS)}, got {self.model!r}")
        form_code(self.form)
        if not self.q >= 0.0 or (self.q_particle is not None and not self.q_particle >= 0.0):
            raise ValueError(f"process noise q must be >= 0, got {self.q}, {self.q_particle}")
        if self.n_iter < 1:
            raise ValueError(f"n_iter must be >= 1, got {self.n_iter}")
        if not self.fade >= 1.0:
            raise ValueError(f"fade must be >= 1, got {self.fade}")
        if not self.warmup_s >= 0.0:
            raise ValueError(f"warmup_s must be >= 0 [s], got {self.warmup_s}")
        if not self.max_step > 0.0:
            raise ValueError(f"max_step must be > 0 [s], got {self.max_step}")

    @property
    def n_states(self) -> int:
        """Number of filter states (18 or 12)."""
        return 18 if self.model in ("ekf18", "cg18") else 12

    @property
    def constant_gain(self) -> bool:
        """True for the gain-schedule variants."""
        return self.model.startswith("cg")

    def with_options(self, **changes: object) -> FilterSpec:
        """A copy with some fields changed (for studies: ``spec.with_options(q=1e-14)``)."""
        return replace(self, **changes)


#: registry of filters by name
FILTERS: dict[str, FilterSpec] = {}

#: name of the default (consistent) filter
DEFAULT_FILTER = "iekf12"


def register_filter(spec: FilterSpec) -> FilterSpec:
    """Add a filter to :data:`FILTERS` (names are unique)."""
    FILTERS[spec.name] = spec
    return spec


register_filter(
    FilterSpec(
        "ekf18_paper",
        "ekf18",
        form="los3",
        q=1e-30,
        description="paper: 18 states, Phi = Jacobian of the step, Q = 1e-30 I, R_los form",
    )
)
register_filter(
    FilterSpec("ekf12", "ekf12", q=0.0, description="12 states, variational STM, tangent form")
)
register_filter(
    FilterSpec(
        "iekf12",
        "ekf12",
        q=0.0,
        q_particle=1e-15,
        n_iter=3,
        description="12 states, iterated update, particle q = 1e-15 m^2/s^3 (consistent, default)",
    )
)
register_filter(
    FilterSpec(
        "iekf12_field",
        "ekf12",
        q=0.0,
        q_particle=3e-15,
        n_iter=3,
        description="iekf12 tuned for a field model (e.g. harmonics) against a polyhedral truth",
    )
)
register_filter(
    FilterSpec(
        "cg18_paper",
        "cg18",
        form="los3",
        q=1e-30,
        description="paper's constant-gain proposal: ekf18_paper schedule frozen after 1 h",
    )
)
register_filter(
    FilterSpec(
        "cg12",
        "cg12",
        form="los3",
        q=0.0,
        q_particle=1e-15,
        n_iter=3,
        description="gain schedule of iekf12, frozen after a 1 h acquisition",
    )
)


def get_filter(name: str | FilterSpec) -> FilterSpec:
    """Look a filter up by name (or pass a spec through); the error lists the known names."""
    if isinstance(name, FilterSpec):
        return name
    if name not in FILTERS:
        raise ValueError(f"unknown filter {name!r}; known filters: {sorted(FILTERS)}")
    return FILTERS[name]


@dataclass
class FilterResult:
    """Output of one filter run.

    Attributes
    ----------
    times : (T,) [s]
    x : (T, 12)
        Estimate [r_s, v_s, r_p, v_p] after the update at each epoch [m, m/s].
    P : (T, 12, 12)
        Its covariance.
    nis : (T,)
        Normalised innovation squared before each update (NaN where none).
    nis_dof : int
        Degrees of freedom of the NIS: 2 per line of sight (the los3 form has 3 rows but the
        component along the line of sight carries no information).
    accepted : (T,) bool
        Measurement used (False: none, gated out, or after the track was lost).
    status : str
        ``"ok"`` or why the track was lost.
    lost : bool
    t_lost : float or None [s]
    filter_name : str
    """

    times: np.ndarray
    x: np.ndarray
    P: np.ndarray
    nis: np.ndarray
    nis_dof: int
    accepted: np.ndarray
    status: str
    lost: bool
    t_lost: float | None
    filter_name: str
    extra: dict = field(default_factory=dict)


def is_positive_definite(P: np.ndarray) -> bool:
    """True when the symmetric part of ``P`` has a Cholesky factor (a usable covariance)."""
    try:
        np.linalg.cholesky(0.5 * (P + P.T))
    except np.linalg.LinAlgError:
        return False
    return True


def _augment18(x12: np.ndarray, P12: np.ndarray, mu: float) -> tuple[np.ndarray, np.ndarray]:
    # acceleration states consistent with the positions: a = g(r), P_a = G P_r G^T
    J = np.zeros((18, 12))
    x18 = np.zeros(18)
    a = np.empty(3)
    G = np.empty((3, 3))
    for b in range(2):
        r = np.ascontiguousarray(x12[6 * b : 6 * b + 3])
        _dyn.pm_accel_grad(r, mu, a, G)
        x18[9 * b : 9 * b + 6] = x12[6 * b : 6 * b + 6]
        x18[9 * b + 6 : 9 * b + 9] = a
        J[9 * b : 9 * b + 6, 6 * b : 6 * b + 6] = np.eye(6)
        J[9 * b + 6 : 9 * b + 9, 6 * b : 6 * b + 3] = G
    return x18, J @ P12 @ J.T


_IDX12_OF_18 = np.r_[0:6, 9:15]


class NavFilter:
    """A filter from the registry bound to a gravitational parameter and measurement noise.

    Parameters
    ----------
    spec : FilterSpec or str
        Registry entry (or name).
    mu : float [m^3/s^2]
        Gravitational parameter of the filter's point-mass model.
    eps : float [rad]
        1-sigma angular noise of the particle line of sight (per axis).
    use_bennu : bool
        Also use the line of sight to Bennu's centre.
    eps_bennu : float, optional [rad]
        Its noise (default ``eps``).
    gate_probability : float
        Innovations with NIS above the chi-square quantile at this probability are rejected;
        1.0 disables gating.
    max_rejects : int
        Consecutive rejections after which the track is declared lost.
    gravity : GravityModel, optional
        12-state filters only: propagate with this body-fixed field (its numba kernel; the
        gradient for the STM by central differences) instead of the point mass ``mu``; e.g.
        ``body.gravity_model("harmonics")`` when the truth is the polyhedron.
    spin : (float, float)
        Spin rate [rad/s] and spin acceleration [rad/s^2] of the body-fixed field (N = B at
        t = 0); required with ``gravity``.
    """

    def __init__(
        self,
        spec: FilterSpec | str,
        mu: float,
        eps: float,
        *,
        use_bennu: bool = False,
        eps_bennu: float | None = None,
        gate_probability: float = 0.99999,
        max_rejects: int = 10,
        gravity: object | None = None,
        spin: tuple[float, float] | None = None,
    ) -> None:
        self.spec = get_filter(spec)
        if gravity is not None:
            if self.spec.n_states == 18:
                raise ValueError(
                    f"filter {self.spec.name!r} uses the paper's point mass; pass gravity only "
                    "to a 12-state filter"
                )
            if spin is None:
                raise ValueError("spin=(rate [rad/s], accel [rad/s^2]) is required with gravity")
            from ejecta.nav.kernels import kernels_for

            self._mod, self._kdata = kernels_for(gravity.kernel), gravity.kernel_data
            self._use_field = True
            self._spin = np.array([float(spin[0]), float(spin[1])])
        else:
            self._mod, self._kdata = _k, (float(mu),)
            self._use_field = False
            self._spin = np.zeros(2)
        if not (np.isfinite(mu) and mu > 0):
            raise ValueError(f"mu must be > 0 [m^3/s^2], got {mu}")
        if not eps > 0:
            raise ValueError(f"eps must be > 0 [rad], got {eps}")
        if not 0.0 < gate_probability <= 1.0:
            raise ValueError(f"gate_probability must be in (0, 1], got {gate_probability}")
        if max_rejects < 0:
            raise ValueError(f"max_rejects must be >= 0, got {max_rejects}")
        self.mu = float(mu)
        self.eps = float(eps)
        self.eps_bennu = float(eps if eps_bennu is None else eps_bennu)
        if not self.eps_bennu > 0:
            raise ValueError(f"eps_bennu must be > 0 [rad], got {eps_bennu}")
        self.use_bennu = bool(use_bennu)
        self.nis_dof = 4 if self.use_bennu else 2
        self.gate = (
            0.0
            if gate_probability >= 1.0
            else float(stats.chi2.ppf(gate_probability, self.nis_dof))
        )
        self.max_rejects = int(max_rejects)

    # ------------------------------------------------------------------------------------------
    def _kernel_args(self, times: np.ndarray) -> tuple[int, np.ndarray]:
        dts = np.diff(times)
        n_sub = max(1, int(np.ceil(np.max(dts, initial=0.0) / self.spec.max_step)))
        s = self.spec
        qp = s.q if s.q_particle is None else s.q_particle
        return n_sub, np.array([s.q, qp, s.fade])

    def _raw_run(
        self,
        model: str,
        x0: np.ndarray,
        P0: np.ndarray,
        times: np.ndarray,
        z_p: np.ndarray,
        z_b: np.ndarray,
        valid: np.ndarray,
        K_sched: np.ndarray,
        store_K: bool,
        form: str,
        gate: float,
    ) -> tuple:
        n_sub, qpar = self._kernel_args(times)
        kernel = getattr(self._mod, _KINDS[model])
        fa = _a.FilterArgs(
            _a.Track(times, z_p, z_b, valid),
            _a.FilterField(self.mu, self._use_field, self._kdata, self._spin),
            _a.Prediction(n_sub, qpar),
            _a.MeasurementModel(form_code(form), self.use_bennu, self.eps, self.eps_bennu),
            _a.UpdateRules(self.spec.n_iter, gate, self.max_rejects),
        )
        return kernel(x0, P0, fa, K_sched if model.startswith("cg") else store_K)

    def gain_schedule(self, x0: np.ndarray, P0: np.ndarray, times: np.ndarray) -> np.ndarray:
        """Precompute the gain schedule (T, n, 6) of a constant-gain filter before flight.

        The nominal trajectory is ``x0`` propagated with the filter's own model; the matching
        EKF is then run along it with noise-free nominal measurements at every epoch, so its
        innovations vanish and only the gain history is kept.
        """
        s = self.spec
        base = "ekf18" if s.model == "cg18" else "ekf12"
        n = s.n_states
        x0n, P0n = self._initial(x0, P0)
        T = len(times)
        none = np.zeros(T, dtype=np.bool_)
        dummy = np.zeros((T, 3))
        Xn = self._raw_run(
            base, x0n, P0n, times, dummy, dummy, none, np.zeros((1, n, 6)), False, s.form, 0.0
        )[0]
        i_p = 9 if n == 18 else 6
        r_s = np.ascontiguousarray(Xn[:, 0:3])
        r_p = np.ascontiguousarray(Xn[:, i_p : i_p + 3])
        z_p, z_b = _geo.simulate_measurements(r_s, r_p, 0.0, 0.0, np.zeros((T, 4)))
        valid = np.ones(T, dtype=np.bool_)
        out = self._raw_run(
            base, x0n, P0n, times, z_p, z_b, valid, np.zeros((1, n, 6)), True, s.form, 0.0
        )
        return out[7]

    def _initial(self, x0: np.ndarray, P0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.spec.n_states == 18:
            x18, P18 = _augment18(x0, P0, self.mu)
            return x18, P18 + np.eye(18) * max(self.spec.q, 1e-300)
        return x0.copy(), P0.copy()

    def run(
        self,
        times: np.ndarray,
        z_p: np.ndarray,
        x0: np.ndarray,
        P0: np.ndarray,
        *,
        z_b: np.ndarray | None = None,
        valid: np.ndarray | None = None,
        K_sched: np.ndarray | None = None,
    ) -> FilterResult:
        """Filter a measurement history.

        Parameters
        ----------
        times : (T,) [s]
            Increasing epochs; the estimate at times[0] is (x0, P0) updated by z_p[0].
        z_p : (T, 3)
            Measured unit LOS spacecraft -> particle (inertial).
        x0 : (12,) [m, m/s]
            Initial estimate [r_s, v_s, r_p, v_p].
        P0 : (12, 12)
            Its covariance (symmetric positive definite).
        z_b : (T, 3), optional
            Measured unit LOS spacecraft -> Bennu centre (required when ``use_bennu``).
        valid : (T,) bool, optional
            Epochs with a particle measurement (default all).
        K_sched : (T, n, 6), optional
            Gain schedule for constant-gain filters (default: :meth:`gain_schedule`).
        """
        times = np.ascontiguousarray(times, dtype=np.float64)
        T = times.shape[0]
        if times.ndim != 1 or T < 1 or np.any(np.diff(times) <= 0):
            raise ValueError("times must be a non-empty, strictly increasing 1-D array [s]")
        z_p = np.ascontiguousarray(z_p, dtype=np.float64)
        if z_p.shape != (T, 3):
            raise ValueError(f"z_p must have shape ({T}, 3), got {z_p.shape}")
        if z_b is None:
            if self.use_bennu:
                raise ValueError("z_b (LOS to Bennu's centre) is required when use_bennu=True")
            z_b = np.zeros((T, 3))
        z_b = np.ascontiguousarray(z_b, dtype=np.float64)
        if z_b.shape != (T, 3):
            raise ValueError(f"z_b must have shape ({T}, 3), got {z_b.shape}")
        valid = np.ones(T, dtype=np.bool_) if valid is None else np.asarray(valid, dtype=np.bool_)
        if valid.shape != (T,):
            raise ValueError(f"valid must have shape ({T},), got {valid.shape}")
        x0 = np.asarray(x0, dtype=np.float64)
        P0 = np.asarray(P0, dtype=np.float64)
        if x0.shape != (12,) or P0.shape != (12, 12):
            raise ValueError(f"x0 must be (12,) and P0 (12, 12), got {x0.shape}, {P0.shape}")
        if not np.all(np.isfinite(x0)) or not np.all(np.isfinite(P0)):
            raise ValueError("x0 and P0 must be finite")
        if not is_positive_definite(P0):
            raise ValueError("P0 must be symmetric positive definite")
        s = self.spec
        n = s.n_states
        xi, Pi = self._initial(x0, P0)
        if s.constant_gain and K_sched is None and s.warmup_s > 0.0:
            kw = int(np.searchsorted(times, times[0] + s.warmup_s - 1e-9))
            if kw < T - 1:
                return self._run_warmup(times, z_p, z_b, valid, x0, P0, kw)
        if s.constant_gain:
            if K_sched is None:
                K_sched = self.gain_schedule(x0, P0, times)
            K_sched = np.ascontiguousarray(K_sched, dtype=np.float64)
            if K_sched.shape != (T, n, 6):
                raise ValueError(f"K_sched must have shape ({T}, {n}, 6), got {K_sched.shape}")
        else:
            K_sched = np.zeros((1, n, 6))
        X, Ph, nis, _nrows, acc, status, t_lost, _ = self._raw_run(
            s.model, xi, Pi, times, z_p, z_b, valid, K_sched, False, s.form, self.gate
        )
        if n == 18:
            # one gather of the 12 x 12 block (two chained fancy indexes copied 3x the data)
            X = X[:, _IDX12_OF_18]
            Ph = Ph[:, _IDX12_OF_18[:, None], _IDX12_OF_18[None, :]]
        return FilterResult(
            times=times,
            x=np.ascontiguousarray(X),
            P=np.ascontiguousarray(Ph),
            nis=nis,
            nis_dof=self.nis_dof,
            accepted=acc,
            status=STATUS_NAMES[int(status)],
            lost=int(status) != _a.STATUS_OK,
            t_lost=None if t_lost < 0 else float(times[t_lost]),
            filter_name=s.name,
        )

    def _run_warmup(
        self,
        times: np.ndarray,
        z_p: np.ndarray,
        z_b: np.ndarray,
        valid: np.ndarray,
        x0: np.ndarray,
        P0: np.ndarray,
        kw: int,
    ) -> FilterResult:
        # acquisition with the matching EKF, then a schedule frozen from its estimate
        s = self.spec
        ekf = NavFilter.__new__(NavFilter)
        ekf.__dict__.update(self.__dict__)
        ekf.spec = s.with_options(model="ekf18" if s.model == "cg18" else "ekf12")
        a = ekf.run(
            times[: kw + 1], z_p[: kw + 1], x0, P0, z_b=z_b[: kw + 1], valid=valid[: kw + 1]
        )
        if a.lost:
            return a
        v2 = valid[kw:].copy()
        v2[0] = False
        frozen = NavFilter.__new__(NavFilter)
        frozen.__dict__.update(self.__dict__)
        frozen.spec = s.with_options(warmup_s=0.0)
        b = frozen.run(times[kw:], z_p[kw:], a.x[-1], a.P[-1], z_b=z_b[kw:], valid=v2)
        return concat_results([a, b], times)


def concat_results(parts: list[FilterResult], times: np.ndarray) -> FilterResult:
    """Join consecutive filter legs that share their boundary epoch (the later leg wins there).

    Pads with the last estimate when a leg was lost before the end.
    """
    X = (
        np.concatenate([parts[0].x[:-1]] + [p.x[:-1] for p in parts[1:-1]] + [parts[-1].x])
        if len(parts) > 1
        else parts[0].x
    )
    PP = (
        np.concatenate([parts[0].P[:-1]] + [p.P[:-1] for p in parts[1:-1]] + [parts[-1].P])
        if len(parts) > 1
        else parts[0].P
    )
    nis = [parts[0].nis[:-1]] + [p.nis[:-1] for p in parts[1:-1]] + [parts[-1].nis]
    acc = [parts[0].accepted[:-1]] + [p.accepted[:-1] for p in parts[1:-1]] + [parts[-1].accepted]
    # the boundary epoch's measurement was used by the earlier leg
    nis = np.concatenate(nis) if len(parts) > 1 else parts[0].nis
    acc = np.concatenate(acc) if len(parts) > 1 else parts[0].accepted
    if len(parts) > 1:
        cut = 0
        for p in parts[:-1]:
            cut += len(p.times) - 1
            nis[cut] = p.nis[-1]
            acc[cut] = p.accepted[-1]
    pad = len(times) - X.shape[0]
    if pad > 0:
        X = np.vstack([X, np.repeat(X[-1:], pad, 0)])
        PP = np.concatenate([PP, np.repeat(PP[-1:], pad, 0)])
        nis = np.r_[nis, np.full(pad, np.nan)]
        acc = np.r_[acc, np.zeros(pad, bool)]
    last = parts[-1]
    lost = [p for p in parts if p.lost]
    ref = lost[0] if lost else last
    return FilterResult(
        times=np.asarray(times),
        x=np.ascontiguousarray(X),
        P=np.ascontiguousarray(PP),
        nis=nis,
        nis_dof=last.nis_dof,
        accepted=acc,
        status=ref.status,
        lost=bool(lost),
        t_lost=ref.t_lost,
        filter_name=parts[0].filter_name if len(parts) == 1 else last.filter_name,
    )

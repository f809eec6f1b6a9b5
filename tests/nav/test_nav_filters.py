"""Every registered filter on a short paper-like track; consistency in the near-linear regime;
health checks (symmetric PD covariance, gating, lost-track flag); input validation."""

import numpy as np
import pytest

from ejecta.nav import FILTERS, NavFilter, NavScenario, chi2_band, make_truth, track
from ejecta.nav.consistency import summarize


@pytest.fixture(scope="module")
def truth():
    return make_truth(NavScenario(duration_h=3.0, frame_interval_s=60.0))


@pytest.mark.parametrize("name", sorted(FILTERS))
def test_every_filter_tracks_and_shrinks_its_errors(truth, name):
    r = track(truth.x_s, truth.x_p, truth.times, mu=truth.mu, filter=name, seed=4)
    assert not r.filter.lost, r.filter.status
    e0 = np.linalg.norm(r.errors[0, [0, 1, 2, 6, 7, 8]])
    e1 = np.linalg.norm(r.errors[-1, [0, 1, 2, 6, 7, 8]])
    assert e1 < e0
    v0 = np.linalg.norm(r.errors[0, [3, 4, 5, 9, 10, 11]])
    v1 = np.linalg.norm(r.errors[-1, [3, 4, 5, 9, 10, 11]])
    assert v1 < 0.5 * v0
    P = r.filter.P
    np.testing.assert_allclose(P, np.swapaxes(P, 1, 2), rtol=0, atol=1e-12 * np.max(np.abs(P)))
    assert np.all(np.linalg.eigvalsh(P[-1]) > 0)
    assert r.x_particle.shape == (6,) and r.P_particle.shape == (6, 6)


def test_small_initial_errors_give_a_consistent_ekf(truth):
    # near-linear regime (0.1 m, 0.01 mm/s): the plain EKF must sit in its NEES band
    runs = 20
    ne = np.array(
        [
            track(
                truth.x_s,
                truth.x_p,
                truth.times,
                mu=truth.mu,
                filter="ekf12",
                seed=i,
                sigma_pos_m=0.1,
                sigma_vel_m_s=1e-5,
            ).nees
            for i in range(runs)
        ]
    )
    s = summarize(ne, 12)
    lo, hi = chi2_band(12, runs)
    assert lo < s["mean"] < hi
    assert s["in_band_fraction"] > 0.8


def test_nis_of_both_forms_has_two_dof_per_line_of_sight(truth):
    for name in ("ekf18_paper", "iekf12"):
        nis = np.array(
            [
                track(
                    truth.x_s, truth.x_p, truth.times, mu=truth.mu, filter=name, seed=i
                ).filter.nis
                for i in range(10)
            ]
        )
        lo, hi = chi2_band(2, nis[:, 1:].size)
        assert lo < np.nanmean(nis[:, 1:]) < hi


def test_dropouts_and_gating_reject_outliers(truth):
    rng = np.random.default_rng(0)
    nf = NavFilter("iekf12", truth.mu, 1e-4)
    from ejecta.nav import simulate_los

    z_p, _ = simulate_los(truth.x_s[:, :3], truth.x_p[:, :3], 1e-4, rng)
    z_p[50] = -z_p[50]  # a gross outlier (a reflection or another particle)
    valid = rng.random(len(truth.times)) > 0.2
    valid[50] = True
    x0 = np.r_[truth.x_s[0], truth.x_p[0]] + np.r_[[3.0] * 3, [3e-4] * 3, [3.0] * 3, [3e-4] * 3]
    P0 = np.diag(np.r_[[100.0] * 3, [1e-6] * 3, [100.0] * 3, [1e-6] * 3])
    r = nf.run(truth.times, z_p, x0, P0, valid=valid)
    assert not r.accepted[50] and not r.lost
    assert np.all(~r.accepted[~valid])
    assert np.all(np.isnan(r.nis[~valid]))


def test_a_wrong_target_is_flagged_as_a_lost_track(truth):
    nf = NavFilter("iekf12", truth.mu, 1e-4, max_rejects=5)
    from ejecta.nav import simulate_los

    z_p, _ = simulate_los(truth.x_s[:, :3], truth.x_p[:, :3], 1e-4, np.random.default_rng(1))
    z_p[40:] = z_p[40:][:, [1, 2, 0]]  # the camera locks onto something else
    x0 = np.r_[truth.x_s[0], truth.x_p[0]]
    P0 = np.diag(np.r_[[1.0] * 3, [1e-8] * 3, [1.0] * 3, [1e-8] * 3])
    r = nf.run(truth.times, z_p, x0, P0)
    assert r.lost and "rejected" in r.status
    assert r.t_lost == pytest.approx(truth.times[40 + 5])  # the 6th consecutive rejection


def test_bennu_line_of_sight_helps_the_spacecraft(truth):
    a = track(truth.x_s, truth.x_p, truth.times, mu=truth.mu, seed=3)
    b = track(
        truth.x_s, truth.x_p, truth.times, mu=truth.mu, seed=3, use_bennu=True, noise_bennu_rad=1e-4
    )
    assert np.trace(b.P_spacecraft[:3, :3]) < 0.5 * np.trace(a.P_spacecraft[:3, :3])
    assert b.filter.nis_dof == 4


def test_known_maneuver_is_applied(truth):
    from ejecta.nav import ManeuverConfig

    cfg = NavScenario(duration_h=3.0, maneuver=ManeuverConfig(time_h=1.0, dv_m_s=(0.0, 0.01, 0.0)))
    tm = make_truth(cfg)
    assert not np.allclose(tm.x_s, truth.x_s)
    r = track(
        tm.x_s, tm.x_p, tm.times, mu=tm.mu, seed=2, maneuvers=[(3600.0, np.array([0.0, 0.01, 0.0]))]
    )
    assert not r.filter.lost
    assert np.linalg.norm(r.errors[-1, 3:6]) < 1e-3
    # ignoring the burn ruins the spacecraft estimate
    r2 = track(tm.x_s, tm.x_p, tm.times, mu=tm.mu, seed=2)
    assert np.linalg.norm(r2.errors[-1, 3:6]) > 3 * np.linalg.norm(r.errors[-1, 3:6])


def test_bad_inputs_raise(truth):
    with pytest.raises(ValueError, match="unknown filter"):
        NavFilter("kalman9000", truth.mu, 1e-4)
    with pytest.raises(ValueError, match="mu"):
        NavFilter("ekf12", -1.0, 1e-4)
    nf = NavFilter("ekf12", truth.mu, 1e-4)
    z = np.tile([1.0, 0, 0], (len(truth.times), 1))
    with pytest.raises(ValueError, match="positive definite"):
        nf.run(truth.times, z, np.zeros(12), -np.eye(12))
    with pytest.raises(ValueError, match="z_p"):
        nf.run(truth.times, z[:-1], np.zeros(12), np.eye(12))
    with pytest.raises(ValueError, match="times"):
        nf.run(truth.times[::-1].copy(), z, np.zeros(12), np.eye(12))
    with pytest.raises(ValueError, match="z_b"):
        NavFilter("ekf12", truth.mu, 1e-4, use_bennu=True).run(
            truth.times, z, np.zeros(12), np.eye(12)
        )


def test_track_end_reasons(truth):
    r = track(truth.x_s, truth.x_p, truth.times, mu=truth.mu, seed=0, max_range_m=600.0)
    rng_ = np.linalg.norm(truth.x_p[:, :3] - truth.x_s[:, :3], axis=1)
    assert rng_[-1] > 600.0
    assert r.end_reason == "left the view"
    assert r.t_end == pytest.approx(truth.times[np.flatnonzero(rng_ <= 600.0)[-1]])
    assert not np.any(r.filter.accepted[rng_ > 600.0])
    landed = make_truth(NavScenario(launch_adds_spin=False))
    r2 = track(landed.x_s, landed.x_p, landed.times, mu=landed.mu, seed=0, landed=landed.landed)
    assert r2.end_reason == "landed" and r2.t_end < 10 * 3600

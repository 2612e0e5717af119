"""Bicycle model, linearisation, reference, and the LTV-MPC in closed loop (paper eq. 12-15)."""

from __future__ import annotations

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from mpc_tracker.mpc import LtvMpc
from mpc_tracker.reference import reference_from_quintic
from mpc_tracker.settings import load_mpc_settings
from mpc_tracker.tracking import track
from references import lane_change_reference
from rsu_planner.quintic import evaluate, lateral_coefficients, quintic_coefficients

from vehicle_sim import bicycle

SETTINGS = load_mpc_settings()
DT = SETTINGS["sample_time"]


def bounds_respected(log):
    b = SETTINGS["bounds"]
    accel, steer = log.command.T
    assert np.all(accel >= b["accel_min"] - 1e-12) and np.all(accel <= b["accel_max"] + 1e-12)
    assert np.all(np.abs(steer) <= b["steer_max"] + 1e-12)
    assert np.all(np.abs(np.diff(steer)) <= b["steer_rate_max"] * DT + 1e-12)
    assert np.all(np.abs(np.diff(accel)) <= b["jerk_max"] * DT + 1e-12)


def test_quintic_boundary_conditions_and_peak_lateral_speed():
    c = quintic_coefficients(10.0, 20.0, 0.81, 150.0, 26.0, 0.0, 6.0)
    assert evaluate(c, [0.0, 6.0], 0) == pytest.approx([10.0, 150.0])
    assert evaluate(c, [0.0, 6.0], 1) == pytest.approx([20.0, 26.0])
    assert evaluate(c, [0.0, 6.0], 2) == pytest.approx([0.81, 0.0], abs=1e-9)
    y = lateral_coefficients(3.5, 6.0)
    tau = np.linspace(0, 6, 601)
    assert evaluate(y, [0.0, 6.0], 0) == pytest.approx([0.0, 3.5])
    assert np.max(evaluate(y, tau, 1)) == pytest.approx(1.875 * 3.5 / 6.0, rel=1e-9)


def test_straight_lane_constant_speed_zero_steering_zero_error():
    x = quintic_coefficients(0.0, 20.0, 0.0, 120.0, 20.0, 0.0, 6.0)
    ref = reference_from_quintic(x, np.zeros(6), 0.0, 6.0, DT, SETTINGS["wheelbase"])
    log = track(ref, np.array([0.0, 0.0, 0.0, 20.0]), SETTINGS, 5.0)
    assert np.max(np.abs(log.command[:, 1])) < 1e-6
    assert np.max(np.abs(log.lateral_error)) < 1e-6
    assert np.max(np.abs(log.speed_error)) < 1e-6


def test_linearised_error_model_is_second_order_accurate():
    ref = np.array([5.0, 1.0, 0.1, 22.0])
    u_ref = np.array([0.5, 0.02])
    A, B = bicycle.linearised(ref[2], ref[3], u_ref[1], SETTINGS["wheelbase"], DT)
    direction_x = np.array([0.3, -0.2, 0.05, 0.4])
    direction_u = np.array([0.3, 0.01])

    def one_step_euler(state, u):
        return state + DT * bicycle.derivative(state, u[0], u[1], SETTINGS["wheelbase"])

    residuals = []
    for scale in (1.0, 0.5, 0.25):
        dx, du = scale * direction_x, scale * direction_u
        exact = one_step_euler(ref + dx, u_ref + du) - one_step_euler(ref, u_ref)
        residuals.append(np.linalg.norm(exact - (A @ dx + B @ du)))
    assert residuals[0] / residuals[1] == pytest.approx(4.0, rel=0.05)
    assert residuals[1] / residuals[2] == pytest.approx(4.0, rel=0.05)


def test_reference_lane_change_tracking_targets():
    """Deterministic figures (2026-12-15): lateral RMS 0.0053 m, max 0.0080 m, heading 0.025 deg,
    speed RMS 0.016 m/s; the bounds are 1.5x those. The lateral weight 200 -> 2 (a bug once
    planted) doubles the lateral error (RMS 0.0107, max 0.015 m) and fails here."""
    log = track(lane_change_reference(), np.array([0.0, 0.0, 0.0, 20.0]), SETTINGS, 6.0)
    lateral = log.lateral_error
    assert np.sqrt(np.mean(lateral**2)) <= 0.008 and np.max(np.abs(lateral)) <= 0.012
    assert np.degrees(np.max(np.abs(log.heading_error))) <= 0.0375
    assert np.sqrt(np.mean(log.speed_error**2)) <= 0.024
    assert not log.fallback.any()
    bounds_respected(log)


def test_offset_decays_within_half_a_second_without_violating_bounds():
    """A 0.3 m, 2 deg start offset: 0.019 m of error left after 0.5 s (bound 0.03 m; with the
    planted lateral-weight bug 0.204 m), 0.008 m after 1 s."""
    start = np.array([0.0, 0.3, np.radians(2.0), 20.0])
    log = track(lane_change_reference(), start, SETTINGS, 6.0)
    assert np.all(np.abs(log.lateral_error[log.t >= 0.5]) < 0.03)
    assert np.all(np.abs(log.lateral_error[log.t >= 1.0]) < 0.012)
    bounds_respected(log)


def test_failed_solve_falls_back_and_is_reported():
    settings = load_mpc_settings(overrides=["osqp.max_iter=1"])  # OSQP cannot converge in one iteration
    ref = lane_change_reference()
    mpc = LtvMpc(settings)
    state = np.array([0.0, 0.3, 0.0, 20.0])
    windows = [ref.window(k * DT, settings["prediction_horizon"] + 1, DT) for k in range(1, 4)]
    results = [mpc.control(state, window) for window in windows]
    assert all(r.fallback for r in results) and mpc.fallback_count == 3 and mpc.steps == 3
    assert "fallback-brake" in results[0].status and "maximum iterations" in results[0].status
    # braking ramps down from 0 at the jerk bound, each step from the last command; the
    # steering holds the reference's at each step (within its rate bound); no slack
    jerk_step = settings["bounds"]["jerk_max"] * DT
    assert [r.accel for r in results] == pytest.approx([-jerk_step, -2 * jerk_step, -3 * jerk_step], abs=1e-12)
    steer_step = settings["bounds"]["steer_rate_max"] * DT
    expected_steer = [windows[0].steer[0]]
    for window in windows[1:]:
        expected_steer.append(
            np.clip(window.steer[0], expected_steer[-1] - steer_step, expected_steer[-1] + steer_step)
        )
    assert [r.steer for r in results] == pytest.approx(expected_steer, abs=1e-12)
    assert all(r.slack == 0.0 and r.iterations == 1 and 0.0 <= r.solve_time < 60.0 for r in results)


def test_an_error_in_the_step_falls_back_with_no_solve():
    ref = lane_change_reference()
    mpc = LtvMpc(SETTINGS)
    bad_window = ref.window(0.0, SETTINGS["prediction_horizon"] - 3, DT)  # too short a window: an error
    result = mpc.control(np.array([0.0, 0.0, 0.0, 20.0]), bad_window)
    assert result.fallback and result.status.startswith("fallback-brake (error:")
    assert result.solve_time == 0.0 and result.iterations == 0


@pytest.mark.parametrize("control_horizon", [SETTINGS["control_horizon"], 2])
def test_shifted_fallback_after_a_good_step(control_horizon):
    """A failed solve after a good one applies the good solution's next input on the new
    reference (by hand from its solution vector); a second failure in a row brakes."""
    ref = lane_change_reference()
    mpc = LtvMpc(load_mpc_settings(overrides=[f"control_horizon={control_horizon}"]))
    state = np.array([0.0, 0.0, 0.0, 20.0])
    horizon = SETTINGS["prediction_horizon"] + 1
    good = mpc.control(state, ref.window(0.0, horizon, DT))
    assert not good.fallback and 0.0 <= good.solve_time < 60.0 and good.iterations >= 1
    solution = mpc.previous_solution.copy()
    np_, nu = SETTINGS["prediction_horizon"], 2
    second_input = solution[np_ * 4 + nu : np_ * 4 + 2 * nu]  # u~_1
    mpc.problem.update_settings(max_iter=1)
    window = ref.window(0.3, horizon, DT)  # a later reference: its input differs from the first
    bad = mpc.control(state, window)
    assert bad.fallback and bad.status.startswith("fallback-shifted")
    expected = np.array([window.a[0], window.steer[0]]) + second_input
    b = SETTINGS["bounds"]
    expected = np.clip(expected, [good.accel, good.steer] - np.array([b["jerk_max"], b["steer_rate_max"]]) * DT,
                       [good.accel, good.steer] + np.array([b["jerk_max"], b["steer_rate_max"]]) * DT)  # fmt: skip
    assert [bad.accel, bad.steer] == pytest.approx(expected.tolist(), abs=1e-12)
    again = mpc.control(state, ref.window(0.4, horizon, DT))
    assert again.status.startswith("fallback-brake")
    assert abs(again.accel - bad.accel) <= b["jerk_max"] * DT + 1e-12  # from the last command, not from 0


def test_settings_validation():
    with pytest.raises(ConfigError, match="control_horizon: 30 > prediction_horizon 20"):
        load_mpc_settings(overrides=["control_horizon=30"])
    with pytest.raises(ConfigError, match=r"bounds.steer_max: 2.0 out of range"):
        load_mpc_settings(overrides=["bounds.steer_max=2.0"])


def test_stage_switch_keeps_acceleration_continuous():
    ref = lane_change_reference()  # reference acceleration starts at 0
    mpc = LtvMpc(SETTINGS)
    assert mpc.steps == 0  # TrackerService takes over on a fresh MPC's first command
    mpc.take_over(accel=-1.5)  # IDM was braking when the tracker takes over
    state = np.array([0.0, 0.0, 0.0, 20.0])
    first = mpc.control(state, ref.window(0.0, SETTINGS["prediction_horizon"] + 1, DT))
    assert mpc.steps == 1
    b = SETTINGS["bounds"]
    assert abs(first.accel - (-1.5)) <= b["jerk_max"] * DT + 1e-12
    assert abs(first.steer) <= b["steer_rate_max"] * DT + 1e-12  # from the straight wheel IDM drove with


def test_take_over_after_running_starts_from_the_given_command():
    """A second take-over (a new plan for the same MPC) forgets the last solution and command."""
    ref = lane_change_reference()
    mpc = LtvMpc(SETTINGS)
    state = np.array([0.0, 0.0, 0.0, 20.0])
    for k in range(5):
        mpc.control(state, ref.window(k * DT, SETTINGS["prediction_horizon"] + 1, DT))
    mpc.take_over(accel=2.0, steer=0.0)
    again = mpc.control(state, ref.window(0.0, SETTINGS["prediction_horizon"] + 1, DT))
    assert not again.fallback
    assert abs(again.accel - 2.0) <= SETTINGS["bounds"]["jerk_max"] * DT + 1e-12


def test_wrap_angle_hand_computed():
    from mpc_tracker.mpc import wrap_angle

    angles = np.array([0.0, 0.5, 1.5 * np.pi, -1.5 * np.pi, 2.5 * np.pi, -0.25 * np.pi])
    expected = np.array([0.0, 0.5, -0.5 * np.pi, 0.5 * np.pi, 0.5 * np.pi, -0.25 * np.pi])
    assert np.allclose(wrap_angle(angles), expected, rtol=0, atol=1e-12)


def test_tracking_plot_written(tmp_path):
    from mpc_tracker.plots import plot_tracking

    log = track(lane_change_reference(), np.array([0.0, 0.0, 0.0, 20.0]), SETTINGS, 2.0)
    out = plot_tracking(log, tmp_path / "t.png")
    assert out.read_bytes()[:4] == b"\x89PNG" and out.stat().st_size > 10_000


def test_derivative_table_matches_evaluate():
    from rsu_planner.quintic import derivative_table

    rng = np.random.default_rng(2)
    c = rng.normal(size=(3, 2, 6))
    tau = rng.uniform(0, 6, (3, 7))
    table = derivative_table(c, tau)
    assert table.shape == (3, 2, 4, 7)  # by default position, speed, acceleration and jerk
    for p in range(2):
        for d in range(4):
            assert np.allclose(table[:, p, d], evaluate(c[:, p], tau, d), rtol=1e-12, atol=1e-9)
    # evaluate's default is the position: sum c_k tau^k, by hand
    assert evaluate(c[0, 0], 2.0) == pytest.approx(sum(c[0, 0, k] * 2.0**k for k in range(6)), rel=1e-12)


def test_qp_assembly_equals_the_dense_reference_at_every_step():
    """The sparse QP the MPC hands OSQP (P, q, A, l, u) is the one `qp_reference.dense_qp`
    writes term by term from eq. 13-15, at each step of the lane change, off the reference."""
    from mpc_tracker.qp_reference import dense_qp
    from scipy import sparse

    ref = lane_change_reference()
    mpc = LtvMpc(SETTINGS)
    state = np.array([0.0, 0.3, 0.02, 20.5])  # off the reference, so that every term is live
    horizon = SETTINGS["prediction_horizon"] + 1
    for k in range(8):
        window = ref.window(k * DT, horizon, DT)
        ax, lower, upper, q, _ = mpc._step_data(state, window)
        P_ref, q_ref, rows = dense_qp(SETTINGS, state, window, mpc.previous_command)
        A = sparse.csc_matrix((ax, mpc._csc_indices, mpc._csc_indptr), shape=(mpc.n_con, mpc.n_var)).toarray()
        upper_triangle = mpc._P.toarray()
        P = upper_triangle + upper_triangle.T - np.diag(np.diag(upper_triangle))
        assert np.allclose(P, P_ref, rtol=1e-12, atol=1e-12)
        assert np.allclose(q, q_ref, rtol=1e-12, atol=1e-12)
        assert A.shape[0] == len(rows)
        assert np.allclose(A, np.array([r[0] for r in rows]), rtol=1e-12, atol=1e-12)
        assert np.array_equal(np.isinf(lower), np.isinf([r[1] for r in rows]))
        assert np.array_equal(np.isinf(upper), np.isinf([r[2] for r in rows]))
        assert np.allclose(np.nan_to_num(lower, neginf=0), np.nan_to_num([r[1] for r in rows], neginf=0), atol=1e-12)
        assert np.allclose(np.nan_to_num(upper, posinf=0), np.nan_to_num([r[2] for r in rows], posinf=0), atol=1e-12)
        command = mpc.control(state, window)
        state = bicycle.step(state, command.accel, command.steer, SETTINGS["wheelbase"], DT)

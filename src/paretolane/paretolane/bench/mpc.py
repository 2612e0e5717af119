"""`paretolane bench mpc`: the LTV-MPC solve time per step."""

from __future__ import annotations

import argparse

import numpy as np


def bench_mpc(args: argparse.Namespace) -> int:
    """The paper's reference manoeuvre (3.5 m in 6 s, 20 -> 26 m/s) on the nonlinear plant."""
    from mpc_tracker.reference import reference_from_quintic
    from mpc_tracker.settings import load_mpc_settings
    from mpc_tracker.tracking import track
    from rsu_planner.quintic import lateral_coefficients, quintic_coefficients

    settings = load_mpc_settings(args.mpc_file, args.overrides)
    dt, duration = settings["sample_time"], 6.0
    x = quintic_coefficients(0.0, 20.0, 0.0, 23.0 * duration, 26.0, 0.0, duration)
    y = lateral_coefficients(3.5, duration)
    reference = reference_from_quintic(x, y, 0.0, duration, dt, settings["wheelbase"], hold_after=10.0)
    runs = {
        "nominal": np.array([0.0, 0.0, 0.0, 20.0]),
        "offset 0.3 m, 2 deg": np.array([0.0, 0.3, np.radians(2.0), 20.0]),
    }
    solve_times = []
    for name, start in runs.items():
        log = track(reference, start, settings, args.duration)
        solve_times.append(log.solve_time)
        manoeuvre = log.t <= duration + 1e-9
        lateral = log.lateral_error
        late = np.flatnonzero(np.abs(lateral) > 0.05)
        settle = f"{log.t[late[-1]] + dt:.1f} s" if late.size else "0.0 s"
        rate = np.max(np.abs(np.diff(log.command[:, 1]))) / dt
        jerk = np.max(np.abs(np.diff(log.command[:, 0]))) / dt
        bounds = f"max steering rate {rate:.3f} rad/s, max jerk {jerk:.2f} m/s^3; fallbacks {int(log.fallback.sum())}"
        if name == "nominal":
            print(
                f"{name}: lateral RMS {np.sqrt(np.mean(lateral[manoeuvre] ** 2)):.4f} m (target <= 0.05), "
                f"max {np.max(np.abs(lateral[manoeuvre])):.4f} m (<= 0.15); heading max "
                f"{np.degrees(np.max(np.abs(log.heading_error[manoeuvre]))):.3f} deg (<= 1); speed RMS "
                f"{np.sqrt(np.mean(log.speed_error[manoeuvre] ** 2)):.4f} m/s (<= 0.2); {bounds}"
            )
        else:
            print(f"{name}: |lateral error| < 0.05 m from {settle} on (target <= 2 s); {bounds}")
        if args.plot and name == "nominal":
            from mpc_tracker.plots import plot_tracking

            print(f"  plot: {plot_tracking(log, args.plot, 'LTV-MPC: 3.5 m in 6 s, 20 -> 26 m/s')}")
    times = np.concatenate(solve_times) * 1e3
    print(
        f"OSQP solve time per step over {times.size} steps: p50 {np.percentile(times, 50):.3f} ms (target <= 2), "
        f"p99 {np.percentile(times, 99):.3f} ms (target <= 10), max {times.max():.3f} ms"
    )
    return 0

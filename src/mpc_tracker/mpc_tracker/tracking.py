"""Closed-loop tracking: the MPC driving the nonlinear bicycle plant along a reference."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mpc_tracker.mpc import LtvMpc, wrap_angle
from mpc_tracker.reference import Reference
from vehicle_sim import bicycle


@dataclass
class TrackingLog:
    """Per step k: time, plant state (k, 4), reference state (k, 4), command and reference input (k, 2), solver data."""

    t: np.ndarray
    state: np.ndarray
    reference: np.ndarray
    command: np.ndarray
    reference_input: np.ndarray
    solve_time: np.ndarray
    fallback: np.ndarray
    status: list[str]

    @property
    def lateral_error(self) -> np.ndarray:
        """Signed error perpendicular to the reference heading (m)."""
        dx, dy = (self.state[:, :2] - self.reference[:, :2]).T
        heading = self.reference[:, 2]
        return -np.sin(heading) * dx + np.cos(heading) * dy

    @property
    def heading_error(self) -> np.ndarray:
        return wrap_angle(self.state[:, 2] - self.reference[:, 2])

    @property
    def speed_error(self) -> np.ndarray:
        return self.state[:, 3] - self.reference[:, 3]


def track(
    reference: Reference, initial_state: np.ndarray, settings: dict, duration: float, mpc: LtvMpc | None = None
) -> TrackingLog:
    """Run the tracker for `duration` seconds from reference.t[0]; the plant integrates with RK4."""
    mpc = LtvMpc(settings) if mpc is None else mpc
    dt, horizon = settings["sample_time"], settings["prediction_horizon"]
    steps = round(duration / dt)
    state = np.asarray(initial_state, float).copy()
    log = {
        name: []
        for name in ("t", "state", "reference", "command", "reference_input", "solve_time", "fallback", "status")
    }
    for k in range(steps + 1):
        t = reference.t[0] + k * dt
        window = reference.window(t, horizon + 1, dt)
        result = mpc.control(state, window)
        log["t"].append(t)
        log["state"].append(state.copy())
        log["reference"].append([window.x[0], window.y[0], window.heading[0], window.v[0]])
        log["command"].append([result.accel, result.steer])
        log["reference_input"].append([window.a[0], window.steer[0]])
        log["solve_time"].append(result.solve_time)
        log["fallback"].append(result.fallback)
        log["status"].append(result.status)
        if k < steps:
            state = bicycle.step(state, result.accel, result.steer, settings["wheelbase"], dt)
    return TrackingLog(
        np.array(log["t"]),
        np.array(log["state"]),
        np.array(log["reference"]),
        np.array(log["command"]),
        np.array(log["reference_input"]),
        np.array(log["solve_time"]),
        np.array(log["fallback"]),
        log["status"],
    )

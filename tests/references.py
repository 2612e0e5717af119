"""Reference inputs that tests of more than one package drive: the paper's lane change as an MPC reference."""

from __future__ import annotations

from mpc_tracker.reference import reference_from_quintic
from mpc_tracker.settings import load_mpc_settings
from rsu_planner.quintic import lateral_coefficients, quintic_coefficients


def lane_change_reference(duration=6.0, v0=20.0, v1=26.0, hold=10.0):
    """The paper's reference manoeuvre: 3.5 m in 6 s, 20 -> 26 m/s, sampled at the tracker's step."""
    settings = load_mpc_settings()
    x = quintic_coefficients(0.0, v0, 0.0, 0.5 * (v0 + v1) * duration, v1, 0.0, duration)
    y = lateral_coefficients(3.5, duration)
    return reference_from_quintic(x, y, 0.0, duration, settings["sample_time"], settings["wheelbase"], hold_after=hold)

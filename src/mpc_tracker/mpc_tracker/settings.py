"""Tracker parameters: schema with units and ranges, and loading of config/mpc.yaml."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from lc_ros.config_io import Field, load_config

_POS = 1e-9

MPC_SCHEMA = {
    "sample_time": Field(float, 0.1, "s", "controller period", 0.01, 1.0),
    "wheelbase": Field(float, 2.8, "m", "rear to front axle", 0.5, 10.0),
    "prediction_horizon": Field(int, 20, "", "N_p", 2, 200),
    "control_horizon": Field(int, 10, "", "N_c (<= N_p)", 1, 200),
    "weights": {
        "x": Field(float, 2.0, "1/m^2", "longitudinal position error", 0.0, 1e6),
        "y": Field(float, 200.0, "1/m^2", "lateral position error", 0.0, 1e6),
        "heading": Field(float, 200.0, "1/rad^2", "heading error", 0.0, 1e6),
        "v": Field(float, 5.0, "s^2/m^2", "speed error", 0.0, 1e6),
        "accel_increment": Field(float, 1.0, "", "acceleration increment", _POS, 1e6),
        "steer_increment": Field(float, 200.0, "", "steering increment", _POS, 1e6),
        "accel_deviation": Field(float, 0.01, "", "acceleration deviation from reference", 0.0, 1e6),
        "steer_deviation": Field(float, 0.1, "", "steering deviation from reference", 0.0, 1e6),
        "slack": Field(float, 1e5, "", "rho, relaxation weight", _POS, 1e12),
    },
    "bounds": {
        "accel_min": Field(float, -8.0, "m/s^2", "lowest acceleration", -20.0, 0.0),
        "accel_max": Field(float, 8.0, "m/s^2", "highest acceleration", 0.0, 20.0),
        "jerk_max": Field(float, 8.0, "m/s^3", "|jerk|", _POS, 100.0),
        "steer_max": Field(float, 0.5, "rad", "|steering angle|", _POS, 1.2),
        "steer_rate_max": Field(float, 0.5, "rad/s", "|steering rate|", _POS, 10.0),
    },
    "fallback": {"brake_decel": Field(float, 3.0, "m/s^2", "safe braking deceleration", _POS, 10.0)},
    "guard": {
        "enabled": Field(bool, True, "", "the onboard safety layer bounds every command (vehicle_sim.onboard_guard)"),
        "decel": Field(float, 6.0, "m/s^2", "b: braking the safe speed leaves room for", 0.5, 12.0),
        "leader_decel": Field(float, 6.0, "m/s^2", "b_l: least braking assumed of a vehicle ahead", 0.5, 12.0),
        "standstill_gap": Field(float, 2.0, "m", "s0: net gap kept to a standing vehicle ahead", 0.0, 20.0),
        "emergency_decel": Field(float, 9.0, "m/s^2", "the hardest it brakes", 1.0, 12.0),
    },
    "osqp": {
        "max_iter": Field(int, 4000, "", "OSQP iteration limit", 1, 1_000_000),
        "eps_abs": Field(float, 1e-5, "", "OSQP absolute tolerance", 1e-12, 1.0),
        "eps_rel": Field(float, 1e-5, "", "OSQP relative tolerance", 1e-12, 1.0),
        "time_limit": Field(float, 0.5, "s", "wall time one solve may take (then the fallback)", 1e-3, 60.0),
    },
}


def default_mpc_file() -> Path:
    return Path(str(resources.files("mpc_tracker") / "config" / "mpc.yaml"))


def load_mpc_settings(path: Path | str | None = None, overrides=()) -> dict:
    settings = load_config(MPC_SCHEMA, default_mpc_file() if path is None else path, overrides)
    if settings["control_horizon"] > settings["prediction_horizon"]:
        from lc_ros.config_io import ConfigError

        raise ConfigError(
            f"control_horizon: {settings['control_horizon']} > prediction_horizon "
            f"{settings['prediction_horizon']}; allowed [1, prediction_horizon]"
        )
    return settings

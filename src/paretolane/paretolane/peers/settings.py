"""The peers' parameters (config/peers.yaml): schema with units and ranges, loader."""

from __future__ import annotations

from pathlib import Path

from lc_ros.config_io import ConfigError, Field, load_config

CONFIG_FILE = Path(__file__).resolve().parent.parent / "config" / "peers.yaml"

PEERS_SCHEMA = {
    "mobil": {
        "politeness": Field(list, [0.0, 0.5, 1.0], "", "p of the MOBIL arms, one arm each, each in [0, 1]"),
        "safe_decel": Field(float, 4.0, "m/s^2", "b_safe: the new follower's hardest acceptable braking", 0.1, 9.0),
        "threshold": Field(float, 0.1, "m/s^2", "Δa_th: the least advantage worth a lane change", 0.0, 5.0),
        "duration": Field(float, 4.0, "s", "the quintic lane change MOBIL's decision starts", 1.0, 15.0),
    },
    "frenet": {
        "replan_every": Field(int, 3, "", "simulator steps between the reactive planner's plans", 1, 100),
        "horizon_steps": Field(int, 60, "", "the plan's horizon in steps of dt", 10, 200),
        "replan_longitudinal_deviation": Field(
            float, 2.5, "m", "farther along the road from its last plan, it plans from the car's state", 0.0, 100.0
        ),
        "replan_lateral_deviation": Field(
            float, 0.5, "m", "farther across the road from its last plan, it plans from the car's state", 0.0, 10.0
        ),
        "road_behind": Field(float, 200.0, "m", "road modelled behind the rearmost vehicle", 10.0, 5000.0),
        "road_ahead": Field(float, 600.0, "m", "road modelled beyond the foremost vehicle", 100.0, 10000.0),
    },
}


def load_peers(path: Path | str | None = None, overrides=()) -> dict:
    """The peers' parameters (default: the shipped peers.yaml), validated; ConfigError."""
    config = load_config(PEERS_SCHEMA, CONFIG_FILE if path is None else path, overrides)
    politeness = config["mobil"]["politeness"]
    bad = [p for p in politeness if not isinstance(p, (int, float)) or isinstance(p, bool) or not 0.0 <= p <= 1.0]
    if not politeness or bad:
        raise ConfigError(f"mobil.politeness: {politeness!r}; allowed a non-empty list of numbers in [0, 1]")
    config["mobil"]["politeness"] = [float(p) for p in politeness]
    return config

"""Planner parameters: schema with units and ranges, loading of config/planner.yaml."""

from __future__ import annotations

import math
from dataclasses import replace
from importlib import resources
from pathlib import Path

from lc_ros.config_io import ConfigError, Field, load_config
from vehicle_sim.parameters import DRIVER_SCHEMA, nominal_drivers

from rsu_planner.merge_order import ORDERS as MERGE_ORDERS

DECISION_NAMES = ("wait", "duration", "v_end", "distance_offset")
SELECTION_RULES = ("min_norm", "leftmost", "weighted_sum")
_POS = 1e-9

# What the RSU cannot observe and so assumes: each class's car-following parameters, as
# numbers (its nominal model; docs/PLANNER.md). Sizes it observes; noise it does not model.
OBSERVED_OR_UNMODELLED = ("length", "width", "noise_sigma", "noise_correlation_time")
PREDICTION_SCHEMA = {
    kind: {
        key: replace(field, distribution=False, help=f"{kind} as the RSU predicts it: {field.help}")
        for key, field in keys.items()
        if key not in OBSERVED_OR_UNMODELLED
    }
    for kind, keys in DRIVER_SCHEMA.items()
}

RSS_PHASES = ("prepare", "execution", "cancel")  # new plans before / after t_start; the active plan
RSS_SCHEMA = {
    "rear_reaction_time": Field(float, 0.5, "s", "rear vehicle's reaction time", 0.0, 10.0),
    "rear_safety_time_margin": Field(float, 0.0, "s", "added to the reaction time", 0.0, 10.0),
    "rear_decel": Field(float, 4.0, "m/s^2", "rear vehicle's expected braking", 0.1, 15.0),
    "front_decel": Field(float, 4.0, "m/s^2", "front vehicle's possible braking", 0.1, 15.0),
    "longitudinal_distance_min": Field(float, 2.0, "m", "least net gap", 0.0, 100.0),
    "longitudinal_velocity_delta_time": Field(float, 0.0, "s", "extra gap per m/s", 0.0, 10.0),
    "lateral_distance_max": Field(float, 2.0, "m", "lateral distance within which a pair counts", 0.0, 20.0),
}

PLANNER_SCHEMA = {
    "followers": Field(int, 3, "", "m, followers in J_TF", 1, 20),
    "selection_radius": Field(
        float, 0.0, "m", "plan from the vehicles within this distance of AV_LC along the road (0 = all)", 0.0, 1e6
    ),
    "settle_time": Field(float, 4.0, "s", "prediction after the latest t_end", 0.0, 60.0),
    "cost_horizon": Field(str, "fixed", "", "cost window", choices=("fixed", "plan_end")),
    "decisions": {
        "wait": Field(list, [0.0, 3.0], "s", "[low, high] of t_start - t0"),
        "duration": Field(list, [3.0, 8.0], "s", "[low, high] of t_end - t_start"),
        "v_end": Field(list, [15.0, 30.0], "m/s", "[low, high] of the final speed"),
        "distance_offset": Field(list, [-15.0, 15.0], "m", "[low, high] of the distance offset"),
    },
    "costs": {
        "w_comfort": Field(float, 1 / 3, "", "comfort weight", 0.0, 1e6),
        "w_efficiency": Field(float, 1 / 3, "", "efficiency weight", 0.0, 1e6),
        "w_safety": Field(float, 1 / 3, "", "safety weight", 0.0, 1e6),
        "n_comfort": Field(float, 8.0, "m/s^3", "N_comfort", _POS, 1e6),
        "n_efficiency": Field(float, 25.0, "m/s", "N_efficiency", _POS, 1e6),
        "n_safety": Field(float, 0.5, "1/s", "N_safety", _POS, 1e6),
        "v_small": Field(float, 0.1, "m^2", "v_small", _POS, 1e6),
        "safety_sign": Field(str, "approaching", "", "when lambda_safety = 1", choices=("approaching", "paper")),
        "safety_form": Field(str, "paper", "", "eq. 18 as printed, or |dv|/s", choices=("paper", "ttc")),
    },
    "constraints": {
        "v_min": Field(float, 5.0, "m/s", "eq. 23", 0.0, 60.0),
        "v_max": Field(float, 30.0, "m/s", "eq. 23", 0.0, 60.0),
        "a_max": Field(float, 8.0, "m/s^2", "eq. 24", _POS, 50.0),
        "j_max": Field(float, 8.0, "m/s^3", "eq. 24", _POS, 100.0),
        "distance_min": Field(float, 20.0, "m", "eq. 25", 0.0, 1e4),
        "distance_max": Field(float, 300.0, "m", "eq. 25", 0.0, 1e4),
        "ellipse_scale": Field(float, 2**0.5, "", "semi-axes / half dimensions", 0.5, 5.0),
        "ellipse_points": Field(int, 24, "", "boundary samples per ellipse", 8, 1024),
        "safety_margin": Field(float, 0.05, "m", "required ellipse clearance", 0.0, 20.0),
        "follower_decel_max": Field(
            float,
            4.0,
            "m/s^2",
            "largest predicted follower deceleration (inf: none, the paper)",
            0.0,
            math.inf,
            allow_infinite=True,
        ),
    },
    "solver": {
        "population": Field(int, 60, "", "NSGA-II population", 4, 10000),
        "generations": Field(int, 20, "", "NSGA-II generations", 1, 10000),
        "seed": Field(int, 1, "", "random seed", 0, 2**31 - 1),
        "optimizer": Field(str, "lean", "", "NSGA-II's implementation (the same run)", choices=("lean", "pymoo")),
    },
    "prediction": PREDICTION_SCHEMA,
    "requests": {
        "horizon": Field(float, 10.0, "s", "latest t0 taken past the newest traffic state", 0.1, 3600.0),
        "queue_entries": Field(int, 100, "", "distinct (vehicle, lane, t0) waiting at most", 1, 100000),
        "vehicle_share": Field(int, 10, "", "entries one vehicle holds at most", 1, 100000),
    },
    "merge": {
        "order": Field(
            str,
            "none",
            "",
            "merge sequencing at a lane drop (none: each request as it comes)",
            choices=("none", *MERGE_ORDERS),
        ),
        "time_headway": Field(float, 1.6, "s", "the changers' time headway in a gap, and the advice's", 0.0, 10.0),
        "jam_distance": Field(float, 2.0, "m", "the changers' standstill gap in a gap", 0.0, 50.0),
        "advice_space_headway": Field(float, 2.0, "m", "gap advice: the invited AV's standstill gap", 0.0, 50.0),
        "advice_grace": Field(float, 2.0, "s", "gap advice holds to the plan's t_end plus this", 0.0, 60.0),
    },
    "replan": {
        "interval": Field(float, 0.0, "s", "sim time between replans (0: plan once, the paper)", 0.0, 60.0),
        "latency": Field(float, 0.1, "s", "sim time from a replan's state to its use", 0.0, 5.0),
        "generations": Field(int, 6, "", "NSGA-II generations per replan", 1, 10000),
        "max_wall_ms": Field(float, 0.0, "ms", "wall-clock cap of a replan off simulation time (0: none)", 0.0, 1e6),
        "fresh_share": Field(float, 0.3, "", "share of random members in a warm start", 0.0, 1.0),
        "switch_margin": Field(float, 0.05, "", "relative cost gain that replaces a good plan", 0.0, 1.0),
        "unsafe_hysteresis": Field(int, 2, "", "failed RSS checks in a row that end a plan", 1, 100),
        "min_duration": Field(float, 1.0, "s", "shortest remaining duration of a replan", 0.1, 20.0),
        "abort_max_offset": Field(float, 1.75, "m", "largest lateral offset an abort starts from", 0.0, 10.0),
        "abort_durations": Field(list, [2.0, 3.0, 4.0], "s", "return durations tried, in order"),
        "abort_min_gap": Field(float, 1.0, "m", "least predicted gap to the stopped vehicles", 0.0, 100.0),
    },
    "safety_check": {
        "lookahead": Field(float, 3.0, "s", "predicted time checked", 0.0, 30.0),
        "active_against": Field(
            str, "plan", "", "what the active plan's RSS check is held to", choices=("plan", "rule")
        ),
        "prediction_tolerance": Field(
            float, 1.0, "m", "RSS deficit beyond the active plan's own that gives it up", 0.0, 100.0
        ),
        **{phase: RSS_SCHEMA for phase in RSS_PHASES},
    },
    "selection": {
        "rule": Field(str, "min_norm", "", "selection rule", choices=SELECTION_RULES),
        "weight": Field(float, 1.0, "", "weighted_sum weight of J_TF", 0.0, 1e6),
    },
}


def default_planner_file() -> Path:
    return Path(str(resources.files("rsu_planner") / "config" / "planner.yaml"))


def load_planner_settings(path: Path | str | None = None, overrides=()) -> dict:
    """Planner settings from `path` (default: the shipped planner.yaml) and overrides, validated."""
    settings = load_config(PLANNER_SCHEMA, default_planner_file() if path is None else path, overrides)
    for name in DECISION_NAMES:
        bounds = settings["decisions"][name]
        if not (len(bounds) == 2 and all(isinstance(b, (int, float)) for b in bounds) and bounds[0] <= bounds[1]):
            raise ConfigError(f"decisions.{name}: expected [low, high] with low <= high, got {bounds!r}")
        settings["decisions"][name] = [float(b) for b in bounds]
    if settings["decisions"]["wait"][0] < 0:
        raise ConfigError("decisions.wait: t_start >= t0 (eq. 25) needs low >= 0")
    if settings["decisions"]["duration"][0] <= 0:
        raise ConfigError("decisions.duration: low must be > 0 s")
    c = settings["constraints"]
    if c["v_min"] >= c["v_max"]:
        raise ConfigError(f"constraints.v_min {c['v_min']} must be below v_max {c['v_max']}")
    durations = settings["replan"]["abort_durations"]
    if not durations or not all(isinstance(d, (int, float)) and 0 < d <= 20 for d in durations):
        raise ConfigError(f"replan.abort_durations: expected a list of durations in (0, 20] s, got {durations!r}")
    r = settings["replan"]
    if 0 < r["interval"] < r["latency"]:
        raise ConfigError(
            f"replan.interval: {r['interval']:g} s is shorter than replan.latency {r['latency']:g} s; "
            "allowed >= it (or 0)"
        )
    if r["max_wall_ms"] > 0 and settings["solver"]["optimizer"] != "lean":
        raise ConfigError(
            f"replan.max_wall_ms: {r['max_wall_ms']:g} ms needs solver.optimizer lean, "
            f"not {settings['solver']['optimizer']}"
        )
    for kind, values in settings["prediction"].items():
        if values["emergency_decel"] < values["hard_braking_decel"]:
            raise ConfigError(
                f"prediction.{kind}.emergency_decel: {values['emergency_decel']:g} m/s^2 is below "
                f"prediction.{kind}.hard_braking_decel {values['hard_braking_decel']:g} m/s^2; allowed >= it"
            )
    return settings


def prediction_drivers(settings: dict) -> dict:
    """The RSU's driver model as a `vehicle_sim.parameters.load_drivers`-shaped dict: its
    `prediction` values, the class sizes' defaults (a scene's observed sizes replace them)
    and no noise."""
    drivers = {}
    for kind, keys in DRIVER_SCHEMA.items():
        assumed = {key: field.default for key, field in keys.items() if key in OBSERVED_OR_UNMODELLED}
        assumed["noise_sigma"] = 0.0
        drivers[kind] = {**assumed, **settings["prediction"][kind]}
    return drivers


def prediction_overrides(drivers: dict) -> list[str]:
    """Planner overrides that make the RSU assume the nominal values of `drivers` (a launcher
    gives these to the planner so that it knows the classes the simulator is configured with,
    as the paper assumes; a user's own prediction.* overrides come after and win)."""
    nominal = nominal_drivers(drivers)
    # numbers exactly (repr), words bare: the text goes through YAML and ROS parameter parsing
    return [
        f"prediction.{kind}.{key}={value if isinstance(value, str) else repr(value)}"
        for kind, keys in PREDICTION_SCHEMA.items()
        for key, value in ((key, nominal[kind][key]) for key in keys)
    ]

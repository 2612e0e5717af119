"""The RSU of the work zone's arms: which arms it plans for, and its scenario and planner settings
(the offline run, the rsu_planner node of the graph run and `replay --check` all take these)."""

from __future__ import annotations

COOPERATIVE = "cooperative"
# the cooperative arms and their merge order (rsu_planner.merge_order): the shipped one and FIFO beside it
MERGE_ORDERS = {COOPERATIVE: "zipper", "cooperative-fifo": "fifo"}
# the arms the RSU plans for, and their selection rules
RULES = {"leftmost": "leftmost", "pareto": "min_norm", **dict.fromkeys(MERGE_ORDERS, "min_norm")}


def rsu_scenario_overrides(config: dict) -> list[str]:
    """The RSU's scenario (vehicle_sim.scenario) for the work zone: its step and lane width."""
    return [f"dt={config['simulation']['dt']!r}", f"lane_change.lane_width={config['road']['lane_width']!r}"]


def rsu_planner_overrides(config: dict, drivers: dict, arm: str, planner_overrides=()) -> list[str]:
    """The RSU's planner settings for `arm`: it predicts the AVs as SUMO drives them, plans from the
    vehicles within the selection radius with the arm's rule, and (the cooperative arms) sequences
    the merge in the arm's order, the changers spaced at the AVs' headway; `planner_overrides` last."""
    from rsu_planner.settings import prediction_overrides
    from vehicle_sim.engines import sumo_drivers

    coord, av, c = config["coordination"], drivers["av"], config["cooperative"]
    merge = [] if arm not in MERGE_ORDERS else [
        f"merge.order={MERGE_ORDERS[arm]}", f"merge.time_headway={av['time_headway']!r}",
        f"merge.jam_distance={av['jam_distance']!r}", f"merge.advice_space_headway={c['space_headway']!r}",
        f"merge.advice_grace={c['grace']!r}",
    ]  # fmt: skip
    return [
        *prediction_overrides(sumo_drivers(drivers)),
        *coord["planner_overrides"],
        f"selection_radius={coord['selection_radius']!r}",
        f"selection.rule={RULES[arm]}",
        *merge,
        *planner_overrides,
    ]


def rsu_settings(config: dict, drivers: dict, arm: str, planner_overrides=()) -> tuple[dict, dict]:
    """(the RSU's scenario, its planner settings) for `arm` of the work zone `config` (ConfigError)."""
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.scenario import load_scenario

    settings = load_planner_settings(overrides=rsu_planner_overrides(config, drivers, arm, planner_overrides))
    return load_scenario(overrides=rsu_scenario_overrides(config)), settings

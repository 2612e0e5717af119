"""The scenario and driver parameters every node reads (the simulator drives with them, the
planner warms up with them): ROS parameters naming the files and their overrides."""

from __future__ import annotations

from lc_ros.ros_shell import declare, overrides

from vehicle_sim.parameters import load_drivers
from vehicle_sim.scenario import load_scenario


def scenario_and_drivers(node) -> tuple[dict, dict]:
    """Declare scenario_file, drivers_file, overrides, driver_overrides; load both (ConfigError on bad input)."""
    scenario_file = declare(node, "scenario_file", "", "scenario YAML ('' = the paper's default)")
    drivers_file = declare(node, "drivers_file", "", "driver parameters YAML ('' = shipped)")
    scenario_overrides = overrides(node, "overrides", "scenario overrides key=value")
    driver_overrides = overrides(node, "driver_overrides", "driver overrides key=value")
    return (
        load_scenario(scenario_file or None, scenario_overrides),
        load_drivers(drivers_file or None, driver_overrides),
    )

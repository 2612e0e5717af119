"""`paretolane scenario`: validate a scenario, warm it up, print the scene at t0."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml
from lc_ros.config_io import ConfigError, schema_yaml
from vehicle_sim.scenario import (
    SCENARIO_SCHEMA,
    build_scene,
)

from paretolane.config.inputs import add_input_arguments, scenario_and_drivers_from_args
from paretolane.config.options import at_least


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser, planner=False)
    parser.add_argument("--schema", action="store_true", help="print every key with default, unit and range")
    parser.add_argument("--print", dest="print_config", action="store_true", help="print the merged scenario")
    parser.add_argument(
        "--heatmap", dest="out", type=Path, help="also run from t0 and write a Fig. 11 speed heatmap PNG"
    )
    parser.add_argument(
        "--horizon", type=at_least(float, 0.1), default=40.0,
        help="seconds after t0 to run with --heatmap, and of the obstacles' prediction with --export-commonroad",
    )  # fmt: skip
    parser.add_argument(
        "--export-commonroad", dest="commonroad", type=Path, metavar="OUT.xml",
        help="write the scene at t0 as a CommonRoad scenario: the road, every vehicle but AV_LC as an "
        "obstacle at constant velocity, AV_LC's planning problem to the target lane",
    )  # fmt: skip


def main(args: argparse.Namespace) -> int:
    if args.schema:
        print(schema_yaml(SCENARIO_SCHEMA))
        return 0
    config, drivers = scenario_and_drivers_from_args(args)  # bad input: cli.main says so, exit 2
    if args.print_config:
        print(yaml.safe_dump(config, sort_keys=False))
    scene = build_scene(config, drivers)
    print(scene.warmup.summary())
    i, f = scene.av_lc, scene.follower
    print(
        f"t0 = {scene.state.t:.1f} s: AV_LC at x = {scene.state.x[i]:.2f} m, v = {scene.state.v[i]:.2f} m/s; "
        f"vehicle {scene.ids[f]} {scene.state.x[i] - scene.state.x[f]:.2f} m behind, "
        f"obstacles {scene.state.x[scene.obstacles[0]] - scene.state.x[i]:.2f} m ahead"
        if len(scene.obstacles)
        else ""
    )
    if args.commonroad:
        write_scene_commonroad(config, scene, args.commonroad, args.horizon)
    return write_heatmap(config, scene, args.out, args.horizon) if args.out else 0


def write_scene_commonroad(config: dict, scene, out: Path, horizon: float) -> None:
    """The scene at t0 as a CommonRoad XML file (paretolane.peers.commonroad_scene)."""
    from paretolane.peers.commonroad_scene import commonroad_scene, scene_snapshot, write_commonroad

    if not out.parent.is_dir():
        raise ConfigError(f"--export-commonroad {out}: no such folder {out.parent}")
    width, dt = config["lane_change"]["lane_width"], config["dt"]
    snapshot = scene_snapshot(scene, width)
    steps = round(horizon / dt)
    reach = float(np.max(snapshot.x_front)) + float(np.max(snapshot.v)) * horizon
    scenario, problem = commonroad_scene(snapshot, scene.av_lc, width, dt, steps,
                                         float(np.min(snapshot.x_front)) - 200.0, reach + 200.0,
                                         name=config["name"])  # fmt: skip
    write_commonroad(out, scenario, problem, f"paretolane scenario {config['name']}")
    print(f"wrote {out}: {len(scenario.dynamic_obstacles)} obstacles, {steps} steps of {dt:g} s")


def write_heatmap(config: dict, scene, out: Path, horizon: float) -> int:
    """Run the scene from t0 with AV_LC keeping its lane (no plan) and plot Fig. 11's layout."""
    from vehicle_sim.plots import speed_heatmap
    from vehicle_sim.run import run_scene

    run = run_scene(scene, config, t_end=scene.state.t + horizon)
    target = [*scene.target_lane, scene.av_lc]
    path = speed_heatmap(
        run.t,
        run.x[:, target],
        run.v[:, target],
        out,
        highlight=len(target) - 1,
        title=f"{config['name']}: speed time-space from t0 (AV_LC keeps its lane)",
    )
    print(f"wrote {path}; collisions: {len(run.collisions)}")
    return 0

"""`paretolane scenario`: validate a scenario, warm it up, print the scene at t0."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml
from vehicle_sim.config_io import EXIT_BAD_INPUT, ConfigError, schema_yaml
from vehicle_sim.scenario import (
    SCENARIO_SCHEMA,
    WarmupError,
    build_scene,
    load_scenario,
    scenario_file,
)


def add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """--scenario FILE | --macro, and --set key=value overrides (shared by commands)."""
    parser.add_argument("--scenario", type=Path, help="scenario YAML (default: the paper's default scenario)")
    parser.add_argument("--macro", action="store_true", help="use the shipped macro variant (200 vehicles)")
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one key, e.g. --set lane_change.speed=22 (repeatable)",
    )


def scenario_from_args(args: argparse.Namespace) -> tuple[dict, dict]:
    """(scenario, drivers) from --scenario/--macro and --set (hv.*/av.* go to the drivers)."""
    from vehicle_sim.parameters import load_drivers

    from paretolane.inputs import split_overrides

    scenario_overrides, driver_overrides, planner_overrides = split_overrides(args.overrides)
    if planner_overrides:
        raise ConfigError(f"planner keys have no effect here: {', '.join(planner_overrides)}")
    path = args.scenario if args.scenario else (scenario_file("macro") if args.macro else None)
    return load_scenario(path, scenario_overrides), load_drivers(None, driver_overrides)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument("--schema", action="store_true", help="print every key with default, unit and range")
    parser.add_argument("--print", dest="print_config", action="store_true", help="print the merged scenario")
    parser.add_argument(
        "--heatmap", dest="out", type=Path, help="also run from t0 and write a Fig. 11 speed heatmap PNG"
    )
    parser.add_argument("--horizon", type=float, default=40.0, help="seconds after t0 to run with --heatmap")


def main(args: argparse.Namespace) -> int:
    if args.schema:
        print(schema_yaml(SCENARIO_SCHEMA))
        return 0
    try:
        config, drivers = scenario_from_args(args)
        if args.print_config:
            print(yaml.safe_dump(config, sort_keys=False))
        scene = build_scene(config, drivers)
    except ConfigError as error:
        print(f"paretolane scenario: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except WarmupError as error:
        print(f"paretolane scenario: {error}", file=sys.stderr)
        return 1
    print(scene.warmup.summary())
    i, f = scene.av_lc, scene.follower
    print(
        f"t0 = {scene.state.t:.1f} s: AV_LC at x = {scene.state.x[i]:.2f} m, v = {scene.state.v[i]:.2f} m/s; "
        f"vehicle {scene.ids[f]} {scene.state.x[i] - scene.state.x[f]:.2f} m behind, "
        f"obstacles {scene.state.x[scene.obstacles[0]] - scene.state.x[i]:.2f} m ahead"
        if len(scene.obstacles)
        else ""
    )
    return write_heatmap(config, scene, args.out, args.horizon) if args.out else 0


def write_heatmap(config: dict, scene, out: Path, horizon: float) -> int:
    """Run the scene from t0 with AV_LC keeping its lane (no plan) and plot Fig. 11's layout."""
    from vehicle_sim.plots import speed_heatmap
    from vehicle_sim.run import run_scene

    run = run_scene(scene, config, t_end=scene.state.t + horizon)
    target = [j for j in range(len(scene.ids)) if scene.lanes[j] == 0] + [scene.av_lc]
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

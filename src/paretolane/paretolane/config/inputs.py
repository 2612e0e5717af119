"""Command-line inputs shared by the planning commands: scenario, drivers, planner settings.

`--set key=value` goes to the file its first key belongs to: `hv.*`/`av.*` to the driver
parameters, the planner's top-level keys (decisions, costs, constraints, solver, ...) to
the planner settings, everything else to the scenario.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from lc_ros.config_io import ConfigError
from rsu_planner.settings import PLANNER_SCHEMA, load_planner_settings, prediction_overrides
from vehicle_sim.parameters import DRIVER_SCHEMA, load_drivers
from vehicle_sim.scenario import SCENARIO_SCHEMA, load_scenario, scenario_file

from paretolane.config.modes import DEFAULT_MODE, add_mode_argument, mode_overrides


@dataclass
class Inputs:
    scenario: dict
    drivers: dict
    planner: dict


def add_input_arguments(parser: argparse.ArgumentParser, planner: bool = True) -> None:
    """--scenario | --macro, --drivers, --mode, --set; with planner: also --planner and --seed."""
    parser.add_argument(
        "--scenario", help="a scenario YAML or a shipped scenario's name (default: the paper's default scenario)"
    )
    parser.add_argument("--macro", action="store_true", help="use the shipped macro variant (200 vehicles)")
    parser.add_argument("--drivers", type=Path, help="driver parameters YAML (default: the shipped drivers.yaml)")
    if planner:
        parser.add_argument("--planner", type=Path, help="planner settings YAML (default: the shipped planner.yaml)")
        parser.add_argument("--seed", type=int, help="NSGA-II seed (solver.seed)")
    add_mode_argument(parser)
    keys = "scenario, drivers (hv.*, av.*) or planner" if planner else "scenario or drivers (hv.*, av.*)"
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help=f"override one key of the {keys}, e.g. --set lane_change.speed=22 (repeatable)",
    )


def split_overrides(overrides: list[str], mode: str = DEFAULT_MODE) -> tuple[list[str], list[str], list[str]]:
    """(scenario, drivers, planner) overrides: the mode's first, then the user's."""
    scenario = []
    drivers, planner = mode_overrides(mode)
    for text in overrides:
        first = text.split("=", 1)[0].split(".", 1)[0].strip()
        if first not in DRIVER_SCHEMA and first not in PLANNER_SCHEMA and first not in SCENARIO_SCHEMA:
            raise ConfigError(
                f"override {text!r}: unknown key {first!r}; allowed top-level keys: scenario "
                f"{', '.join(SCENARIO_SCHEMA)}; drivers {', '.join(DRIVER_SCHEMA)}; planner {', '.join(PLANNER_SCHEMA)}"
            )
        (drivers if first in DRIVER_SCHEMA else planner if first in PLANNER_SCHEMA else scenario).append(text)
    return scenario, drivers, planner


def scenario_and_drivers_from_args(args: argparse.Namespace) -> tuple[dict, dict]:
    """(scenario, drivers) for commands without a planner; planner keys are an error there."""
    scenario_overrides, driver_overrides, planner_overrides = split_overrides(args.overrides)
    driver_overrides = mode_overrides(args.mode)[0] + driver_overrides
    if planner_overrides:
        raise ConfigError(f"planner keys have no effect here: {', '.join(planner_overrides)}")
    return _scenario(args, scenario_overrides), load_drivers(args.drivers, driver_overrides)


def inputs_from_args(args: argparse.Namespace) -> Inputs:
    """Load and validate all three; raises lc_ros.config_io.ConfigError on bad input."""
    scenario_overrides, driver_overrides, planner_overrides = split_overrides(args.overrides, args.mode)
    if getattr(args, "seed", None) is not None:
        planner_overrides.append(f"solver.seed={args.seed}")
    drivers = load_drivers(args.drivers, driver_overrides)
    return Inputs(
        _scenario(args, scenario_overrides),
        drivers,
        load_planner_settings(getattr(args, "planner", None), planner_with_prediction(planner_overrides, drivers)),
    )


def planner_with_prediction(planner_overrides: list[str], drivers: dict) -> list[str]:
    """The RSU told the nominal values of the simulator's driver classes (the paper's
    assumption), before the given planner overrides, so that a prediction.* of the user's wins."""
    return prediction_overrides(drivers) + list(planner_overrides)


def resolve_scenario(text: str | Path) -> Path:
    """A scenario YAML's path, or a shipped scenario's by name (`default`, `sumo_two_lane_changers`,
    ...: config/scenario_NAME.yaml); ConfigError naming the shipped ones for anything else."""
    path = Path(text)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    shipped = scenario_file(str(text))
    if not shipped.is_file():
        names = sorted(p.stem.removeprefix("scenario_") for p in shipped.parent.glob("scenario_*.yaml"))
        raise ConfigError(f"--scenario {text}: no such file or shipped scenario; shipped: {', '.join(names)}")
    return shipped


def _scenario(args: argparse.Namespace, overrides: list[str]) -> dict:
    path = resolve_scenario(args.scenario) if args.scenario else (scenario_file("macro") if args.macro else None)
    return load_scenario(path, overrides)

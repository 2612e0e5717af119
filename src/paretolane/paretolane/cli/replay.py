"""`paretolane replay FILE.mcap [--rate R] | --check`: republish a run, or check it against the planner core."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from lc_ros.config_io import EXIT_BAD_INPUT

from paretolane.config.inputs import add_input_arguments, inputs_from_args
from paretolane.recording.replay import check_run, replay
from paretolane.recording.runlog import unreadable_mcap_as_config_error
from paretolane.recording.signatures import run_keys_folder


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", type=Path, help="a run's MCAP file")
    parser.add_argument("--rate", type=float, default=1.0, help="sim-time rate (2 = twice as fast)")
    parser.add_argument("--check", action="store_true", help="reproduce the plan and check invariants; no graph")
    parser.add_argument(
        "--keys",
        type=Path,
        help="with --check: check every signature with these V2X keys (default: the run folder's keys/, if any)",
    )
    parser.add_argument(
        "--export-commonroad",
        dest="commonroad",
        type=Path,
        metavar="OUT.xml",
        help="write the run as a CommonRoad scenario: every vehicle a dynamic obstacle on its recorded trajectory",
    )
    add_input_arguments(parser)


def main(args: argparse.Namespace) -> int:
    if args.file.is_dir():
        print(f"paretolane replay: {args.file} is a directory, not an MCAP file", file=sys.stderr)
        return EXIT_BAD_INPUT
    if not args.file.is_file():
        print(f"paretolane replay: {args.file} not found", file=sys.stderr)
        return EXIT_BAD_INPUT
    with unreadable_mcap_as_config_error(args.file):
        return _main(args)


def _main(args: argparse.Namespace) -> int:
    if args.commonroad:  # the road's lane width: the scenario's (--scenario, as --check reads it)
        return export_commonroad(
            args.file, args.commonroad, inputs_from_args(args).scenario["lane_change"]["lane_width"]
        )
    if not args.check:
        if args.rate <= 0:
            print("paretolane replay: --rate must be > 0", file=sys.stderr)
            return EXIT_BAD_INPUT
        return replay(args.file, args.rate)
    from paretolane.recording.workzone_check import workzone_run_info

    info = workzone_run_info(args.file)
    if info is not None:  # a work-zone run over the graph (`paretolane run --scenario workzone`)
        return check_workzone_run(args.file, info, args.keys or run_keys_folder(args.file))
    inputs = inputs_from_args(args)  # ConfigError: cli.main reports it
    return check_run(args.file, inputs, args.keys or run_keys_folder(args.file))


def export_commonroad(path: Path, out: Path, lane_width: float) -> int:
    """The recorded run as a CommonRoad XML file (paretolane.peers.commonroad_scene.export_run)."""
    from paretolane.peers.commonroad_scene import export_run
    from paretolane.recording.runlog import read_run

    if not out.parent.is_dir():
        print(f"paretolane replay: --export-commonroad {out}: no such folder {out.parent}", file=sys.stderr)
        return EXIT_BAD_INPUT
    log = read_run(path)
    try:
        obstacles, steps = export_run(log, out, lane_width, f"{path}")
    except ValueError as error:
        print(f"paretolane replay: {path}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"wrote {out}: {obstacles} vehicles on their recorded trajectories, {steps} steps")
    return 0


def check_workzone_run(path: Path, info: dict, keys: Path | None = None) -> int:
    """`replay --check` of a work-zone recording: with `keys` every signature checked; a fresh RSU with the
    run's settings re-derives every answer and advice; the invariants; 0 when all hold."""
    from rsu_planner.in_process import InProcessRsu
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.workzone_scenario import load_workzone

    from paretolane.config.workzone_rsu import rsu_settings
    from paretolane.recording.workzone_check import check_workzone

    config, drivers = load_workzone(overrides=info["overrides"]), load_drivers(overrides=info["driver_overrides"])
    signatures = None
    if keys is not None:
        from paretolane.recording.signatures import check_signatures

        signatures = check_signatures(path, keys)
        print(f"{signatures.line()} (keys {keys})")
    passed, report = check_workzone(path, InProcessRsu(*rsu_settings(config, drivers, info["arm"])))
    print(report)
    return 0 if passed and (signatures is None or not signatures.rejected) else 1

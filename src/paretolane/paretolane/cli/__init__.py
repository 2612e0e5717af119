"""`paretolane`: the project's command line: the demo, the nodes' tools, planning, experiments, benchmarks."""

from __future__ import annotations

import argparse
import os
import sys

# (name, help): module paretolane.cli.<name> has add_arguments(parser) and main(args)
COMMANDS = (
    ("demo", "the main job: the paper's scenario in closed loop, selected vs baseline"),
    ("run", "one closed loop over the node graph on any scenario, recorded and checked"),
    ("smoke", "two processes exchange a TrafficState over DDS"),
    ("scenario", "validate a scenario, warm it up, print the scene at t0"),
    ("plan", "plan the lane change offline: NSGA-II front, selected and baseline"),
    ("topic", "inspect a live graph: list, info, echo, hz (like ros2 topic)"),
    ("record", "record every project topic to a rosbag2-compatible MCAP file"),
    ("replay", "republish a recorded MCAP, or --check it against the planner core"),
    ("experiment", "the paper's experiments, offline (CSV, markdown, PNG)"),
    ("bench", "benchmarks that print their figures"),
    ("keys", "make a deployment's V2X keys: a root and each signer's ECDSA P-256 key and certificate"),
)
STUDIES = (("convergence", "NSGA-II hypervolume vs generations against the exhaustive front"),)


def _register(sub, table, wanted: str | None) -> None:
    """Every command's parser; only the one asked for (`wanted`) imports its module, so that
    `paretolane --help` or a light command does not load the models of every other."""
    import importlib

    for name, text in table:
        command = sub.add_parser(name, help=text)
        if name == wanted:
            module = importlib.import_module(f"paretolane.cli.{name}")
            module.add_arguments(command)
            command.set_defaults(handler=module.main)


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser of `argv`'s command (default sys.argv[1:]); the others show their one-line help."""
    words = [word for word in (sys.argv[1:] if argv is None else argv) if not word.startswith("-")]
    parser = argparse.ArgumentParser(
        prog="paretolane",
        description="ParetoLane: cooperative, Pareto-optimal lane-change planning on ROS 2 Jazzy.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    _register(sub, COMMANDS, words[0] if words else None)
    study = sub.add_parser("study", help="solver studies (writes CSV and PNG under runs/studies/)")
    study_command = words[1] if len(words) > 1 and words[0] == "study" else None
    _register(study.add_subparsers(dest="study_command", required=True), STUDIES, study_command)
    return parser


def _warmup_error() -> type[Exception]:
    """vehicle_sim's WarmupError, imported only when an exception is being matched (an except
    clause's class is evaluated then): the models load only for commands that use them."""
    from vehicle_sim.scenario import WarmupError

    return WarmupError


def main(argv: list[str] | None = None) -> int:
    """Run a command. Bad input (ConfigError) exits 2 and an unsteady warm-up 1, both with
    the message and the command's name: one place for every command."""
    from lc_ros.config_io import EXIT_BAD_INPUT, EXIT_INTERRUPTED, ConfigError

    from paretolane.graph.dds import DdsConfigError

    args = build_parser(argv).parse_args(argv)
    try:
        return args.handler(args)
    except (ConfigError, DdsConfigError) as error:
        print(f"paretolane {args.command}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except _warmup_error() as error:
        print(f"paretolane {args.command}: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("paretolane: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the output's reader closed (`| head`): stop quietly, as Unix tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141

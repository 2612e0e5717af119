"""`paretolane study convergence`: how NSGA-II's front approaches the exhaustive one."""

from __future__ import annotations

import argparse
from pathlib import Path

from rsu_planner.problem import RESOLUTION

from paretolane.config.inputs import add_input_arguments, inputs_from_args
from paretolane.config.options import at_least
from paretolane.experiments.convergence import convergence_study


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    parser.add_argument(
        "--populations", type=at_least(int, 2), nargs="+", default=[20, 40, 60, 100], help="population sizes"
    )
    parser.add_argument("--generations", type=at_least(int, 1), default=40, help="generations per run")
    parser.add_argument("--step", type=at_least(float, RESOLUTION), default=0.5, help="exhaustive grid step")
    parser.add_argument("--out", type=Path, default=Path("runs/studies/convergence"), help="output folder")


def main(args: argparse.Namespace) -> int:
    inputs = inputs_from_args(args)  # ConfigError / WarmupError: cli.main reports them
    return convergence_study(inputs, args.populations, args.generations, args.step, args.out)

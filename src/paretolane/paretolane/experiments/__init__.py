"""`paretolane experiment scenario | sensitivity | macro | table2 | random | weights | mismatch | faults | workzone`.

The paper's §V.B, §V.D (Fig. 14, Table 2) and §V.C, randomly drawn scenarios, and the §V.B
plan over the cost weights the paper does not state (experiments.weights), and the
plan-once RSU against drivers who are not its model (experiments.mismatch), and the
plan-once against the receding-horizon RSU on deterministic faults (experiments.faults), and
the RSU serving every AV at a work-zone bottleneck on SUMO (experiments.workzone).

Each experiment calls the cores (no ROS graph), is deterministic, prints progress, and
writes CSV + markdown + PNG under runs/experiments/<name>/ with a metadata.json recording
the parameters, seed, package versions and git revision. --jobs N runs independent cells
in parallel processes (results identical for any N); --quick is the reduced version the
test suite runs.

One module per experiment; experiments.common holds what they share.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from paretolane.experiments.common import QUICK_NOTE, QUICK_SOLVER, provenance
from paretolane.experiments.executors import EXECUTORS
from paretolane.experiments.faults import faults_experiment
from paretolane.experiments.macro import macro_experiment
from paretolane.experiments.mismatch import DRAWS, MISMATCH_SEED, mismatch_experiment
from paretolane.experiments.random_draws import DRAWS_SEED, RANDOM_DRAWS, random_experiment
from paretolane.experiments.scenario import scenario_experiment
from paretolane.experiments.sensitivity import sensitivity_experiment
from paretolane.experiments.table2 import table2_experiment
from paretolane.experiments.weights import weights_experiment
from paretolane.experiments.workzone import workzone_experiment
from paretolane.inputs import add_input_arguments, inputs_from_args
from paretolane.modes import DEFAULT_MODE
from paretolane.options import at_least

EXPERIMENTS = {
    "scenario": scenario_experiment,
    "sensitivity": sensitivity_experiment,
    "macro": macro_experiment,
    "table2": table2_experiment,
    "random": random_experiment,
    "weights": weights_experiment,
    "mismatch": mismatch_experiment,
    "faults": faults_experiment,
    "workzone": workzone_experiment,
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", choices=sorted(EXPERIMENTS), help="which experiment")
    parser.add_argument("--jobs", type=at_least(int, 1), default=1, help="parallel processes for independent cells")
    parser.add_argument("--quick", action="store_true", help="reduced version (fewer generations and cells)")
    parser.add_argument("--out", type=Path, default=Path("runs/experiments"), help="parent output folder")
    parser.add_argument(
        "--n",
        type=at_least(int, 1),
        help=f"random: scenarios to draw (default {RANDOM_DRAWS}); mismatch: scenarios per setting (default {DRAWS})",
    )
    parser.add_argument(
        "--seed-draws",
        dest="seed_draws",
        type=_integers,
        help=f"random, mismatch: seed of the draws alone (default: --seed if given, else {DRAWS_SEED}, "
        f"mismatch {MISMATCH_SEED}); mismatch: several, comma-separated, pools their cases with 95 %% intervals",
    )
    parser.add_argument(
        "--executor",
        choices=EXECUTORS,
        default="pool",
        help="mismatch, workzone: where the cases run: pool (local processes, --jobs) or ray (local, or --address)",
    )
    parser.add_argument(
        "--address",
        help="with --executor ray: a running Ray cluster's address (default: start one on this machine)",
    )
    parser.add_argument(
        "--sweep",
        action="store_true",
        help="faults: vehicle 10 brakes over a grid of decelerations, onsets and durations (to a standstill); "
        "collisions of every arm, avoidable cases apart",
    )
    parser.add_argument(
        "--demand", type=_numbers(60.0, 6000.0), help="workzone: demands (veh/h), comma-separated (default 1200,1800)"
    )
    parser.add_argument(
        "--penetration", type=_numbers(0.0, 1.0), help="workzone: AV shares, comma-separated (default 0.5)"
    )
    parser.add_argument("--seeds", type=at_least(int, 1), help="workzone: SUMO seeds per cell (default 1)")
    parser.add_argument("--lanes", type=int, choices=(2, 3), help="workzone: lanes (default: the file's, 2)")
    parser.add_argument(
        "--workzone", type=Path, help="workzone: its parameter file (default: the shipped workzone.yaml)"
    )
    parser.add_argument(
        "--workzone-set", action="append", default=[], metavar="KEY=VALUE", help="workzone: a workzone.yaml override"
    )
    add_input_arguments(parser)


def _integers(text: str) -> tuple[int, ...]:
    """An argparse type: comma-separated whole numbers (seeds), each at least 0."""
    try:
        values = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not comma-separated whole numbers: {text!r}") from None
    if any(value < 0 for value in values) or len(set(values)) != len(values):
        raise argparse.ArgumentTypeError(f"{text!r}: seeds must be distinct and >= 0")
    return values


def _numbers(low: float, high: float):
    """An argparse type: comma-separated numbers within [low, high]."""

    def parse(text: str) -> tuple[float, ...]:
        try:
            values = tuple(float(part) for part in text.split(","))
        except ValueError:
            raise argparse.ArgumentTypeError(f"not comma-separated numbers: {text!r}") from None
        if not all(low <= value <= high for value in values):
            raise argparse.ArgumentTypeError(f"{text!r}: each must be within [{low:g}, {high:g}]")
        return values

    return parse


def main(args: argparse.Namespace) -> int:
    if args.quick:
        args.overrides = [*QUICK_SOLVER, *args.overrides]
    inputs = inputs_from_args(args)  # ConfigError / WarmupError: cli.main reports them
    out = args.out / (args.name if args.mode == DEFAULT_MODE else f"{args.name}-{args.mode}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "metadata.json").write_text(json.dumps(provenance(args, inputs), indent=2, default=str))
    status = EXPERIMENTS[args.name](args, inputs, out)
    summary = out / "summary.md"
    if args.quick and summary.exists():  # a reader of the summary alone must not take it for the result
        summary.write_text(QUICK_NOTE + "\n\n" + summary.read_text())
        print(QUICK_NOTE)
    return status

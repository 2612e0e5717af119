"""`paretolane experiment scenario | sensitivity | macro | table2 | random | weights | mismatch | faults | workzone
| peers`.

The paper's §V.B, §V.D (Fig. 14, Table 2) and §V.C, randomly drawn scenarios, and the §V.B
plan over the cost weights the paper does not state (experiments.weights), and the
plan-once RSU against drivers who are not its model (experiments.mismatch), and the
plan-once against the receding-horizon RSU on deterministic faults (experiments.faults), and
the RSU serving every AV at a work-zone bottleneck on SUMO (experiments.workzone), and the
RSU against the planners users would run instead: MOBIL and CommonRoad's Frenet planner
(experiments.peers).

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

from lc_ros.config_io import ConfigError

from paretolane.config.inputs import add_input_arguments, inputs_from_args
from paretolane.config.modes import DEFAULT_MODE
from paretolane.config.options import at_least
from paretolane.experiments.common import QUICK_NOTE, QUICK_SOLVER, provenance
from paretolane.experiments.executors import EXECUTORS
from paretolane.experiments.faults import faults_experiment
from paretolane.experiments.macro import macro_experiment
from paretolane.experiments.mismatch import DRAWS, MISMATCH_SEED, mismatch_experiment
from paretolane.experiments.mismatch_link import mismatch_link
from paretolane.experiments.peers import PEER_DRAWS, peers_experiment
from paretolane.experiments.random_draws import DRAWS_SEED, RANDOM_DRAWS, random_experiment
from paretolane.experiments.scenario import scenario_experiment
from paretolane.experiments.sensitivity import sensitivity_experiment
from paretolane.experiments.table2 import table2_experiment
from paretolane.experiments.weights import weights_experiment
from paretolane.experiments.workzone import workzone_experiment

# (name, run, help, the options of its own): every experiment also takes the common options
EXPERIMENTS = {
    "scenario": (scenario_experiment, "§V.B: the front, the tangent circle, selected vs leftmost (Fig. 9-10)", ()),
    "sensitivity": (sensitivity_experiment, "§V.D Fig. 14: fronts over AV_LC's speed and gap", ()),
    "macro": (macro_experiment, "§V.C: both algorithms on the 200-vehicle lane (Table 1, Fig. 11)", ()),
    "table2": (table2_experiment, "§V.D Table 2: AV time headway x minimum spacing", ()),
    "random": (random_experiment, "randomly drawn scenarios: the distribution of the improvement", ("n", "seed_draws")),
    "weights": (weights_experiment, "the §V.B plan over the simplex of the unstated cost weights", ()),
    "mismatch": (
        lambda args, inputs, out: (mismatch_link if args.link else mismatch_experiment)(args, inputs, out),
        "the plan-once and receding RSU against drivers who are not its model",
        ("n", "seed_draws", "link", "executor"),
    ),
    "faults": (
        faults_experiment,
        "plan-once against receding-horizon RSU on deterministic faults",
        ("sweep", "link", "executor"),
    ),
    "workzone": (
        workzone_experiment,
        "the RSU serving every AV at a work-zone bottleneck, on SUMO",
        ("executor", "workzone"),
    ),
    "peers": (
        peers_experiment,
        "the RSU against MOBIL and CommonRoad's Frenet planner on the same scenes, closed loop",
        ("n", "seed_draws", "executor"),
    ),
}
# each group's options and the value an experiment without them reads (its runner reads args.<dest>)
GROUP_DEFAULTS = {
    "n": {"n": None},
    "seed_draws": {"seed_draws": None},
    "executor": {"executor": "pool", "address": None},
    "sweep": {"sweep": False},
    "link": {"link": False, "channels": []},
    "workzone": {
        "demand": None,
        "penetration": None,
        "seeds": None,
        "lanes": None,
        "workzone": None,
        "workzone_set": [],
        "arms": None,
        "capacity": False,
    },
}


def _common_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--jobs", type=at_least(int, 1), default=1, help="parallel processes for independent cells")
    parser.add_argument("--quick", action="store_true", help="reduced version (fewer generations and cells)")
    parser.add_argument("--out", type=Path, default=Path("runs/experiments"), help="parent output folder")
    add_input_arguments(parser)


def _channel(text: str):
    """A --channel link (lc_ros.v2x_channel.ChannelSettings.parse), its error as argparse's one line."""
    from lc_ros.v2x_channel import ChannelSettings

    try:
        return ChannelSettings.parse(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _own_arguments(parser: argparse.ArgumentParser, name: str, group: str) -> None:
    if group == "n":
        default = {"random": RANDOM_DRAWS, "peers": PEER_DRAWS}.get(name, DRAWS)
        parser.add_argument("--n", type=at_least(int, 1), help=f"scenarios per setting (default {default})")
    elif group == "seed_draws":
        default = DRAWS_SEED if name == "random" else MISMATCH_SEED
        parser.add_argument(
            "--seed-draws", dest="seed_draws", type=_integers,
            help=f"seed of the draws alone (default: --seed if given, else {default})"
            + ("; several, comma-separated, pool their cases with 95 %% intervals" if name == "mismatch" else ""),
        )  # fmt: skip
    elif group == "executor":
        parser.add_argument(
            "--executor", choices=EXECUTORS, default="pool",
            help="where the cases run: pool (local processes, --jobs) or ray (local, or --address)",
        )  # fmt: skip
        parser.add_argument("--address", help="with --executor ray: a running Ray cluster's address (default: local)")
    elif group == "sweep":
        parser.add_argument(
            "--sweep", action="store_true",
            help="vehicle 10 brakes over a grid of decelerations, onsets and durations (to a standstill); "
            "collisions of every arm, avoidable cases apart",
        )  # fmt: skip
    elif group == "link":
        parser.add_argument(
            "--link", action="store_true",
            help="over a late and lossy RSU link (0-100 ms, 0-30 %% lost, bursts), plan once and receding, "
            "seeded: every fault (faults) or the first --n draws at driver spread 1 with noise (mismatch)",
        )  # fmt: skip
        parser.add_argument(
            "--channel", dest="channels", action="append", default=[], type=_channel, metavar="SPEC",
            help="with --link: a link to run instead of the grid, e.g. latency=0.05,jitter=0.01,loss=0.2,burst=3 "
            "(s, s, share, messages; repeatable; the ideal link is always run beside)",
        )  # fmt: skip
    elif group == "workzone":
        parser.add_argument(
            "--demand", type=_numbers(60.0, 6000.0), help="demands (veh/h), comma-separated (default 1200,1800,2400)"
        )
        parser.add_argument("--penetration", type=_numbers(0.0, 1.0), help="AV shares, comma-separated (default 0.5)")
        parser.add_argument(
            "--seeds", type=at_least(int, 1), help="seeds per cell, paired across the arms (default 5; --quick 1)"
        )
        parser.add_argument(
            "--arms", type=lambda text: [a.strip() for a in text.split(",") if a.strip()],
            help="arms, comma-separated, or all (default sumo,sumo-zipper,human,cooperative; --quick all; "
            "the others: leftmost,pareto,cooperative-fifo; sumo always)",
        )  # fmt: skip
        parser.add_argument(
            "--capacity", action="store_true",
            help="only the capacity reference C1: the zone's open lanes at saturated demand, per AV share and seed",
        )  # fmt: skip
        parser.add_argument("--lanes", type=int, choices=(2, 3), help="lanes (default: the file's, 2)")
        parser.add_argument("--workzone", type=Path, help="its parameter file (default: the shipped workzone.yaml)")
        parser.add_argument(
            "--workzone-set", action="append", default=[], metavar="KEY=VALUE", help="a workzone.yaml override"
        )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="name", required=True, metavar="EXPERIMENT")
    for name, (_, text, groups) in EXPERIMENTS.items():
        command = sub.add_parser(name, help=text, description=text)
        _common_arguments(command)
        for group in groups:
            _own_arguments(command, name, group)
        absent = (defaults for group, defaults in GROUP_DEFAULTS.items() if group not in groups)
        command.set_defaults(**{key: value for defaults in absent for key, value in defaults.items()})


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
    if args.channels and not args.link:
        raise ConfigError("--channel needs --link (the links it names replace the link campaign's grid)")
    if args.quick:
        args.overrides = [*QUICK_SOLVER, *args.overrides]
    inputs = inputs_from_args(args)  # ConfigError / WarmupError: cli.main reports them
    out = args.out / (args.name if args.mode == DEFAULT_MODE else f"{args.name}-{args.mode}")
    out.mkdir(parents=True, exist_ok=True)
    (out / "metadata.json").write_text(json.dumps(provenance(args, inputs), indent=2, default=str))
    status = EXPERIMENTS[args.name][0](args, inputs, out)
    summary = out / "summary.md"
    if args.quick and summary.exists():  # a reader of the summary alone must not take it for the result
        summary.write_text(QUICK_NOTE + "\n\n" + summary.read_text())
        print(QUICK_NOTE)
    return status

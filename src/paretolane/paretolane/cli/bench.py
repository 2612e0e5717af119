"""`paretolane bench sim|mpc|plan|replan|graph|rsu|link`: benchmarks that print their figures (never asserted)."""

from __future__ import annotations

import argparse
from pathlib import Path

from vehicle_sim.sumo_settings import BACKENDS

from paretolane.bench.graph import bench_graph
from paretolane.bench.link import bench_link
from paretolane.bench.mpc import bench_mpc
from paretolane.bench.plan import bench_plan
from paretolane.bench.replan import bench_replan
from paretolane.bench.sim import bench_sim


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rsu_planner.node_parameters import NODE_PARAMETERS as PLANNER_NODE_PARAMETERS
    from rsu_planner.plan_message import SELECTIONS
    from vehicle_sim.node_parameters import NODE_PARAMETERS

    from paretolane.config.inputs import add_input_arguments
    from paretolane.config.options import at_least, field_type
    from paretolane.demo.runs import PUBLISH_LEAD

    sub = parser.add_subparsers(dest="bench_command", required=True)
    p_sim = sub.add_parser("sim", help="platoon kernel speed on the macro variant (200 vehicles, 6000 s)")
    p_sim.add_argument("--steps", type=at_least(int, 1), help="steps to run (default: the whole 6000 s)")
    p_sim.add_argument("--reference-steps", type=at_least(int, 1), default=2000, help="steps for the scalar reference")
    p_sim.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p_sim.add_argument("--progress", action="store_true", help="print progress every 10 %%")
    p_sim.set_defaults(bench_handler=bench_sim)
    p_mpc = sub.add_parser("mpc", help="LTV-MPC tracking figures and solve times on the reference lane change")
    p_mpc.add_argument("--mpc-file", type=Path, help="tracker parameters (default: the shipped mpc.yaml)")
    p_mpc.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    p_mpc.add_argument(
        "--duration", type=at_least(float, 0.1), default=10.0, help="seconds to track (the manoeuvre is 6 s)"
    )
    p_mpc.add_argument("--plot", type=Path, help="write reference vs actual PNG here")
    p_mpc.set_defaults(bench_handler=bench_mpc)
    p_plan = sub.add_parser("plan", help="planner latency, evaluation split and vectorised/scalar ratio")
    add_input_arguments(p_plan)
    p_plan.add_argument("--runs", type=at_least(int, 1), default=5, help="plans to time (>= 5 for p50/p90)")
    p_plan.add_argument(
        "--scalar-candidates", type=at_least(int, 1), default=10, help="candidates for the scalar reference"
    )
    p_plan.add_argument(
        "--processes",
        type=field_type(PLANNER_NODE_PARAMETERS["evaluation_processes"]),
        default=1,
        help="processes sharing each population's evaluation, as the planner node's evaluation_processes "
        "(default 1: this one only)",
    )
    p_plan.set_defaults(bench_handler=bench_plan)
    p_graph = sub.add_parser(
        "graph",
        help="closed loop over the real node graph: real-time factor and wall time per phase",
        description=(
            "Start the recorder, rsu_planner, mpc_tracker and vehicle_sim as processes on a private ROS domain "
            "(loopback DDS) RUNS times on the paper's scenario; print per run the simulator's real-time factor "
            "from publishing start to t_end + 10 s and where its wall time went, check that every run gave the "
            "same plan and trajectories (exit 1 if not), then the median, min and max. Figures are printed, "
            "never asserted; the recordings go to a temporary folder."
        ),
    )
    p_graph.add_argument("--runs", type=at_least(int, 1), default=3, help="closed-loop runs (default 3)")
    p_graph.add_argument("--rule", choices=sorted(SELECTIONS), default="min_norm", help="the planner's selection rule")
    p_graph.add_argument(
        "--publish-lead",
        type=field_type(NODE_PARAMETERS["publish_lead"]),
        default=PUBLISH_LEAD,
        help="s before t0 from which the simulator publishes (as the demo)",
    )
    p_graph.add_argument(
        "--replan-interval",
        type=field_type(NODE_PARAMETERS["receding_interval"]),
        default=0.0,
        help="s of sim time between receding-horizon replans (default 0: plan once, the paper)",
    )
    p_graph.add_argument(
        "--backend", choices=BACKENDS, default=None, help="vehicle_sim's traffic engine (default: the scenario's)"
    )
    p_graph.add_argument(
        "--scenario",
        default="default",
        help="a shipped scenario's name (default, macro, sumo_scale) or a scenario YAML, for every node",
    )
    p_graph.add_argument(
        "--planner-set", action="append", default=[], metavar="KEY=VALUE", help="a planner.yaml override (repeatable)"
    )
    p_graph.add_argument(
        "--signed",
        action="store_true",
        help="every V2X and in-vehicle message signed and checked, as in the demo (keys of its own; default unsigned)",
    )
    p_graph.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: private, from the pid)")
    p_graph.set_defaults(bench_handler=bench_graph)
    p_replan = sub.add_parser(
        "replan",
        help="receding-horizon replan latency and warm-start front quality on the paper's scenario",
        description=(
            "Run the offline closed loop with the receding-horizon RSU RUNS times, run k with solver seed "
            "seed + k; print each replan's latency (p50, p90; evaluation vs the rest) and the warm front's "
            "hypervolume against a cold full plan from the same state, beside a cold plan with another seed "
            "against it (the cold plans' own spread). Figures are printed, never asserted."
        ),
    )
    add_input_arguments(p_replan)
    p_replan.add_argument(
        "--runs", type=at_least(int, 1), default=3, help="closed-loop runs, one seed each (default 3)"
    )
    p_replan.add_argument("--interval", type=at_least(float, 0.1), default=0.5, help="replan interval (s of sim time)")
    p_replan.add_argument("--duration", type=at_least(float, 1.0), default=10.0, help="s simulated from t0")
    p_replan.set_defaults(bench_handler=bench_replan)
    from paretolane.bench.rsu import __doc__ as rsu_doc
    from paretolane.bench.rsu import bench_rsu

    p_rsu = sub.add_parser(
        "rsu",
        help="bursts of 1, 5, 10, 20 simultaneous lane-change requests: queue delay, plan latency, statuses",
        description=rsu_doc.split("\n\n", 1)[1].strip(),
    )
    _add_rsu_arguments(p_rsu)
    p_rsu.set_defaults(bench_handler=bench_rsu)
    p_link = sub.add_parser(
        "link",
        help="bytes per message of each topic, bandwidth at 10 Hz, plan delivery on loopback and across namespaces",
    )
    p_link.add_argument("--messages", type=at_least(int, 5), default=50, help="plans sent per delivery measurement")
    p_link.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: private, from the pid)")
    p_link.set_defaults(bench_handler=bench_link)


def main(args: argparse.Namespace) -> int:
    return args.bench_handler(args)


def _add_rsu_arguments(parser: argparse.ArgumentParser) -> None:
    from paretolane.config.options import at_least

    parser.add_argument("--bursts", type=_positive_ints, default=[1, 5, 10, 20], help="burst sizes (default 1,5,10,20)")
    parser.add_argument(
        "--repeats", type=at_least(int, 1), default=3, help="runs per burst, a new service each (default 3)"
    )
    parser.add_argument(
        "--flood", type=at_least(int, 0), default=20_000,
        help="requests of the flood case against a real planner node, then one real (0: skip; default 20000)",
    )  # fmt: skip
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID of the flood case (default: private, leased)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="scenario override (e.g. target_lane.penetration=1.0)")  # fmt: skip


def _positive_ints(text: str) -> list[int]:
    try:
        values = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of integers: {text!r}") from None
    if not values or min(values) < 1 or max(values) > 50:
        raise argparse.ArgumentTypeError(f"burst sizes must be within [1, 50]: {text!r}")
    return values

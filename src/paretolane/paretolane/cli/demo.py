"""`paretolane demo`: the paper's default scenario in closed loop over the real node graph.

Runs the graph twice on a private ROS domain with the loopback profile: once with the
selected (tangent-circle) plan, once with the baseline (leftmost) plan. Writes
runs/<timestamp>/ (and runs/latest): run.mcap, baseline.mcap, report.json, report.md and
PNG plots. Ctrl-C or a node failure stops every process it started, and it exits non-zero
naming the failed node.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vehicle_sim.node_parameters import NODE_PARAMETERS
from vehicle_sim.sumo_settings import BACKENDS

from paretolane.config.modes import add_mode_argument
from paretolane.config.options import field_type
from paretolane.demo.runs import PUBLISH_LEAD, RUN_TIMEOUT, run_demo
from paretolane.graph.launch import UNSIGNED_HELP


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--out", type=Path, default=Path("runs"), help="parent folder of the run folder (default runs/)"
    )
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: private, from the pid)")
    parser.add_argument(
        "--timeout",
        type=field_type(RUN_TIMEOUT),
        default=RUN_TIMEOUT.default,
        help="s allowed for each closed-loop run",
    )
    add_mode_argument(parser)
    parser.add_argument(
        "--publish-lead",
        type=field_type(NODE_PARAMETERS["publish_lead"]),
        default=PUBLISH_LEAD,
        help="s before t0 from which the simulator publishes the (target-lane) traffic",
    )
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="builtin",
        help="traffic engine from t0: builtin (default) or sumo (Eclipse SUMO in vehicle_sim, libsumo; "
        "its network and routes in the run folder's sumo/)",
    )
    parser.add_argument(
        "--hosts",
        choices=("local", "ns"),
        default="local",
        help="local (default): every node on loopback; ns: rsu_planner in one private network namespace, "
        "the other nodes in another, joined by a veth pair (needs root; removed afterwards)",
    )
    parser.add_argument("--unsigned", action="store_true", help=UNSIGNED_HELP)


def main(args: argparse.Namespace) -> int:
    return run_demo(args)

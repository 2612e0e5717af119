"""`paretolane run`: one closed loop over the real node graph on any scenario, recorded and checked.

The demo runs the paper's scenario three ways; this runs the scenario you name (a shipped one,
e.g. `sumo_two_lane_changers`, or a YAML) once: recorder, rsu_planner, mpc_tracker and
vehicle_sim as processes on a private ROS domain (loopback DDS), the MCAP, the nodes' logs and
SUMO's files in the run folder; then `replay --check` on the recording (every plan re-derived,
the invariants) and one line per lane changer. Exit 0 when every plan was reproduced and every
invariant holds, 1 otherwise, 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
from datetime import UTC, datetime
from pathlib import Path

from lc_ros.config_io import EXIT_INTERRUPTED, ConfigError

from paretolane.config.inputs import resolve_scenario
from paretolane.config.modes import add_mode_argument, mode_overrides
from paretolane.config.options import field_type
from paretolane.demo.runs import RUN_TIMEOUT
from paretolane.graph.launch import UNSIGNED_HELP

RULES = ("min_norm", "leftmost", "weighted_sum")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = " ".join(__doc__.split("\n\n", 1)[1].split())
    parser.add_argument(
        "--scenario",
        default="sumo_two_lane_changers",
        help="a shipped scenario's name (default sumo_two_lane_changers; also default, macro, sumo_native, "
        "sumo_scale) or a scenario YAML, for every node",
    )
    parser.add_argument("--rule", choices=RULES, default="min_norm", help="the planner's selection rule")
    add_mode_argument(parser)
    parser.add_argument(
        "--out", type=Path, default=Path("runs/graph"), help="parent of the run folder (default runs/graph/)"
    )
    parser.add_argument(
        "--timeout", type=field_type(RUN_TIMEOUT), default=RUN_TIMEOUT.default, help="s allowed for the run"
    )
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: private, from the pid)")
    parser.add_argument("--unsigned", action="store_true", help=UNSIGNED_HELP)


def main(args: argparse.Namespace) -> int:
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    from paretolane.cli.replay import main as replay_main
    from paretolane.graph.dds import graph_env
    from paretolane.graph.launch import GraphError, node_list, run_graph, run_keys

    path = resolve_scenario(args.scenario)
    driver_overrides, planner_overrides = mode_overrides(args.mode)
    config = load_scenario(path)  # ConfigError: exit 2 naming the file and key, before anything starts
    load_planner_settings(overrides=planner_overrides)
    load_drivers(overrides=driver_overrides)
    domain, env = graph_env(args.domain_id)
    folder = args.out / datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError(f"--out {args.out}: cannot create the run folder there ({error.strerror})") from None
    extra = [f"driver_overrides:={node_list(driver_overrides)}"] if driver_overrides else []
    planner = [f"scenario_file:={path}"] + (
        [f"planner_overrides:={node_list(planner_overrides)}"] if planner_overrides else []
    )
    keys = run_keys(folder, args.unsigned)
    signed = "unsigned" if keys is None else "signed"
    what = f"{config['name']} ({args.mode} mode, {config['backend']} traffic, plans {signed})"
    print(f"paretolane run: {what} on ROS_DOMAIN_ID={domain}, output {folder}", flush=True)
    try:
        run = run_graph(
            folder / "run.mcap", env, folder / "logs", args.rule, timeout=args.timeout,
            sim_parameters=[f"scenario_file:={path}", f"sumo_folder:={folder / 'sumo'}", *extra],
            planner_parameters=planner + extra, keys=keys,
        )  # fmt: skip
    except GraphError as error:
        print(f"paretolane run: {error}\nlogs in {folder / 'logs'}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("paretolane run: interrupted; every node process stopped", file=sys.stderr)
        return EXIT_INTERRUPTED
    timing = run.timing
    print(f"closed loop: {timing['simulated_s']:.1f} s simulated, real-time factor {timing['real_time_factor']:.1f}")
    print(lane_changes(run.mcap))
    print(f"replay --check {run.mcap}:", flush=True)
    check = argparse.Namespace(
        file=run.mcap, check=True, rate=1.0, scenario=path, macro=False, drivers=None, planner=None, seed=None,
        mode=args.mode, overrides=[], keys=None, commonroad=None,
    )  # fmt: skip
    return replay_main(check)


def lane_changes(mcap: Path) -> str:
    """One line per lane changer: its plan (the last answer to it) and where it ended."""
    from paretolane.recording.runlog import read_run

    log = read_run(mcap)
    last = {}
    for plan in log.plans:
        last[plan.vehicle_id] = plan
    lines = []
    for vehicle, plan in last.items():
        j = log.column(vehicle)
        where = f"ends at y = {log.y_front[-1, j]:.2f} m, {log.v[-1, j]:.1f} m/s"
        if plan.status == 0:
            lines.append(f"  vehicle {vehicle}: plan t_start {plan.t_start:.1f} s, t_end {plan.t_end:.1f} s, "
                         f"v_end {plan.v_end:.1f} m/s; {where}")  # fmt: skip
        else:
            lines.append(f"  vehicle {vehicle}: status {plan.status} ({plan.reason}); {where}")
    return f"{len(last)} lane changer(s):\n" + "\n".join(lines)

"""`paretolane run`: one closed loop over the real node graph on any scenario, recorded and checked.

The demo runs the paper's scenario three ways; this runs the scenario you name (a shipped one,
e.g. `sumo_two_lane_changers`, or a YAML) once: recorder, rsu_planner, mpc_tracker and
vehicle_sim as processes on a private ROS domain (loopback DDS), the MCAP, the nodes' logs and
SUMO's files in the run folder; then `replay --check` on the recording (every plan re-derived,
the invariants) and one line per lane changer. Exit 0 when every plan was reproduced and every
invariant holds, 1 otherwise, 2 for bad input.

`--scenario workzone` runs the work zone instead (docs/WORKZONE.md), shortened to
`--duration`: recorder, rsu_planner (the RSU arm's planner, merge sequencing and gap advice) and
workzone_sim (SUMO's work zone, its AVs asking over the graph); then the same run offline in this
process, whose figures must equal the graph's, and `replay --check` (every plan, HELD answer and
advice re-derived; no two bodies touching, no braking beyond 9 m/s^2).
"""

from __future__ import annotations

import argparse
import sys
from datetime import UTC, datetime
from pathlib import Path

from lc_ros.config_io import EXIT_INTERRUPTED, ConfigError, Field

from paretolane.config.inputs import resolve_scenario
from paretolane.config.modes import add_mode_argument, mode_overrides
from paretolane.config.options import field_type
from paretolane.demo.runs import RUN_TIMEOUT
from paretolane.graph.launch import UNSIGNED_HELP

RULES = ("min_norm", "leftmost", "weighted_sum")
WORKZONE = "workzone"  # --scenario: the work zone over the graph
WORKZONE_ARMS = ("cooperative", "cooperative-fifo", "pareto", "leftmost")  # (paretolane.offline.workzone_run)
WORKZONE_DURATION = Field(float, 300.0, "s", "simulated time of the work zone's graph run", 61.0, 7200.0)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.description = " ".join(__doc__.split("\n\n", 1)[1].split())
    parser.add_argument(
        "--scenario",
        default="sumo_two_lane_changers",
        help="a shipped scenario's name (default sumo_two_lane_changers; also default, macro, sumo_native, "
        "sumo_scale), a scenario YAML for every node, or workzone (the work zone: its options below)",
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
    zone = parser.add_argument_group("--scenario workzone")
    zone.add_argument("--arm", choices=WORKZONE_ARMS, default="cooperative", help="the RSU arm (default cooperative)")
    zone.add_argument("--seed", type=int, default=1, help="SUMO's seed: the arrivals and the drivers (default 1)")
    zone.add_argument("--duration", type=field_type(WORKZONE_DURATION), default=WORKZONE_DURATION.default,
                      help="simulated s (default 300; the warm-up 60 s)")  # fmt: skip
    zone.add_argument("--set", dest="workzone_set", nargs="*", default=[], metavar="KEY=VALUE",
                      help="work-zone overrides (workzone.yaml keys, e.g. demand.flow=2400.0)")  # fmt: skip


def main(args: argparse.Namespace) -> int:
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    from paretolane.cli.replay import main as replay_main
    from paretolane.graph.dds import graph_env
    from paretolane.graph.launch import node_list, run_graph, run_keys

    if args.scenario == WORKZONE:
        return run_workzone(args)
    path = resolve_scenario(args.scenario)
    driver_overrides, planner_overrides = mode_overrides(args.mode)
    config = load_scenario(path)  # ConfigError: exit 2 naming the file and key, before anything starts
    load_planner_settings(overrides=planner_overrides)
    load_drivers(overrides=driver_overrides)
    domain, env = graph_env(args.domain_id)
    folder = _run_folder(args.out)
    extra = [f"driver_overrides:={node_list(driver_overrides)}"] if driver_overrides else []
    planner = [f"scenario_file:={path}"] + (
        [f"planner_overrides:={node_list(planner_overrides)}"] if planner_overrides else []
    )
    keys = run_keys(folder, args.unsigned)
    signed = "unsigned" if keys is None else "signed"
    what = f"{config['name']} ({args.mode} mode, {config['backend']} traffic, plans {signed})"
    print(f"paretolane run: {what} on ROS_DOMAIN_ID={domain}, output {folder}", flush=True)
    sim_parameters = [f"scenario_file:={path}", f"sumo_folder:={folder / 'sumo'}", *extra]
    run, failed = _graph_run(
        lambda: run_graph(
            folder / "run.mcap",
            env,
            folder / "logs",
            args.rule,
            sim_parameters,
            planner + extra,
            args.timeout,
            keys=keys,
        ),
        folder,
    )
    if run is None:
        return failed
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


def run_workzone(args: argparse.Namespace) -> int:
    """The work zone over the graph, then offline (the figures must be equal), then replay --check."""
    import json

    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.workzone_scenario import load_workzone

    from paretolane.cli.replay import check_workzone_run
    from paretolane.graph.dds import graph_env
    from paretolane.graph.launch import run_keys
    from paretolane.graph.workzone_graph import run_workzone_graph
    from paretolane.offline.workzone_run import run_workzone as offline_run
    from paretolane.recording.workzone_check import workzone_run_info

    overrides = [f"simulation.duration={args.duration!r}", "simulation.warmup=60.0", *args.workzone_set]
    config, drivers = load_workzone(overrides=overrides), load_drivers()  # ConfigError: exit 2 naming the key
    domain, env = graph_env(args.domain_id)
    folder = _run_folder(args.out)
    keys = run_keys(folder, args.unsigned)
    c = config["demand"]
    print(
        f"paretolane run: the work zone ({args.arm}, seed {args.seed}, {c['flow']:g} veh/h, AV share "
        f"{c['av_share']:g}, {args.duration:g} s, {'unsigned' if keys is None else 'signed'}) on "
        f"ROS_DOMAIN_ID={domain}, output {folder}",
        flush=True,
    )
    run, failed = _graph_run(
        lambda: run_workzone_graph(folder, env, args.arm, args.seed, config, drivers, overrides, args.timeout, keys),
        folder,
    )
    if run is None:
        return failed
    graph = run.figures
    print(f"graph run: {graph['discharge_veh_h']:.0f} veh/h discharged, {graph['rsu_requests']} requests "
          f"({graph['rsu_ok']} OK, {graph['rsu_held']} held), {graph['rsu_merged']} merged on a plan, "
          f"{graph['collisions']} collisions; {run.wall_time:.0f} s wall")  # fmt: skip
    offline = offline_run(config, drivers, args.arm, args.seed, samples=False)
    offline.pop("samples")
    offline = json.loads(json.dumps(offline, default=str))  # as the graph's figures were written
    differing = [key for key in offline if key not in NOT_SENT and not _same(offline[key], graph.get(key))]
    if differing:
        print("offline run: figures differ from the graph's: " + ", ".join(
            f"{key} {offline[key]!r} (graph {graph.get(key)!r})" for key in differing), file=sys.stderr)  # fmt: skip
    else:
        unsent = ", ".join(sorted(NOT_SENT - TIMES))
        print(f"offline run: every figure equal to the graph's (but wall times and {unsent}: not sent over the graph)")
    print(f"replay --check {run.mcap}:", flush=True)
    checked = check_workzone_run(run.mcap, workzone_run_info(run.mcap), keys)
    return 1 if differing else checked


TIMES = {"plan_p50_ms", "plan_p90_ms", "queue_delay_max_ms"}
# figures the graph cannot have: wall times, and the followers' braking against the RSU's prediction
NOT_SENT = TIMES | {"braking_pairs", "braking_excess_mean_ms2", "braking_excess_p95_ms2", "braking_beyond_1ms2_share"}


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and a != a and b != b)  # (NaN: no vehicle measured)


def _run_folder(parent: Path) -> Path:
    folder = parent / datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ConfigError(f"--out {parent}: cannot create the run folder there ({error.strerror})") from None
    return folder


def _graph_run(start, folder: Path):
    """(the graph run `start()` returns, None), or (None, its exit code) when a node failed or Ctrl-C
    stopped it, said on stderr (every node process is stopped by then)."""
    from paretolane.graph.launch import GraphError

    try:
        return start(), None
    except GraphError as error:
        print(f"paretolane run: {error}\nlogs in {folder / 'logs'}", file=sys.stderr)
        return None, 1
    except KeyboardInterrupt:
        print("paretolane run: interrupted; every node process stopped", file=sys.stderr)
        return None, EXIT_INTERRUPTED

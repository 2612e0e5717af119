"""The demo's runs: the paper's default scenario in closed loop over the real node graph.

Runs the graph twice on a private ROS domain with the loopback profile: once with the
selected (tangent-circle) plan, once with the baseline (leftmost) plan. Writes
runs/<timestamp>/ (and runs/latest): run.mcap, baseline.mcap, report.json, report.md and
PNG plots. Ctrl-C or a node failure stops every process it started, and it exits non-zero
naming the failed node.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from datetime import UTC, datetime

from lc_ros.config_io import EXIT_INTERRUPTED, ConfigError, Field
from rsu_planner.settings import load_planner_settings
from vehicle_sim.parameters import load_drivers
from vehicle_sim.scenario import load_scenario

from paretolane.config.inputs import planner_with_prediction
from paretolane.config.modes import mode_overrides
from paretolane.demo.report import finish, summarise
from paretolane.graph.dds import graph_env
from paretolane.graph.launch import GraphError, node_list, run_graph, run_keys
from paretolane.graph.netns import NamespaceError, TwoHosts, graph_placement

RUNS = (("selected", "min_norm", "run.mcap"), ("baseline", "leftmost", "baseline.mcap"))
# the third run: the receding-horizon RSU against a fault of the world (docs/PLANNER.md, ROBUSTNESS.md)
RECEDING = ("receding", "min_norm", "receding.mcap")
RECEDING_FAULT = "leader_brakes"  # vehicle 10 brakes at 6 m/s^2 one second into the lane change
RECEDING_INTERVAL = 0.5  # s of sim time between replans
PUBLISH_LEAD = 2.0  # s before t0 from which the demo's simulator publishes (the Fig. 9 plots start there)
RUN_TIMEOUT = Field(float, 600.0, "s", "wall time allowed for each closed-loop run", 1.0, 86400.0)


def run_demo(args: argparse.Namespace) -> int:
    """The demo: the selected, baseline and receding runs over the node graph; report and plots in a new run folder."""
    domain, env = graph_env(args.domain_id)  # DdsConfigError: cli.main reports it, before any folder is made
    stamp = datetime.now(UTC).strftime("%Y%m%d-%H%M%S")
    folder = args.out / stamp
    try:
        folder.mkdir(parents=True, exist_ok=True)
        latest = args.out / "latest"
        if latest.is_symlink() or latest.exists():
            latest.unlink()
        latest.symlink_to(stamp)
    except OSError as error:
        raise ConfigError(f"--out {args.out}: cannot create the run folder there ({error.strerror})") from None
    keys = run_keys(folder, args.unsigned)
    driver_overrides, planner_overrides = mode_overrides(args.mode)
    config, drivers = load_scenario(), load_drivers(overrides=driver_overrides)
    planner_overrides = planner_with_prediction(planner_overrides, drivers)
    settings = load_planner_settings(overrides=planner_overrides)
    results: dict = {
        "started": stamp,
        "domain_id": domain,
        "scenario": config["name"],
        "mode": args.mode,
        "backend": args.backend,
        "followers_listed": settings["followers"],
        "signed": keys is not None,
    }
    print(
        f"paretolane demo: {config['name']} ({args.mode} mode, {args.backend} traffic) on ROS_DOMAIN_ID={domain}, "
        f"output {folder}; plans {'unsigned' if keys is None else 'signed (ECDSA P-256, keys in keys/)'}"
    )
    drivers_param = [f"driver_overrides:={node_list(driver_overrides)}"] if driver_overrides else []
    planner_param = [f"planner_overrides:={node_list(planner_overrides)}"] if planner_overrides else []
    receding = (  # the third run's simulator and planner parameters
        [
            f"receding_interval:={RECEDING_INTERVAL}",
            f"receding_latency:={settings['replan']['latency']}",
            f"overrides:={node_list([f'fault.kind={RECEDING_FAULT}'])}",
        ],
        [f"planner_overrides:={node_list([*planner_overrides, f'replan.interval={RECEDING_INTERVAL}'])}"],
    )
    hosts = TwoHosts() if args.hosts == "ns" else contextlib.nullcontext()
    try:
        pair = hosts.__enter__()
    except NamespaceError as error:
        print(f"paretolane demo: --hosts ns: {error}", file=sys.stderr)
        return 1
    placement = graph_placement(*pair, domain, env) if pair else None
    if pair:
        rsu, vehicle = pair
        print(f"two hosts: rsu_planner in {rsu.name} ({rsu.address}), the rest in {vehicle.name} ({vehicle.address})")
    try:
        status = run_both(
            args, folder, env, results, settings, drivers, drivers_param, planner_param, placement, receding, keys
        )
    finally:
        hosts.__exit__(None, None, None)
    if status is not None:
        return status
    return finish(args, folder, results, config)


def run_both(args, folder, env, results, settings, drivers, drivers_param, planner_param, placement, receding, keys):
    """The selected and the baseline closed loop, then the receding-horizon run on a fault
    (`receding`: its simulator and planner parameters); an exit status if one failed, else None."""
    for name, rule, filename in (*RUNS, RECEDING):
        extra_sim, planner_parameters = receding if name == "receding" else ([], planner_param)
        if args.backend != "builtin":  # the RSU predicts the world that engine drives (vehicle_sim.engines)
            extra_sim = [*extra_sim, f"backend:={args.backend}", f"sumo_folder:={folder / 'sumo' / name}"]
            planner_parameters = [*planner_parameters, f"overrides:={node_list([f'backend={args.backend}'])}"]
        print(f"[{name}] starting recorder, rsu_planner ({rule}), mpc_tracker, vehicle_sim ...", flush=True)
        started = time.monotonic()
        try:
            run = run_graph(
                folder / filename,
                env,
                folder / "logs" / name,
                rule,
                timeout=args.timeout,
                sim_parameters=[f"publish_lead:={float(args.publish_lead)}", *drivers_param, *extra_sim],
                planner_parameters=planner_parameters,
                placement=placement,
                keys=keys,
            )
        except GraphError as error:
            print(f"paretolane demo: {error}", file=sys.stderr)
            return 1
        except KeyboardInterrupt:
            print("paretolane demo: interrupted; every node process stopped", file=sys.stderr)
            return EXIT_INTERRUPTED
        world = None if name == "receding" else load_scenario(overrides=[f"backend={args.backend}"])
        results[name] = summarise(name, run, settings, drivers, world)  # world: the one the RSU planned in
        if name == "receding":  # the plan-once RSU on the same fault, offline (the same code as the graph)
            from mpc_tracker.settings import load_mpc_settings

            from paretolane.experiments.fault_case import plan_once_safety

            config = load_scenario(overrides=[f"fault.kind={RECEDING_FAULT}", f"backend={args.backend}"])
            results[name]["plan_once_offline"] = plan_once_safety(
                RECEDING_FAULT, config, drivers, settings, load_mpc_settings()
            )
        print(f"[{name}] done in {time.monotonic() - started:.1f} s: {results[name]['status']}", flush=True)
    return None

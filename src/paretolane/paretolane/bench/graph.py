"""`paretolane bench graph`: the closed loop over the real node graph, timed per phase."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from vehicle_sim.scenario import load_scenario

from paretolane.report.machine import cpu_reference


def bench_graph(args: argparse.Namespace) -> int:
    """The closed loop over the real node graph, several times: real-time factor and where the wall time goes."""
    import shutil
    import tempfile

    from lc_ros.config_io import EXIT_BAD_INPUT, ConfigError
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.wall_clock import SIMULATOR_PHASES

    from paretolane.config.inputs import resolve_scenario
    from paretolane.graph.dds import graph_env
    from paretolane.graph.launch import GraphError, node_list, run_graph, run_keys
    from paretolane.recording.runlog import read_run

    try:  # checked before anything starts: exit 2 naming the file or key
        path = resolve_scenario(args.scenario)
        config = load_scenario(path, [f"backend={args.backend}"] if args.backend else [])
        load_planner_settings(overrides=args.planner_set)
    except ConfigError as error:
        print(f"paretolane bench graph: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    backend = config["backend"]
    vehicles = config["target_lane"]["vehicles"] + 1 + config["lane_change"]["obstacle_count"]
    latency = load_planner_settings()["replan"]["latency"]
    if 0 < args.replan_interval < latency:
        print(
            f"paretolane bench graph: --replan-interval {args.replan_interval:g} s is shorter than the replan "
            f"latency {latency:g} s (planner.yaml replan.latency); allowed 0 or >= {latency:g} s",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    domain, env = graph_env(args.domain_id)  # DdsConfigError: cli.main reports it
    replanning = f", replanning every {args.replan_interval:g} s (receding horizon)" if args.replan_interval > 0 else ""
    print(
        f"closed loop on ROS_DOMAIN_ID {domain}: {args.runs} runs of scenario {config['name']} "
        f"({vehicles} vehicles) on {backend} traffic, {args.rule} plan"
        f"{replanning}, publishing from t0 - {args.publish_lead:g} s to t_end + 10 s (target: real-time factor >= 20"
        f"{'; >= 10 replanning' if replanning else ''})",
        flush=True,
    )
    sim_parameters = [f"publish_lead:={float(args.publish_lead)}", f"backend:={backend}", f"scenario_file:={path}"]
    planner_parameters = [f"scenario_file:={path}"]
    planner_set = list(args.planner_set)
    if args.replan_interval > 0:
        sim_parameters.append(f"receding_interval:={args.replan_interval}")
        planner_set.append(f"replan.interval={args.replan_interval}")
    if planner_set:
        planner_parameters.append(f"planner_overrides:={node_list(planner_set)}")
    reference_before = cpu_reference()
    print(f"machine speed: a fixed Python loop takes {1e3 * reference_before:.0f} ms (lower is faster)", flush=True)
    folder = Path(tempfile.mkdtemp(prefix="paretolane-bench-graph-"))  # kept when something fails
    keys = run_keys(folder, unsigned=not args.signed)
    print("signed: every message signed and checked" if keys else "unsigned", flush=True)
    factors, seconds, reference, engine_steps = [], {phase: [] for phase in SIMULATOR_PHASES}, None, []
    for k in range(args.runs):
        try:
            run = run_graph(
                folder / f"run{k + 1}.mcap",
                env,
                folder / f"logs{k + 1}",
                args.rule,
                sim_parameters=sim_parameters,
                planner_parameters=planner_parameters,
                keys=keys,
            )
        except GraphError as error:
            print(f"paretolane bench graph: {error}\nlogs and recordings kept in {folder}", file=sys.stderr)
            return 1
        log = read_run(run.mcap)
        trajectory = (log.plan.x_coeffs, log.plan.y_coeffs, log.x_front.tobytes(), log.y_front.tobytes())
        reference = trajectory if reference is None else reference
        factors.append(run.timing["real_time_factor"])
        for phase in SIMULATOR_PHASES:
            seconds[phase].append(run.timing["seconds"].get(phase, 0.0))
        engine_steps.append(run.timing.get("engine_step_s", 0.0))
        print(
            f"  run {k + 1}: {_timing_line(run.timing)}; "
            + ("same plan and trajectories as run 1" if trajectory == reference else "DIFFERENT from run 1"),
            flush=True,
        )
        if trajectory != reference:
            print(f"paretolane bench graph: the runs differ; recordings kept in {folder}", file=sys.stderr)
            return 1
    shutil.rmtree(folder)
    factors = np.array(factors)
    print(
        f"real-time factor: median {np.median(factors):.1f}, min {factors.min():.1f}, max {factors.max():.1f} "
        f"(target >= 20)"
    )
    print(
        "median wall time per run: "
        + ", ".join(f"{p} {np.median(seconds[p]):.2f} s" for p in SIMULATOR_PHASES)
        + (f" (of stepping, SUMO's own steps {np.median(engine_steps):.2f} s)" if backend == "sumo" else "")
    )
    print(
        f"machine speed: the fixed Python loop took {1e3 * reference_before:.0f} ms before the runs, "
        f"{1e3 * cpu_reference():.0f} ms after"
    )
    return 0


def _timing_line(timing: dict) -> str:
    """One run's figures from the simulator's timing file."""
    from vehicle_sim.wall_clock import SIMULATOR_PHASES, STEPPING, WAITING_FOR_COMMAND

    commands = max(timing["laps"].get(WAITING_FOR_COMMAND, 0), 1)
    per_command = timing["seconds"].get(WAITING_FOR_COMMAND, 0.0) / commands
    per_step = timing["seconds"].get(STEPPING, 0.0) / max(timing["laps"].get(STEPPING, 0), 1)
    phases = ", ".join(f"{p} {timing['seconds'].get(p, 0.0):.2f} s" for p in SIMULATOR_PHASES)
    return (
        f"{timing['simulated_s']:.1f} s simulated in {timing['wall_s']:.2f} s: real-time factor "
        f"{timing['real_time_factor']:.1f}; {phases} ({1e3 * per_command:.2f} ms per command, "
        f"{1e3 * per_step:.2f} ms per step)"
    )

"""`paretolane bench sim|mpc|plan|replan|graph|rsu|link`: benchmarks that print their figures (never asserted)."""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

import numpy as np
from vehicle_sim.platoon import Leaders, start_history, step
from vehicle_sim.scalar_platoon import ScalarPlatoon
from vehicle_sim.scenario import load_scenario, scenario_file, warm_up
from vehicle_sim.sumo_settings import BACKENDS


def bench_sim(args: argparse.Namespace) -> int:
    config = load_scenario(scenario_file("macro"), args.overrides)
    steps = round(config["duration"] / config["dt"]) if args.steps is None else args.steps
    config["lane_change"]["t0"] = 0.0  # only to build the platoon: no warm-up steps
    config["warmup"]["spacing_tolerance"] = config["warmup"]["speed_tolerance"] = float("inf")
    state0, params, _ = warm_up(config)
    n = state0.x.shape[0]
    leader = np.arange(-1, n - 1)
    dt = config["dt"]
    external = np.zeros(n)
    print(f"platoon kernel: {n} vehicles x {steps} steps (dt {dt} s) = {n * steps / 1e6:.1f} M vehicle-steps")
    state = state0.copy()
    history = start_history(state, params, leader, dt)
    start = time.perf_counter()
    leaders = Leaders(leader, params, state.x.shape)  # the topology never changes here
    for k in range(steps):
        state, _ = step(state, params, leaders, history, dt, external)
        if args.progress and k % max(steps // 10, 1) == 0:
            print(f"  step {k}/{steps}", flush=True)
    vectorised = time.perf_counter() - start
    rate = n * steps / vectorised
    print(f"vectorised: {vectorised:.2f} s wall, {rate / 1e6:.2f} M vehicle-steps/s (target >= 2.0)")
    reference_steps = min(steps, args.reference_steps)
    scalar = ScalarPlatoon(state0.x, state0.v, state0.a, params, leader, dt)
    start = time.perf_counter()
    for _ in range(reference_steps):
        scalar.step(external)
    scalar_rate = n * reference_steps / (time.perf_counter() - start)
    print(
        f"scalar reference: {scalar_rate / 1e6:.3f} M vehicle-steps/s over {reference_steps} steps; "
        f"vectorised/scalar = {rate / scalar_rate:.1f}x"
    )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory: {peak:.0f} MiB")
    return 0


def bench_mpc(args: argparse.Namespace) -> int:
    """The paper's reference manoeuvre (3.5 m in 6 s, 20 -> 26 m/s) on the nonlinear plant."""
    from mpc_tracker.reference import reference_from_quintic
    from mpc_tracker.settings import load_mpc_settings
    from mpc_tracker.tracking import track
    from rsu_planner.quintic import lateral_coefficients, quintic_coefficients

    settings = load_mpc_settings(args.mpc_file, args.overrides)
    dt, duration = settings["sample_time"], 6.0
    x = quintic_coefficients(0.0, 20.0, 0.0, 23.0 * duration, 26.0, 0.0, duration)
    y = lateral_coefficients(3.5, duration)
    reference = reference_from_quintic(x, y, 0.0, duration, dt, settings["wheelbase"], hold_after=10.0)
    runs = {
        "nominal": np.array([0.0, 0.0, 0.0, 20.0]),
        "offset 0.3 m, 2 deg": np.array([0.0, 0.3, np.radians(2.0), 20.0]),
    }
    solve_times = []
    for name, start in runs.items():
        log = track(reference, start, settings, args.duration)
        solve_times.append(log.solve_time)
        manoeuvre = log.t <= duration + 1e-9
        lateral = log.lateral_error
        late = np.flatnonzero(np.abs(lateral) > 0.05)
        settle = f"{log.t[late[-1]] + dt:.1f} s" if late.size else "0.0 s"
        rate = np.max(np.abs(np.diff(log.command[:, 1]))) / dt
        jerk = np.max(np.abs(np.diff(log.command[:, 0]))) / dt
        bounds = f"max steering rate {rate:.3f} rad/s, max jerk {jerk:.2f} m/s^3; fallbacks {int(log.fallback.sum())}"
        if name == "nominal":
            print(
                f"{name}: lateral RMS {np.sqrt(np.mean(lateral[manoeuvre] ** 2)):.4f} m (target <= 0.05), "
                f"max {np.max(np.abs(lateral[manoeuvre])):.4f} m (<= 0.15); heading max "
                f"{np.degrees(np.max(np.abs(log.heading_error[manoeuvre]))):.3f} deg (<= 1); speed RMS "
                f"{np.sqrt(np.mean(log.speed_error[manoeuvre] ** 2)):.4f} m/s (<= 0.2); {bounds}"
            )
        else:
            print(f"{name}: |lateral error| < 0.05 m from {settle} on (target <= 2 s); {bounds}")
        if args.plot and name == "nominal":
            from mpc_tracker.plots import plot_tracking

            print(f"  plot: {plot_tracking(log, args.plot, 'LTV-MPC: 3.5 m in 6 s, 20 -> 26 m/s')}")
    times = np.concatenate(solve_times) * 1e3
    print(
        f"OSQP solve time per step over {times.size} steps: p50 {np.percentile(times, 50):.3f} ms (target <= 2), "
        f"p99 {np.percentile(times, 99):.3f} ms (target <= 10), max {times.max():.3f} ms"
    )
    return 0


def bench_plan(args: argparse.Namespace) -> int:
    """Plan latency on the paper's default scenario, evaluation split, vectorised/scalar ratio."""
    from rsu_planner.evaluation import evaluate
    from rsu_planner.parallel import SplitEvaluator
    from rsu_planner.planner import plan
    from rsu_planner.scalar_reference import evaluate_scalar
    from rsu_planner.state import planning_state
    from vehicle_sim.scenario import build_scene

    from paretolane.inputs import inputs_from_args

    inputs = inputs_from_args(args)
    state = planning_state(build_scene(inputs.scenario, inputs.drivers), inputs.scenario, inputs.planner)
    solver = inputs.planner["solver"]
    print(
        f"plan: population {solver['population']}, {solver['generations']} generations, {args.runs} runs, "
        f"evaluation in {args.processes} process(es)"
    )
    walls, evals, eval_times = [], [], []
    result = None
    with SplitEvaluator(args.processes) as evaluator:
        for run in range(args.runs):
            result = plan(state, inputs.planner, evaluator=evaluator)
            walls.append(result.wall_time)
            evals.append(result.evaluations)
            eval_times.append(result.evaluation_time)
            print(f"  run {run + 1}: {result.wall_time:.3f} s, front {len(result.front_objectives)}", flush=True)
    walls, eval_times = np.array(walls), np.array(eval_times)
    print(
        f"plan latency p50 {np.percentile(walls, 50):.3f} s, p90 {np.percentile(walls, 90):.3f} s (target p50 <= 0.1 s)"
    )
    print(
        f"evaluations per plan {evals[0]}, {np.sum(evals) / np.sum(walls):.0f} per second of wall time; "
        f"evaluation {np.mean(eval_times):.3f} s, NSGA-II's own ({solver['optimizer']}) "
        f"{np.mean(walls - eval_times):.3f} s per plan"
    )
    from rsu_planner.exhaustive import CHUNK

    rng = np.random.default_rng(0)
    scalar_set = np.round(rng.uniform([0, 3, 15, -15], [3, 8, 30, 15], (args.scalar_candidates, 4)), 1)

    def best_of(repeats: int, work) -> float:  # best of several runs, as timeit does: the least disturbed one
        times = []
        for _ in range(repeats):
            started = time.perf_counter()
            work()
            times.append(time.perf_counter() - started)
        return min(times)

    scalar = best_of(3, lambda: [evaluate_scalar(state, d, inputs.planner) for d in scalar_set]) / len(scalar_set)
    for batch in (solver["population"], CHUNK):
        decisions = np.round(rng.uniform([0, 3, 15, -15], [3, 8, 30, 15], (batch, 4)), 1)
        vectorised = best_of(5 if batch <= 200 else 2, lambda d=decisions: evaluate(state, d, inputs.planner)) / batch
        print(
            f"per candidate, batch of {batch}: vectorised {vectorised * 1e3:.3f} ms, scalar reference "
            f"{scalar * 1e3:.2f} ms (best of 3 over {len(scalar_set)} candidates): ratio {scalar / vectorised:.1f}x "
            f"(target >= 20)"
        )
    if result is not None and result.selected is not None:
        print(
            f"selected {result.selected.decisions.tolist()} "
            f"J = ({result.selected.j_lc:.3f}, {result.selected.j_tf:.3f}); "
            f"improvement over baseline {100 * result.improvement:.2f} %"
        )
    return 0


def bench_graph(args: argparse.Namespace) -> int:
    """The closed loop over the real node graph, several times: real-time factor and where the wall time goes."""
    import shutil
    import tempfile

    from lc_ros.config_io import EXIT_BAD_INPUT, ConfigError
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.wall_clock import SIMULATOR_PHASES

    from paretolane.dds import graph_env
    from paretolane.graph import GraphError, node_list, run_graph
    from paretolane.inputs import resolve_scenario
    from paretolane.runlog import read_run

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


CPU_REFERENCE_LOOPS = 2_000_000  # a fixed plain-Python workload, about 0.1-0.2 s here


def cpu_reference() -> float:
    """Seconds a fixed plain-Python loop takes (best of 3): how fast this machine is right now.

    This VM's speed moves by a third within minutes (other guests); printed beside the
    real-time factors so that runs from different moments can be compared."""
    times = []
    for _ in range(3):
        started = time.perf_counter()
        total = 0
        for i in range(CPU_REFERENCE_LOOPS):
            total += i * i
        times.append(time.perf_counter() - started)
    return min(times)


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


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from rsu_planner.node_parameters import NODE_PARAMETERS as PLANNER_NODE_PARAMETERS
    from rsu_planner.plan_message import SELECTIONS
    from vehicle_sim.node_parameters import NODE_PARAMETERS

    from paretolane.demo import PUBLISH_LEAD
    from paretolane.inputs import add_input_arguments
    from paretolane.options import at_least, field_type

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
    from paretolane.bench_rsu import __doc__ as rsu_doc
    from paretolane.bench_rsu import add_arguments as add_rsu_arguments
    from paretolane.bench_rsu import bench_rsu

    p_rsu = sub.add_parser(
        "rsu",
        help="bursts of 1, 5, 10, 20 simultaneous lane-change requests: queue delay, plan latency, statuses",
        description=rsu_doc.split("\n\n", 1)[1].strip(),
    )
    add_rsu_arguments(p_rsu)
    p_rsu.set_defaults(bench_handler=bench_rsu)
    p_link = sub.add_parser(
        "link",
        help="bytes per message of each topic, bandwidth at 10 Hz, plan delivery on loopback and across namespaces",
    )
    p_link.add_argument("--messages", type=at_least(int, 5), default=50, help="plans sent per delivery measurement")
    p_link.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: private, from the pid)")
    p_link.set_defaults(bench_handler=bench_link)


def bench_link(args: argparse.Namespace) -> int:
    from paretolane.link import bench_link as run

    return run(args)


def main(args: argparse.Namespace) -> int:
    return args.bench_handler(args)


OTHER_SEED = 1000  # offset of the seed of the second cold plan, the cold plans' own spread


def bench_replan(args: argparse.Namespace) -> int:
    """Receding-horizon replans on the paper's default scenario: latency, its split, warm vs cold front."""
    from mpc_tracker.settings import load_mpc_settings
    from rsu_planner.exhaustive import hypervolume, reference_point
    from rsu_planner.planner import plan
    from vehicle_sim.scenario import build_scene

    from paretolane.closed_loop import receding_run
    from paretolane.inputs import inputs_from_args

    inputs = inputs_from_args(args)
    settings = {**inputs.planner, "replan": {**inputs.planner["replan"], "interval": args.interval}}
    r = settings["replan"]
    print(
        f"replan: every {r['interval']:g} s of sim time, {r['generations']} generations from a warm start "
        f"({100 * r['fresh_share']:.0f} % fresh), population {settings['solver']['population']}; {args.runs} runs"
    )
    scene = build_scene(inputs.scenario, inputs.drivers)
    walls, evaluation, warm, floor, cold_walls = [], [], [], [], []

    def ratio(front, cold_front) -> float:  # hypervolume of `front` over the cold plan's, one reference point
        reference = reference_point(cold_front, front)
        cold_hv = hypervolume(cold_front, reference)
        return hypervolume(front, reference) / cold_hv if cold_hv else float("nan")

    seed = settings["solver"]["seed"]
    for run in range(args.runs):  # each run its own seed: the fronts' spread is part of the figure
        run_settings = {**settings, "solver": {**settings["solver"], "seed": seed + run}}
        _, planner = receding_run(
            scene, inputs.scenario, run_settings, load_mpc_settings(), scene.state.t + args.duration
        )
        replans = [d for d in planner.log[1:] if d.result is not None]
        for d in replans:
            walls.append(d.wall_time)
            evaluation.append(d.result.evaluation_time)
            # the warm front against a cold full plan from the same state, and the cold plan's own
            # spread: a cold plan with another seed against it
            state, phase_settings = d.planned_from
            cold = plan(state, phase_settings)
            other_seed = {**phase_settings, "solver": {**phase_settings["solver"], "seed": seed + run + OTHER_SEED}}
            cold_walls.append(cold.wall_time)
            warm.append(ratio(d.result.front_objectives, cold.front_objectives))
            floor.append(ratio(plan(state, other_seed).front_objectives, cold.front_objectives))
            print(
                f"  run {run + 1} at {d.t - scene.state.t:.1f} s {d.phase}: {1e3 * d.wall_time:.0f} ms, "
                f"warm / cold hypervolume {100 * warm[-1]:.1f} % (cold plan {1e3 * cold.wall_time:.0f} ms)",
                flush=True,
            )
    if not walls:
        print("no replan happened (the manoeuvre ended before the first replan)")
        return 1
    walls, evaluation = np.array(walls), np.array(evaluation)
    print(
        f"replan latency p50 {1e3 * np.percentile(walls, 50):.0f} ms, p90 {1e3 * np.percentile(walls, 90):.0f} ms "
        f"(target p50 <= 100 ms); evaluation {1e3 * np.mean(evaluation):.0f} ms, the rest (state, optimiser, "
        f"checks) {1e3 * np.mean(walls - evaluation):.0f} ms per replan"
    )

    def spread(values) -> str:
        v = 100 * np.array(values)
        return f"min {np.nanmin(v):.1f} %, p10 {np.nanpercentile(v, 10):.1f} %, median {np.nanmedian(v):.1f} %"

    print(f"warm / cold hypervolume over {len(warm)} replans: {spread(warm)} (target >= 98 %)")
    print(f"  a cold plan with another seed / cold: {spread(floor)} (the cold plans' own spread)")
    print(f"cold plan p50 {1e3 * np.median(cold_walls):.0f} ms (target <= 100 ms)")
    print(f"machine: fixed Python loop {1e3 * cpu_reference():.0f} ms (docs/PERFORMANCE.md)")
    return 0

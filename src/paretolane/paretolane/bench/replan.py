"""`paretolane bench replan`: the receding-horizon replans, warm against cold."""

from __future__ import annotations

import argparse

import numpy as np

from paretolane.report.machine import cpu_reference

OTHER_SEED = 1000  # offset of the seed of the second cold plan, the cold plans' own spread


def bench_replan(args: argparse.Namespace) -> int:
    """Receding-horizon replans on the paper's default scenario: latency, its split, warm vs cold front."""
    from mpc_tracker.settings import load_mpc_settings
    from rsu_planner.exhaustive import hypervolume, reference_point
    from rsu_planner.planner import plan
    from vehicle_sim.scenario import build_scene

    from paretolane.config.inputs import inputs_from_args
    from paretolane.offline.closed_loop import receding_run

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

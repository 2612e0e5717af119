"""`paretolane bench plan`: one NSGA-II plan, cold and warm."""

from __future__ import annotations

import argparse
import time

import numpy as np


def bench_plan(args: argparse.Namespace) -> int:
    """Plan latency on the paper's default scenario, evaluation split, vectorised/scalar ratio."""
    from rsu_planner.evaluation import evaluate
    from rsu_planner.parallel import SplitEvaluator
    from rsu_planner.planner import plan
    from rsu_planner.scalar_reference import evaluate_scalar
    from rsu_planner.state import planning_state
    from vehicle_sim.scenario import build_scene

    from paretolane.config.inputs import inputs_from_args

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

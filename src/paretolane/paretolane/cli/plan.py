"""`paretolane plan`: plan the lane change of a scenario offline and report the front."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from rsu_planner.planner import PlanResult, plan
from rsu_planner.problem import RESOLUTION
from rsu_planner.settings import DECISION_NAMES
from rsu_planner.state import PlanningState, planning_state
from vehicle_sim.scenario import build_scene

from paretolane.config.inputs import add_input_arguments, inputs_from_args
from paretolane.config.options import at_least


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    parser.add_argument("--json", type=Path, help="write the result (front, selected, baseline, timings) as JSON")
    parser.add_argument("--plot", type=Path, help="write the front with the tangent circle (Fig. 9a) as PNG")
    parser.add_argument(
        "--exhaustive",
        type=at_least(float, RESOLUTION),
        metavar="STEP",
        help="also evaluate the full decision grid at STEP and compare hypervolumes",
    )


def predicted_follower_braking(state: PlanningState, settings: dict, decisions) -> float:
    """The most negative acceleration any of the m followers is predicted to apply (m/s^2)."""
    from rsu_planner.evaluation import evaluate

    return float(evaluate(state, np.asarray(decisions, float)[None, :], settings).followers.a.min())


def result_dict(result: PlanResult, state: PlanningState, braking: dict[str, float]) -> dict:
    def choice(c):
        if c is None:
            return None
        return {
            "predicted_min_follower_accel_m_s2": braking["selected" if c is result.selected else "baseline"],
            "decisions": dict(zip(DECISION_NAMES, map(float, c.decisions), strict=True)),
            "t_start": state.t0 + float(c.decisions[0]),
            "t_end": state.t0 + float(c.decisions[0] + c.decisions[1]),
            "j_lc": c.j_lc,
            "j_tf": c.j_tf,
            "total": c.total,
        }

    return {
        "status": result.status,
        "reason": result.reason,
        "rule": result.rule,
        "t0": state.t0,
        "selected": choice(result.selected),
        "baseline": choice(result.baseline),
        "improvement_percent": 100 * result.improvement if result.selected else None,
        "tangent_circle_radius": result.selected.norm if result.selected else None,
        "front": {"decisions": result.front_decisions.tolist(), "objectives": result.front_objectives.tolist()},
        "evaluations": result.evaluations,
        "wall_time_s": result.wall_time,
        "evaluation_time_s": result.evaluation_time,
    }


def print_summary(result: PlanResult, state: PlanningState, braking: dict[str, float], limit: float) -> None:
    print(f"status {result.status}" + (f": {result.reason}" if result.reason else ""))
    print(
        f"evaluations {result.evaluations}, wall {result.wall_time:.3f} s "
        f"(evaluation {result.evaluation_time:.3f} s, pymoo {result.wall_time - result.evaluation_time:.3f} s)"
    )
    if result.selected is None:
        return
    print(
        f"front: {len(result.front_objectives)} points, J_LC {result.front_objectives[:, 0].min():.3f}.."
        f"{result.front_objectives[:, 0].max():.3f}, J_TF {result.front_objectives[:, 1].min():.3f}.."
        f"{result.front_objectives[:, 1].max():.3f}"
    )
    columns = ("wait s", "dur s", "v_end", "offset", "t_start", "t_end", "J_LC", "J_TF", "total")
    widths = (7, 6, 6, 7, 8, 8, 8, 8, 8)
    header = f"{'':10} " + " ".join(f"{c:>{w}}" for c, w in zip(columns, widths, strict=True))
    print(header)
    for name, c in (("selected", result.selected), ("baseline", result.baseline)):
        w, d, v, o = c.decisions
        print(
            f"{name:10} {w:7.1f} {d:6.1f} {v:6.1f} {o:7.1f} {state.t0 + w:8.1f} {state.t0 + w + d:8.1f} "
            f"{c.j_lc:8.3f} {c.j_tf:8.3f} {c.total:8.3f}"
        )
    print(
        f"tangent circle radius {result.selected.norm:.3f}; "
        f"total cost reduction vs baseline {100 * result.improvement:.2f} %"
    )
    print(
        f"predicted strongest follower braking: selected {braking['selected']:.2f}, baseline "
        f"{braking['baseline']:.2f} m/s^2 (follower_decel_max {limit:g})"
    )


def plot_front(
    result: PlanResult, out: Path, exhaustive: np.ndarray | None = None, title: str = "Pareto front"
) -> Path:
    from paretolane.report.plots import front_plot

    selected = (result.selected.j_lc, result.selected.j_tf) if result.selected else None
    baseline = (result.baseline.j_lc, result.baseline.j_tf) if result.baseline else None
    return front_plot(result.front_objectives, selected, baseline, out, title, exhaustive)


def main(args: argparse.Namespace) -> int:
    inputs = inputs_from_args(args)  # ConfigError / WarmupError: cli.main reports them
    scene = build_scene(inputs.scenario, inputs.drivers)
    state = planning_state(scene, inputs.scenario, inputs.planner)
    s = inputs.planner["solver"]
    print(
        f"planning at t0 = {state.t0:.1f} s: NSGA-II population {s['population']}, "
        f"{s['generations']} generations, seed {s['seed']}"
    )
    result = plan(state, inputs.planner)
    braking = {}
    if result.selected is not None:
        for name, choice in (("selected", result.selected), ("baseline", result.baseline)):
            braking[name] = predicted_follower_braking(state, inputs.planner, choice.decisions)
    print_summary(result, state, braking, inputs.planner["constraints"]["follower_decel_max"])
    data = result_dict(result, state, braking)
    exhaustive = None
    if args.exhaustive:
        from rsu_planner.exhaustive import exhaustive_front, hypervolume, reference_point

        started = time.perf_counter()

        def progress(done: int, total: int) -> None:
            print(f"  exhaustive: {done}/{total} candidates", flush=True)

        _, exhaustive, count = exhaustive_front(state, inputs.planner, args.exhaustive, progress)
        ref = reference_point(exhaustive, result.front_objectives)
        ratio = hypervolume(result.front_objectives, ref) / max(hypervolume(exhaustive, ref), 1e-300)
        print(
            f"exhaustive grid at step {args.exhaustive}: {count} candidates, front of {len(exhaustive)} in "
            f"{time.perf_counter() - started:.1f} s; hypervolume NSGA-II / exhaustive = {ratio:.4f} "
            f"(ref {ref.round(3).tolist()})"
        )
        data["exhaustive"] = {
            "step": args.exhaustive,
            "candidates": count,
            "front": exhaustive.tolist(),
            "hypervolume_ratio": ratio,
            "reference_point": ref.tolist(),
        }
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(data, indent=2))
        print(f"wrote {args.json}")
    if args.plot and result.selected is not None:
        print(f"wrote {plot_front(result, args.plot, exhaustive, title=inputs.scenario['name'])}")
    return 0 if result.status == "OK" else 1

"""`paretolane study convergence`: how NSGA-II's front approaches the exhaustive one.

For each population size, NSGA-II runs for the largest number of generations with the
feasible front of every generation recorded; each front's hypervolume is divided by the
exhaustive grid front's (same reference point). Writes a CSV and a PNG (hypervolume
ratio against generations, and against wall time) from which the shipped solver
defaults were chosen (docs/PLANNER.md).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from rsu_planner.exhaustive import exhaustive_front, hypervolume, reference_point
from rsu_planner.planner import non_dominated, plan
from rsu_planner.problem import RESOLUTION
from rsu_planner.state import planning_state
from vehicle_sim.plots import pyplot, save_figure
from vehicle_sim.scenario import build_scene

from paretolane.experiments.common import write_csv
from paretolane.inputs import add_input_arguments, inputs_from_args
from paretolane.options import at_least


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input_arguments(parser)
    parser.add_argument(
        "--populations", type=at_least(int, 2), nargs="+", default=[20, 40, 60, 100], help="population sizes"
    )
    parser.add_argument("--generations", type=at_least(int, 1), default=40, help="generations per run")
    parser.add_argument("--step", type=at_least(float, RESOLUTION), default=0.5, help="exhaustive grid step")
    parser.add_argument("--out", type=Path, default=Path("runs/studies/convergence"), help="output folder")


def main(args: argparse.Namespace) -> int:
    inputs = inputs_from_args(args)  # ConfigError / WarmupError: cli.main reports them
    scene = build_scene(inputs.scenario, inputs.drivers)
    state = planning_state(scene, inputs.scenario, inputs.planner)
    args.out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    print(f"exhaustive front at step {args.step} ...", flush=True)
    _, exhaustive, count = exhaustive_front(state, inputs.planner, args.step)
    print(f"  {count} candidates, {len(exhaustive)} on the front, {time.perf_counter() - started:.0f} s", flush=True)
    runs = {}
    for population in args.populations:
        settings = {
            **inputs.planner,
            "solver": {**inputs.planner["solver"], "population": population, "generations": args.generations},
        }
        result = plan(state, settings, keep_history=True)
        fronts = [f[non_dominated(f)] if len(f) else f for f in result.history]
        runs[population] = (fronts, result.wall_time)
        print(f"  population {population}: {args.generations} generations in {result.wall_time:.2f} s", flush=True)
    reference = reference_point(exhaustive, *[f for fronts, _ in runs.values() for f in fronts if len(f)])
    exhaustive_hv = hypervolume(exhaustive, reference)
    rows = []
    for population, (fronts, wall) in runs.items():
        for generation, front in enumerate(fronts, start=1):
            ratio = hypervolume(front, reference) / exhaustive_hv
            rows.append((population, generation, wall * generation / len(fronts), ratio))
    write_csv(args.out / "convergence.csv", ["population", "generation", "wall_time_s", "hypervolume_ratio"], rows)
    _plot(rows, args.out / "convergence.png", count, args.step)
    print(f"wrote {args.out / 'convergence.csv'} and {args.out / 'convergence.png'}")
    for population in runs:
        mine = [r for r in rows if r[0] == population]
        first = next((r for r in mine if r[3] >= 0.99), None)
        print(
            f"  population {population}: hypervolume >= 99 % of exhaustive from generation "
            f"{first[1] if first else 'never'}" + (f" ({first[2]:.2f} s)" if first else "")
        )
    return 0


def _plot(rows, out: Path, count: int, step: float) -> None:
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.5))
    for population in sorted({r[0] for r in rows}):
        mine = np.array([r[1:] for r in rows if r[0] == population])
        left.plot(mine[:, 0], mine[:, 2], label=f"population {population}")
        right.plot(mine[:, 1], mine[:, 2], label=f"population {population}")
    for ax in (left, right):
        ax.axhline(0.99, color="k", linestyle=":", label="99 % of exhaustive")
        ax.set_ylabel("hypervolume / exhaustive")
        ax.set_ylim(0.8, 1.02)
        ax.grid(True, alpha=0.3)
    left.set_xlabel("generation")
    right.set_xlabel("wall time (s, approximate)")
    left.legend(fontsize=8)
    fig.suptitle(f"NSGA-II convergence against the exhaustive front ({count} candidates, step {step})")
    save_figure(fig, out)

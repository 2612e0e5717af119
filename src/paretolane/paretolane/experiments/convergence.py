"""`paretolane study convergence`: how NSGA-II's front approaches the exhaustive one.

For each population size, NSGA-II runs for the largest number of generations with the
feasible front of every generation recorded; each front's hypervolume is divided by the
exhaustive grid front's (same reference point). Writes a CSV and a PNG (hypervolume
ratio against generations, and against wall time) from which the shipped solver
defaults were chosen (docs/PLANNER.md).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from rsu_planner.exhaustive import exhaustive_front, hypervolume, reference_point
from rsu_planner.planner import non_dominated, plan
from rsu_planner.state import planning_state
from vehicle_sim.plots import pyplot, save_figure
from vehicle_sim.scenario import build_scene

from paretolane.experiments.common import write_csv


def convergence_study(inputs, populations: list[int], generations: int, step: float, out: Path) -> int:
    """Fronts of NSGA-II per population against the exhaustive front at `step`: CSV and PNG in `out`."""
    scene = build_scene(inputs.scenario, inputs.drivers)
    state = planning_state(scene, inputs.scenario, inputs.planner)
    out.mkdir(parents=True, exist_ok=True)
    started = time.perf_counter()
    print(f"exhaustive front at step {step} ...", flush=True)
    _, exhaustive, count = exhaustive_front(state, inputs.planner, step)
    print(f"  {count} candidates, {len(exhaustive)} on the front, {time.perf_counter() - started:.0f} s", flush=True)
    runs = {}
    for population in populations:
        settings = {
            **inputs.planner,
            "solver": {**inputs.planner["solver"], "population": population, "generations": generations},
        }
        result = plan(state, settings, keep_history=True)
        fronts = [f[non_dominated(f)] if len(f) else f for f in result.history]
        runs[population] = (fronts, result.wall_time)
        print(f"  population {population}: {generations} generations in {result.wall_time:.2f} s", flush=True)
    reference = reference_point(exhaustive, *[f for fronts, _ in runs.values() for f in fronts if len(f)])
    exhaustive_hv = hypervolume(exhaustive, reference)
    rows = []
    for population, (fronts, wall) in runs.items():
        for generation, front in enumerate(fronts, start=1):
            ratio = hypervolume(front, reference) / exhaustive_hv
            rows.append((population, generation, wall * generation / len(fronts), ratio))
    write_csv(out / "convergence.csv", ["population", "generation", "wall_time_s", "hypervolume_ratio"], rows)
    _plot(rows, out / "convergence.png", count, step)
    print(f"wrote {out / 'convergence.csv'} and {out / 'convergence.png'}")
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

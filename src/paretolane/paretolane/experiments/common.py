"""What the experiments share: cells run in parallel, a plan run offline, safety figures,
provenance, CSV writing, progress."""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from importlib import metadata
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from lc_ros.config_io import ConfigError
from rsu_planner.planner import plan
from rsu_planner.quintic import evaluate as polyval
from rsu_planner.state import planning_state
from rsu_planner.trajectory import lane_change_motion
from vehicle_sim.metrics.safety import run_safety
from vehicle_sim.run import run_scene
from vehicle_sim.scenario import WarmupError, build_scene

from paretolane.config.inputs import inputs_from_args
from paretolane.offline.closed_loop import plan_record, scene_log
from paretolane.recording.runlog import RunLog

QUICK_SOLVER = ["solver.population=20", "solver.generations=6"]

QUICK_NOTE = (
    "**Smoke run** (`--quick`: NSGA-II population 20 for 6 generations, fewer cells): it checks that the "
    "experiment runs, its figures are not the experiment's result; run without --quick for those."
)

PAPER_V_B = {
    "radius": 36.81,
    "j_lc": 14.11,
    "j_tf": 34.00,
    "total": 48.11,
    "reduction_percent": 12.22,
    "t_start": 300.6,
    "t_end": 306.6,
    "v_end": 26.0,
    "peak_lateral_speed": 1.1,
}

PROGRESS_COLUMNS = 100  # characters of the progress bar's line on a terminal
PROGRESS_TEXT = 40  # characters of the last task's label beside it


def provenance(args: argparse.Namespace, inputs) -> dict:
    root = Path(__file__).resolve()
    try:
        revision = (
            subprocess.run(
                ["git", "rev-parse", "HEAD"], cwd=root.parent, capture_output=True, text=True, timeout=10
            ).stdout.strip()
            or "unknown"
        )
    except OSError:
        revision = "unknown"
    versions = {name: metadata.version(name) for name in ("numpy", "scipy", "pymoo", "osqp", "matplotlib")}
    return {
        "command": sys.argv,
        "git_revision": revision,
        "versions": versions,
        "quick": args.quick,
        "jobs": args.jobs,
        "scenario": inputs.scenario,
        "drivers": inputs.drivers,
        "planner": inputs.planner,
    }


def write_summary(out: Path, text: str) -> None:
    """summary.md of an experiment, and the same text on the terminal."""
    (out / "summary.md").write_text(text)
    print(text.rstrip("\n"))


def write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


class SerialPool:
    """ProcessPoolExecutor's interface, run in this process (--jobs 1)."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def submit(self, function, *args):
        return SimpleNamespace(result=lambda: function(*args))


class Progress:
    """A campaign's progress: one tqdm bar with its ETA on a terminal; elsewhere (CI logs) one
    plain line per finished task. `step(text)` as each one ends."""

    def __init__(self, total: int):
        self.total, self.done, self.started = total, 0, time.monotonic()
        self.bar = None
        if _terminal_columns() > 0:  # a terminal that has a size (a pty of 0 x 0 shows tqdm nothing)
            from tqdm import tqdm

            self.bar = tqdm(total=total, ncols=PROGRESS_COLUMNS, file=sys.stdout, leave=True)

    def step(self, text: str) -> None:
        self.done += 1
        if self.bar is not None:
            self.bar.set_postfix_str(text[:PROGRESS_TEXT], refresh=False)
            self.bar.update(1)
            if self.done == self.total:
                self.bar.close()
            return
        elapsed = time.monotonic() - self.started
        eta = elapsed / self.done * (self.total - self.done)
        print(f"  [{self.done}/{self.total}] {text} ({elapsed:.1f} s, ETA {eta:.0f} s)", flush=True)


def _terminal_columns() -> int:
    if not sys.stdout.isatty():
        return 0
    try:
        return os.get_terminal_size(sys.stdout.fileno()).columns
    except (OSError, ValueError):
        return 0


def run_cells(args, cells) -> list[tuple]:
    """Plan every (label, inputs) cell, in parallel with --jobs; results in cell order."""
    results, bar = [], Progress(len(cells))
    with ProcessPoolExecutor(max_workers=args.jobs) if args.jobs > 1 else SerialPool() as pool:
        futures = [pool.submit(plan_cell, cell_inputs) for _, cell_inputs in cells]
        for (label, _), future in zip(cells, futures, strict=True):
            try:
                cell = future.result()
            except (ConfigError, WarmupError) as error:
                cell = {"status": "REJECTED", "reason": str(error), "front": []}
            results.append((label, cell))
            bar.step(f"{label}: {cell['status']}")
    return results


def cell_inputs(args, overrides: list[str]):
    cell_args = argparse.Namespace(**vars(args))
    cell_args.overrides = [*args.overrides, *overrides]
    return inputs_from_args(cell_args)


def plan_cell(inputs) -> dict:
    """One planning cell: scene, plan, and the figures the experiments tabulate (picklable)."""
    scene = build_scene(inputs.scenario, inputs.drivers)
    state = planning_state(scene, inputs.scenario, inputs.planner)
    result = plan(state, inputs.planner)
    out = {
        "status": result.status,
        "reason": result.reason,
        "front": result.front_objectives.tolist(),
        "front_decisions": result.front_decisions.tolist(),
        "wall_time": result.wall_time,
        "headway_av": scene.warmup.mean_headway_av,
        "headway_hv": scene.warmup.mean_headway_hv,
    }
    if result.selected is not None:
        out.update(
            selected=[result.selected.j_lc, result.selected.j_tf],
            baseline=[result.baseline.j_lc, result.baseline.j_tf],
            selected_decisions=result.selected.decisions.tolist(),
            baseline_decisions=result.baseline.decisions.tolist(),
            improvement=100 * result.improvement,
            safety=plan_safety(inputs, result, state, scene),
        )
    return out


def plan_safety(inputs, result, state, scene) -> dict:
    """run_safety of the selected and the baseline plan, each run offline with AV_LC on its quintic."""
    return {
        name: run_safety(offline_run(inputs, choice, state, scene), inputs.drivers, state.t0)
        for name, choice in (("selected", result.selected), ("baseline", result.baseline))
    }


def safety_summary(cells: list[dict]) -> list[str]:
    """Markdown lines: over every planned cell, the strongest follower braking and the event
    counts, for the selected and the baseline plans (each run offline on its quintic)."""
    lines = ["", "Safety, each plan run offline with AV_LC on its quintic (every target-lane follower):", ""]
    for name in ("selected", "baseline"):
        runs = [cell["safety"][name] for cell in cells if "safety" in cell]
        if not runs:
            continue
        worst = min(r["min_follower_accel_m_s2"] for r in runs)
        counts = [
            sum(r[key] for r in runs) for key in ("hard_braking_events", "emergency_braking_events", "collisions")
        ]
        lines.append(
            f"- {name}: strongest follower braking {worst:.2f} m/s^2 over {len(runs)} cells; hard braking events "
            f"{counts[0]}, emergency braking events {counts[1]}, collisions {counts[2]}"
        )
    return lines


def offline_run(inputs, choice, state, scene) -> RunLog:
    """The scene run to t0 + horizon with AV_LC on a chosen plan's quintic, as a RunLog for the
    plots and the safety figures."""
    follow, t_start, motion = prescribed_motion(state, choice)
    run = run_scene(scene, inputs.scenario, t_end=state.t0 + state.steps * state.dt, motion=follow, t_start=t_start)
    plan = plan_record(state.t0, t_start, choice.decisions[1], motion)
    return scene_log(scene, inputs.scenario, run.t, run.x, run.v, run.a, run.jerk, run.y_av_lc, plan)


def prescribed_motion(state, choice):
    """AV_LC's motion t -> (x, y, v, a) for a chosen plan (the quintic, then lane keeping at v_end, as
    the planner predicts), its t_start, and the plan's Motion."""
    motion = lane_change_motion(state, choice.decisions[None, :])
    xc, yc = motion.x_coeffs[0], motion.y_coeffs[0]
    t_start, duration, v_end = state.t0 + choice.decisions[0], choice.decisions[1], choice.decisions[2]

    def at(c, tau, d=0) -> float:
        return float(np.ravel(polyval(c, tau, d))[0])

    def follow(t):
        tau = min(max(t - t_start, 0.0), duration)
        after = max(t - t_start - duration, 0.0)
        if after > 0:
            return at(xc, tau) + v_end * after, at(yc, tau), v_end, 0.0
        return at(xc, tau), at(yc, tau), at(xc, tau, 1), at(xc, tau, 2)

    return follow, t_start, motion


def trajectories_safety(run, scene) -> dict:
    """Braking and collisions of an offline run (run_scene's Trajectories) from t0, for the
    target-lane vehicles behind AV_LC."""
    from vehicle_sim.metrics.braking import EMERGENCY, HARD

    behind = [j for j in scene.target_lane if scene.state.x[j] < scene.state.x[scene.av_lc]]
    return {
        "min_follower_accel_m_s2": float(run.a[:, behind].min()),
        "hard_braking_events": sum(e.kind == HARD for e in run.braking),
        "emergency_braking_events": sum(e.kind == EMERGENCY for e in run.braking),
        "collisions": len(run.collisions),
    }


def event_counts(safety: dict) -> str:
    return "{hard_braking_events} / {emergency_braking_events}, {collisions}".format(**safety)

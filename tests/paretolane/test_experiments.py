"""--quick versions of the experiments: outputs' structure and invariants that hold by construction."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
from rsu_planner.planner import non_dominated


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "experiment", *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def test_scenario_quick(tmp_path):
    result = run("scenario", "--quick", "--out", str(tmp_path), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    out = tmp_path / "scenario"
    summary = json.loads((out / "summary.json").read_text())
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["quick"] and "pymoo" in meta["versions"] and meta["planner"]["solver"]["generations"] == 6
    with (out / "front.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    front = np.array([[float(r["j_lc"]), float(r["j_tf"])] for r in rows])
    assert len(non_dominated(front)) == len(front)  # mutually non-dominated
    norms = np.hypot(front[:, 0], front[:, 1])
    assert summary["ours"]["radius"] == pytest.approx(norms.min())  # selected: smallest norm
    assert summary["baseline"]["j_lc"] == pytest.approx(front[:, 0].min())  # baseline: smallest J_LC
    assert summary["ours"]["peak_lateral_speed"] == pytest.approx(
        1.875 * 3.5 / summary["selected_decisions"][1], rel=1e-3
    )
    for name in ("front.png", "trajectories.png", "av_lc.png", "summary.md"):
        assert (out / name).stat().st_size > 500


@pytest.mark.slow
def test_sensitivity_quick_same_for_any_jobs(tmp_path):
    one = run("sensitivity", "--quick", "--jobs", "1", "--out", str(tmp_path / "a"), cwd=tmp_path)
    two = run("sensitivity", "--quick", "--jobs", "2", "--out", str(tmp_path / "b"), cwd=tmp_path)
    assert one.returncode == 0 and two.returncode == 0, one.stderr + two.stderr
    table = (tmp_path / "a" / "sensitivity" / "sensitivity.csv").read_text()
    assert table == (tmp_path / "b" / "sensitivity" / "sensitivity.csv").read_text()
    assert "[4/4]" in one.stdout and (tmp_path / "a" / "sensitivity" / "fronts.png").exists()


def test_experiment_bad_input(tmp_path):
    result = run("scenario", "--set", "lane_change.speed=-2", "--out", str(tmp_path), cwd=tmp_path)
    assert result.returncode == 2 and "lane_change.speed: -2.0 out of range" in result.stderr


@pytest.mark.slow
def test_macro_table2_random_quick(tmp_path):
    macro = run("macro", "--quick", "--out", str(tmp_path), cwd=tmp_path)
    assert macro.returncode == 0, macro.stderr
    summary = json.loads((tmp_path / "macro" / "summary.json").read_text())
    with (tmp_path / "macro" / "table1.csv").open() as handle:
        table1 = list(csv.DictReader(handle))
    for name in ("existing", "proposed"):
        s = summary[name]
        # the summary's totals are the per-vehicle rows of table1.csv, summed
        assert s["distance_m"] == pytest.approx(sum(float(r[f"{name}_distance_m"]) for r in table1), abs=0.1)
        assert s["time_s"] == pytest.approx(sum(float(r[f"{name}_time_s"]) for r in table1), abs=0.1)
        assert s["ttt_with_lc_s"] > s["ttt_without_lc_s"]  # the 20 m/s AV_LC delays the rear vehicles
        assert s["safety"]["collisions"] == 0 and s["safety"]["emergency_braking_events"] == 0
    assert (tmp_path / "macro" / "heatmap_proposed.png").exists() and (tmp_path / "macro" / "table1.csv").exists()
    table2 = run("table2", "--quick", "--jobs", "2", "--out", str(tmp_path), cwd=tmp_path)
    assert table2.returncode == 0, table2.stderr
    with (tmp_path / "table2" / "table2.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 4 and all(r["status"] == "OK" for r in rows)
    assert float(rows[-1]["av_headway_s"]) > float(rows[0]["av_headway_s"])  # T 2.5 s, s1 15 m vs T 1 s, s1 7 m
    random = run("random", "--quick", "--out", str(tmp_path), cwd=tmp_path)
    assert random.returncode == 0, random.stderr
    assert "4 drawn" in (tmp_path / "random" / "summary.md").read_text()
    for name in ("macro", "table2", "random"):  # a quick summary says it is a smoke run, first
        assert (tmp_path / name / "summary.md").read_text().startswith("**Smoke run** (`--quick`")


def test_weights_quick_grid_and_reductions(tmp_path):
    from paretolane.experiments.weights import simplex_grid

    grid = simplex_grid(0.5)
    assert len(grid) == 6 and all(sum(w) == pytest.approx(1.0) and min(w) >= 0 for w in grid)
    assert len(simplex_grid(0.1)) == 66
    with pytest.raises(ValueError, match="divide 1"):
        simplex_grid(0.3)
    result = run("weights", "--quick", "--out", str(tmp_path), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    with (tmp_path / "weights" / "weights.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert [(float(r["w_comfort"]), float(r["w_efficiency"]), float(r["w_safety"])) for r in rows] == grid
    for r in rows:
        assert r["status"] == "OK"
        assert float(r["base_j_lc"]) <= float(r["sel_j_lc"]) + 1e-12  # the baseline is the leftmost point
    # one cell against `paretolane plan` with the same weights and solver: another path to the same plan
    cell = next(r for r in rows if (float(r["w_comfort"]), float(r["w_safety"])) == (0.5, 0.5))
    weights = ["costs.w_comfort=0.5", "costs.w_efficiency=0.0", "costs.w_safety=0.5"]
    solver = ["solver.population=20", "solver.generations=6"]
    plan = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "plan", "--json", str(tmp_path / "p.json")]
        + [a for k in weights + solver for a in ("--set", k)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert plan.returncode == 0, plan.stderr
    planned = json.loads((tmp_path / "p.json").read_text())
    assert float(cell["reduction_percent"]) == pytest.approx(planned["improvement_percent"], abs=1e-6)
    assert float(cell["sel_j_lc"]) == pytest.approx(planned["selected"]["j_lc"], abs=1e-6)
    assert (tmp_path / "weights" / "weights.png").stat().st_size > 500
    assert "Paper: reduction 12.22 %" in (tmp_path / "weights" / "summary.md").read_text()
    assert json.loads((tmp_path / "weights" / "metadata.json").read_text())["quick"] is True

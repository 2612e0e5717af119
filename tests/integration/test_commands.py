"""The commands' working paths that had no test: benchmarks and a study at tiny sizes (their
printed figures parse), the schema, an unsteady warm-up, replay --check on a changed
planner, and results identical for any --jobs."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from conftest import REPO_ROOT

LOG = REPO_ROOT / "tests" / "data" / "paper_default_selected.mcap"


def cli(*args: str, cwd, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "paretolane.cli", *args], capture_output=True, text=True, timeout=timeout, cwd=cwd
    )


def number(pattern: str, text: str) -> float:
    match = re.search(pattern, text)
    assert match, f"{pattern!r} not in:\n{text}"
    return float(match.group(1))


def test_bench_plan_prints_latency_and_the_scalar_ratio(tmp_path):
    result = cli("bench", "plan", "--runs", "2", "--scalar-candidates", "2", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    assert number(r"plan latency p50 ([\d.]+) s", out) > 0 and "front 32" in out
    assert number(r"batch of 60: vectorised [\d.]+ ms, scalar reference [\d.]+ ms .*ratio ([\d.]+)x", out) > 1
    assert "selected [0.0, 3.6, 25.1, 3.1] J = (1.805, 9.056); improvement over baseline 18.59 %" in out


def test_bench_sim_and_mpc_print_their_figures(tmp_path):
    sim = cli("bench", "sim", "--steps", "50", "--reference-steps", "5", cwd=tmp_path)
    assert sim.returncode == 0, sim.stderr
    assert "200 vehicles x 50 steps" in sim.stdout and number(r"vectorised/scalar = ([\d.]+)x", sim.stdout) > 1
    assert number(r"peak resident memory: (\d+) MiB", sim.stdout) > 0
    mpc = cli("bench", "mpc", cwd=tmp_path)
    assert mpc.returncode == 0, mpc.stderr
    assert number(r"nominal: lateral RMS ([\d.]+) m", mpc.stdout) == pytest.approx(0.0053, abs=1e-4)
    assert number(r"OSQP solve time per step over (\d+) steps", mpc.stdout) == 202
    assert "fallbacks 0" in mpc.stdout


def test_study_convergence_at_a_tiny_size(tmp_path):
    out = tmp_path / "study"
    result = cli(
        "study", "convergence", "--populations", "8", "--generations", "2", "--step", "3.0", "--out", str(out),
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    rows = (out / "convergence.csv").read_text().splitlines()
    assert len(rows) >= 3 and rows[0].startswith("population") and (out / "convergence.png").stat().st_size > 500


def test_scenario_schema_lists_every_key_with_default_unit_and_range(tmp_path):
    result = cli("scenario", "--schema", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "dt: 0.1  # simulation step ([0.01, 1] s)" in result.stdout
    assert "  t0: 300.0  # decision time ([0, 1e+06] s)" in result.stdout


def test_an_unsteady_warm_up_exits_1_naming_the_tolerance(tmp_path):
    result = cli("scenario", "--set", "lane_change.t0=20", "--set", "duration=40", cwd=tmp_path)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "target lane not steady at t0=20.0 s" in result.stderr and "warmup.*" in result.stderr


def test_replay_check_exits_1_when_the_recorded_plan_is_not_reproduced(tmp_path):
    result = cli("replay", str(LOG), "--check", "--set", "solver.seed=2", cwd=tmp_path)
    assert result.returncode == 1, result.stdout + result.stderr
    assert "plan NOT reproduced" in result.stdout and "invariants over" in result.stdout


@pytest.mark.slow
@pytest.mark.parametrize("experiment", ["table2", "random", "weights"])
def test_results_identical_for_any_jobs(tmp_path, experiment):
    csv_name = {"table2": "table2.csv", "random": "random.csv", "weights": "weights.csv"}[experiment]
    tables = []
    for jobs in ("1", "2"):
        out = tmp_path / f"jobs{jobs}"
        result = cli("experiment", experiment, "--quick", "--jobs", jobs, "--out", str(out), cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        tables.append((out / experiment / csv_name).read_text())
    assert tables[0] == tables[1] and len(tables[0].splitlines()) > 2

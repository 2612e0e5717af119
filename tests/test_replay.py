"""Replay of committed MCAP logs (made by scripts/make_test_data.sh from a real run)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO_ROOT

DATA = REPO_ROOT / "tests" / "data"
LOGS = sorted(DATA.glob("*.mcap"))


@pytest.mark.parametrize("log", LOGS, ids=[p.name for p in LOGS])
def test_replay_check_reproduces_plan_and_invariants_hold(log: Path):
    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "replay", str(log), "--check"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "plan reproduced exactly" in result.stdout and "all hold" in result.stdout


def test_logs_decode_with_the_mcap_reader():
    from paretolane.runlog import read_run

    assert len(LOGS) == 2
    log = read_run(DATA / "paper_default_selected.mcap")
    assert log.plan.status == 0 and log.plan.t0 == pytest.approx(300.0)
    assert np.all(np.diff(log.t) > 0)
    assert log.counts["/av_lc/control"] > 0 and log.counts["/rsu/pareto_front"] == 1


def test_invariant_check_catches_a_collision():
    from paretolane.inputs import Inputs
    from paretolane.replay import invariants
    from paretolane.runlog import read_run
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    log = read_run(DATA / "paper_default_selected.mcap")
    inputs = Inputs(load_scenario(), load_drivers(), load_planner_settings())
    assert invariants(log, inputs) == []
    j, k = log.column(12), int(np.flatnonzero(np.isclose(log.t, 305.0))[0])
    log.x_front[k, j] = log.x_front[k, log.column(11)] - 1.0  # vehicle 12 inside vehicle 11
    assert any("collision at t = 305.0 s: vehicle 12 into 11" in p for p in invariants(log, inputs))


def test_replay_republishes_recorded_messages(ros_env):
    """Replay at 20x onto a private domain; a listener receives the recorded TrafficStates."""
    listener = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "paretolane.cli",
            "topic",
            "echo",
            "/traffic/state",
            "--once",
            "--field",
            "header.stamp",
            "--wait",
            "20",
            "--timeout",
            "30",
        ],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        replay = subprocess.run(
            [
                sys.executable,
                "-m",
                "paretolane.cli",
                "replay",
                str(DATA / "paper_default_selected.mcap"),
                "--rate",
                "20",
            ],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert replay.returncode == 0, replay.stderr
        out, err = listener.communicate(timeout=40)
        assert listener.returncode == 0, err
        sec = int(out.split("sec:")[1].split()[0])
        assert 298 <= sec <= 320  # a stamp of the recorded run (publishing from t0 - 2 s = 298 s)
    finally:
        if listener.poll() is None:
            listener.kill()
            listener.wait()

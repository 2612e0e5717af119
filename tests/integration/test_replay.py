"""Replay of committed MCAP logs (made by scripts/make_test_data.sh from a real run)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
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
    # committed on another machine: to rounding there, exactly on the machine that recorded it
    reproduced = "plan reproduced exactly" in result.stdout or "plan reproduced to rounding" in result.stdout
    assert reproduced and "all hold" in result.stdout


def test_a_replanned_float_within_rounding_is_reproduced_and_said_so():
    """One ulp (another CPU's arithmetic) reproduces, and the verdict says it was to rounding;
    1e-6 relative, a list of another length, or another status does not."""
    from paretolane.recording.replay import Comparison

    exact = Comparison()
    assert exact.same(0.1, 0.1) and exact.same([1.0, 2], [1.0, 2]) and not exact.rounded
    assert exact.verdict("plan") == "plan reproduced exactly"
    rounded = Comparison()
    assert rounded.same(1.805, 1.805 + 2.2e-16) and rounded.same([3.0, 1e-20], [3.0 + 4.4e-16, 1e-20 + 1e-25])
    assert rounded.rounded and rounded.verdict("plan").startswith("plan reproduced to rounding")
    changed = Comparison()
    assert not changed.same(1.805, 1.805 * (1 + 1e-6)) and not changed.same([1.0], [1.0, 2.0])
    assert not changed.same(0, 1) and not changed.same("plan", "switch")
    changed.problems.append("plan.j_lc: recorded 1.805, replanned 1.806")
    assert changed.verdict("plan").startswith("plan NOT reproduced")


def test_replay_into_a_closed_pipe_stops_quietly():
    """`replay --check F | head -0`: the reader is gone before replay writes (it closes the pipe
    at once; replay's first line comes after its imports and a plan); replay stops with 141, as
    Unix tools do, and says nothing (it said "not a readable MCAP file")."""
    reader = subprocess.Popen(
        [sys.executable, "-m", "paretolane.cli", "replay", str(LOGS[0]), "--check"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    reader.stdout.close()
    assert reader.wait(timeout=120) == 141
    assert reader.stderr.read() == ""


def test_logs_decode_with_the_mcap_reader():
    from paretolane.recording.runlog import read_run

    assert len(LOGS) == 2
    log = read_run(DATA / "paper_default_selected.mcap")
    assert log.plan.status == 0 and log.plan.t0 == pytest.approx(300.0)
    assert np.all(np.diff(log.t) > 0)
    assert log.counts["/av_lc/control"] > 0 and log.counts["/rsu/pareto_front"] == 1


@pytest.mark.parametrize("log", LOGS, ids=[p.name for p in LOGS])
def test_recorded_demo_followers_brake_within_the_bound(log: Path):
    """The committed demo runs (realistic mode): every target-lane follower of AV_LC brakes by no
    more than follower_decel_max, no braking event, no collision; fails if the cut-in over-reaction
    (vehicle 11 at -31 m/s^2) comes back."""
    from paretolane.recording.runlog import read_run
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.metrics.safety import run_safety
    from vehicle_sim.parameters import load_drivers

    run = read_run(log)
    safety = run_safety(run, load_drivers(), run.plan.t0)
    bound = load_planner_settings()["constraints"]["follower_decel_max"]
    assert set(safety["followers"]) == set(range(11, 21))
    assert safety["min_follower_accel_m_s2"] >= -bound and safety["min_accel_any_vehicle_m_s2"] >= -9.0
    assert (safety["hard_braking_events"], safety["emergency_braking_events"], safety["collisions"]) == (0, 0, 0)


def test_invariant_check_catches_emergency_overreach_and_safety_counts_events():
    """A log in which vehicle 11 brakes at -31 m/s^2 (the pre-bound demo) fails the invariants
    and is counted as one hard and one emergency braking event."""
    from paretolane.config.inputs import Inputs
    from paretolane.recording.replay import invariants
    from paretolane.recording.runlog import read_run
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.metrics.safety import run_safety
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    log = read_run(DATA / "paper_default_selected.mcap")
    j, k = log.column(11), int(np.flatnonzero(np.isclose(log.t, 300.1))[0])
    log.a[k, j], log.a[k + 1, j] = -31.12, -9.0
    inputs = Inputs(load_scenario(), load_drivers(), load_planner_settings())
    assert any("vehicle 11 braked at -31.12 m/s^2 at t = 300.1 s" in p for p in invariants(log, inputs))
    safety = run_safety(log, inputs.drivers, 300.0)
    assert (safety["hard_braking_events"], safety["emergency_braking_events"]) == (1, 1)
    assert safety["followers"][11]["min_accel_m_s2"] == -31.12


def test_invariant_check_catches_a_collision():
    from paretolane.config.inputs import Inputs
    from paretolane.recording.replay import invariants
    from paretolane.recording.runlog import read_run
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    log = read_run(DATA / "paper_default_selected.mcap")
    inputs = Inputs(load_scenario(), load_drivers(), load_planner_settings())
    assert invariants(log, inputs) == []
    j, k = log.column(12), int(np.flatnonzero(np.isclose(log.t, 305.0))[0])
    log.x_front[k, j] = log.x_front[k, log.column(11)] - 1.0  # vehicle 12 inside vehicle 11
    assert any("collision at t = 305.0 s: vehicle 12 into 11" in p for p in invariants(log, inputs))


def cli_in_background(env: dict, *args: str) -> subprocess.Popen:
    """`paretolane ARGS` started in its own session (the test kills its group if it hangs)."""
    return subprocess.Popen(
        [sys.executable, "-m", "paretolane.cli", *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def test_replay_republishes_recorded_messages(ros_env):
    """Replay at 20x onto a private domain; a listener receives the recorded TrafficStates."""
    listener = cli_in_background(
        ros_env,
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


@pytest.mark.slow
def test_replay_rate_paces_by_sim_time_and_topic_hz_counts_it(ros_env):
    """`replay --rate 2` publishes no faster than the recorded sim time / 2 (a lower bound on its
    wall time, whatever the load), and `topic hz` reports a rate no higher than the paced 20 Hz
    of 0.1 s states at rate 2 (with a quarter's margin for messages delivered in a later window)."""
    from paretolane.recording.runlog import read_run

    log_path = DATA / "paper_default_selected.mcap"
    log = read_run(log_path)
    span = float(log.t[-1] - log.t[0])
    hz = cli_in_background(ros_env, "topic", "hz", "/traffic/state", "--window", "2", "--reports", "2", "--wait", "20")
    try:
        started = time.monotonic()
        replay = subprocess.run(
            [sys.executable, "-m", "paretolane.cli", "replay", str(log_path), "--rate", "2"],
            env=ros_env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        wall = time.monotonic() - started
        assert replay.returncode == 0, replay.stderr
        assert wall >= span / 2 * 0.99  # paced: not faster than the recorded sim time / rate
        out, err = hz.communicate(timeout=60)
        assert hz.returncode == 0, err
        rates = [float(line.split()[2]) for line in out.splitlines() if line.startswith("average rate:")]
        assert len(rates) == 2 and all(0 < rate <= 1.25 * 20.0 for rate in rates), out
    finally:
        if hz.poll() is None:
            os.killpg(hz.pid, signal.SIGKILL)
            hz.wait()


def test_a_log_cut_off_before_the_lane_change_ends_does_not_pass():
    """A killed tracker or recorder leaves a log that stops mid-manoeuvre: replay --check says so."""
    from dataclasses import replace

    from paretolane.config.inputs import Inputs
    from paretolane.recording.replay import invariants
    from paretolane.recording.runlog import PER_STEP, read_run
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import load_scenario

    log = read_run(DATA / "paper_default_selected.mcap")
    inputs = Inputs(load_scenario(), load_drivers(), load_planner_settings())
    keep = log.t <= 300.4 + 1e-9
    cut = replace(log, **{name: getattr(log, name)[keep] for name in PER_STEP})
    assert invariants(cut, inputs) == [
        f"the log ends at t = 300.4 s, before AV_LC's lane change ends (t_end {log.plan.t_end:.1f} s)"
    ]
    assert invariants(log, inputs) == []


def test_a_collision_is_counted_once_per_pair_and_standing_cars_count():
    """Vehicle 12 passes through vehicle 11 (behind it, overlapping, then ahead): one collision,
    not one each way; a vehicle driving into a standing one counts; two standing ones do not;
    the surrogate measures stop counting a pair once it has collided."""
    from paretolane.recording.runlog import read_run
    from vehicle_sim.metrics.safety import collision_pairs, surrogate_measures

    log = read_run(DATA / "paper_default_selected.mcap")
    assert collision_pairs(log) == []
    j, i = log.column(12), log.column(11)
    rows = np.flatnonzero((log.t >= 305.0 - 1e-9) & (log.t <= 306.0 + 1e-9))
    log.x_front[rows, j] = log.x_front[rows, i] + np.linspace(-10.0, 10.0, rows.size)  # through it
    log.v[rows, j] = log.v[rows, i] + 20.0
    pairs = collision_pairs(log)
    assert [(p[1], p[2]) for p in pairs] == [(12, 11)] and pairs[0][0] == pytest.approx(log.t[rows[3]])
    after = surrogate_measures(log, 305.0)
    assert after["min_ttc_pair"] == [12, 11] and after["min_ttc_t"] < pairs[0][0]
    # after the contact the pair is not counted again: here 12 falls back behind 11 and closes in
    # 0.1 m behind it (TTC 0.005 s), which does not count; its 3 m before contact (0.15 s) does
    gaps = np.array([5.0, 3.0, -1.0, 0.1, 0.1, 0.1])
    log.x_front[rows[: gaps.size], j] = log.x_front[rows[: gaps.size], i] - log.length[i] - gaps
    log.x_front[rows[gaps.size :], j] = log.x_front[rows[gaps.size :], i] - 50.0
    assert collision_pairs(log)[0][1:] == (12, 11)
    after = surrogate_measures(log, 305.0)
    assert after["min_ttc_pair"] == [12, 11] and after["min_ttc_s"] == pytest.approx(3.0 / 20.0)
    standing = log.column(1000)
    log.x_front[:, log.column(1001)] = log.x_front[:, standing] + 0.5  # the two stopped cars touch: no collision
    assert [(p[1], p[2]) for p in collision_pairs(log)] == [(12, 11)]
    k = int(np.flatnonzero(np.isclose(log.t, 301.0))[0])
    log.x_front[k, log.column(0)] = log.x_front[k, standing] - 1.0  # AV_LC inside the standing car, one lane
    log.lanes[k, log.column(0)] = log.lanes[k, standing]
    assert (0, 1000) in [(p[1], p[2]) for p in collision_pairs(log)]


def test_a_message_recorded_before_its_kind_was_signed_reads_as_unsigned_today():
    """tests/data was recorded before states had an auth: replayed to today's nodes, each gets
    an empty one (lc_ros.state_cdr.with_empty_auth) and reads as it was; its requests, of an
    older layout still, are published as recorded."""
    from mcap.reader import make_reader
    from paretolane.recording.recorder import recorded_before_auth
    from rclpy.serialization import deserialize_message

    from lc_msgs.msg import Signature, TrafficState
    from lc_ros import state_cdr

    upgraded_topics = set()
    with (DATA / "paper_default_selected.mcap").open("rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            if not recorded_before_auth(schema.data, schema.name):
                continue
            upgraded_topics.add(channel.topic)
            upgraded = state_cdr.with_empty_auth(message.data)
            msg = deserialize_message(upgraded, TrafficState)
            assert msg.auth == Signature() and state_cdr.auth_of(upgraded) == ("", 0, 0, b"")
            assert (
                state_cdr.decode(upgraded, 100)[2]["x"].tolist() == state_cdr.decode(message.data, 100)[2]["x"].tolist()
            )
    assert upgraded_topics == {"/traffic/state"}

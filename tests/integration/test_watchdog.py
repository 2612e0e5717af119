"""The simulator's watchdog (vehicle_sim.lockstep) and the car's own fallback (vehicle_sim.fallback):
with the real planner and tracker services offline (the RSU or the tracker going silent at a
swept moment of the lane change), and over the node graph (a node killed mid-manoeuvre)."""

from __future__ import annotations

import numpy as np
import pytest
from lc_ros.messages import vehicles_from_cdr
from mpc_tracker.settings import load_mpc_settings
from paretolane.offline.services_loop import services_run
from rsu_planner.settings import load_planner_settings
from vehicle_sim.parameters import load_drivers
from vehicle_sim.scenario import load_scenario

CONFIG, DRIVERS = load_scenario(), load_drivers()
PLANNER, MPC = load_planner_settings(), load_mpc_settings()
LANE = CONFIG["lane_change"]["lane_width"]
EMERGENCY = 9.0  # m/s^2: no vehicle brakes harder (docs: physics first)
RECEDING = {"receding_interval": 0.5}


@pytest.fixture(scope="module")
def clean():
    """The run nobody fails in: its plan's t_start and t_end; the watchdog never acts."""
    run = services_run(CONFIG, DRIVERS, PLANNER, MPC)
    assert run.events == [] and run.collisions == []
    return run


def assert_safe(run) -> np.ndarray:
    """No collision, no vehicle braking beyond a car's emergency braking or reversing; AV_LC's
    lateral positions (front bumper's centre y) step by step."""
    states = [vehicles_from_cdr(data) for data in run.states.values()]
    assert run.collisions == []
    assert min(float(s.a.min()) for s in states) >= -EMERGENCY - 1e-9
    assert min(float(s.v.min()) for s in states) >= 0.0
    return np.array([s.y[s.index_of(0)] for s in states if 0 in s.ids])


def test_with_every_input_in_time_the_watchdog_changes_nothing(clean):
    off = services_run(CONFIG, DRIVERS, PLANNER, MPC, {"watchdog": 0.0})
    assert off.states == clean.states


def sweep_tracker(clean, after: float, timing=None):
    t_start = clean.plans[0].t_start
    run = services_run(CONFIG, DRIVERS, PLANNER, MPC, timing, silent={"tracker": t_start + after})
    y = assert_safe(run)
    assert run.events[0].startswith(f"t = {t_start + after:.2f} s: no command")
    over = y[: round((after + t_start - 300.0) / CONFIG["dt"]) + 1][-1] > LANE / 2  # where it was then
    completes = "completes the lane change" in run.events[0]
    assert completes or not over  # over the line, it never turns back
    if completes:  # over the line or the target lane clear: on, and given back to its model there
        assert "settled in the target lane" in run.events[1]
        assert y[-1] == pytest.approx(LANE, abs=CONFIG["lane_change"]["arrival_offset"])
    else:  # not over, the target lane not clear: back to its lane, or standing behind the stopped car in it
        assert "returns to its lane" in run.events[0]
        assert abs(y[-1]) + 0.5 * float(vehicles_from_cdr(next(iter(run.states.values()))).width.max()) < LANE / 2
    return run


@pytest.mark.parametrize("after", [0.5, 2.0])
def test_a_tracker_gone_mid_lane_change_the_car_finishes_or_aborts_on_its_own(clean, after):
    sweep_tracker(clean, after)


@pytest.mark.slow
@pytest.mark.parametrize("after", [0.0, 1.0, 1.5, 2.5, 3.0, 3.5])
@pytest.mark.parametrize("timing", [None, RECEDING], ids=["plan_once", "receding"])
def test_the_tracker_gone_at_any_moment_of_the_lane_change_is_safe(clean, after, timing):
    sweep_tracker(clean, after, timing)


def test_an_rsu_gone_before_it_answers_leaves_the_car_in_its_lane():
    run = services_run(CONFIG, DRIVERS, PLANNER, MPC, silent={"rsu": 300.0})
    y = assert_safe(run)
    assert np.all(y == 0.0) and run.plans == []
    assert run.events == ["t = 300.00 s: no plan within the 10 s watchdog: the RSU is silent; AV_LC keeps its lane "
                          "and asks no more"]  # fmt: skip


@pytest.mark.parametrize("after", [0.5, 1.5, 2.5])
def test_an_rsu_gone_mid_lane_change_under_replanning_is_safe(clean, after):
    """The receding RSU silent: no replan answer; the tracker, waiting for it, stops commanding;
    the car drives itself."""
    t = clean.plans[0].t_start + after
    run = services_run(CONFIG, DRIVERS, PLANNER, MPC, RECEDING, silent={"rsu": t})
    assert_safe(run)
    assert "no replan answer" in run.events[0] and "no command" in run.events[1]
    assert "settled" in run.events[-1] or "returns to its lane" in run.events[1]


@pytest.mark.slow
@pytest.mark.ros
@pytest.mark.parametrize(
    ("node", "fault"),
    [("mpc_tracker", "kill"), ("rsu_planner", "kill"), ("rsu_planner", "stop")],
    ids=["tracker_killed", "planner_killed", "planner_stopped_5s"],
)
def test_a_node_gone_mid_manoeuvre_over_the_graph_the_run_completes_safely(ros_env, tmp_path, node, fault):
    """Receding horizon (the planner is needed to the end): once AV_LC has its plan, SIGKILL the
    tracker or the planner, or SIGSTOP the planner for 5 s (watchdog 2 s). The simulator finishes
    the run, nobody collides or brakes beyond a car, the events are recorded, `replay --check`
    holds; a killed node still fails the run, after it."""
    import os
    import signal
    import subprocess
    import sys
    import threading
    import time

    from mcap.reader import make_reader
    from paretolane.graph.launch import GraphError, node_list, run_graph
    from paretolane.recording.runlog import read_run
    from vehicle_sim.metrics.safety import run_safety

    logs = tmp_path / "logs"

    def strike():  # a process this run started (its pid file), never found by name
        deadline = time.monotonic() + 300
        while time.monotonic() < deadline:
            sim_log = logs / "vehicle_sim.log"
            if sim_log.exists() and "plan: t_start" in sim_log.read_text(errors="replace"):
                break
            time.sleep(0.05)
        pid = int((logs / f"{node}.pid").read_text())
        if fault == "kill":
            os.killpg(pid, signal.SIGKILL)
        else:
            os.killpg(pid, signal.SIGSTOP)
            time.sleep(5.0)
            os.killpg(pid, signal.SIGCONT)

    striker = threading.Thread(target=strike, daemon=True)
    striker.start()
    mcap = tmp_path / "run.mcap"
    try:
        run_graph(mcap, ros_env, logs, "min_norm",
                  sim_parameters=["receding_interval:=0.5", "receding_latency:=0.1", "watchdog:=2.0"],
                  planner_parameters=[f"planner_overrides:={node_list(['replan.interval=0.5'])}"])  # fmt: skip
        failed = None
    except GraphError as error:
        failed = str(error)
    striker.join(timeout=30)
    if fault == "kill":
        assert failed is not None and f"node {node} exited with status -9" in failed, failed
        assert "the simulator finished the run without it" in failed
    else:
        assert failed is None
    log = read_run(mcap)
    assert run_safety(log, DRIVERS, 300.0)["collisions"] == 0
    assert np.nanmin(log.a) >= -EMERGENCY - 1e-9 and np.nanmin(log.v) >= 0.0
    with mcap.open("rb") as stream:
        events = [m.data for _, c, m in make_reader(stream).iter_messages() if c.topic == "/traffic/events"]
    assert (b"no command" if node == "mpc_tracker" else b"no replan answer") in b"".join(events), events
    done = subprocess.run([sys.executable, "-m", "paretolane.cli", "replay", "--check", str(mcap)], env=ros_env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0 and "all hold" in done.stdout, done.stdout + done.stderr

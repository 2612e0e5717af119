"""The node graph as real processes over DDS (private domain, loopback profile): demo, MCAP, determinism, robustness."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def processes_on_domain(domain: str) -> list[tuple[int, str]]:
    """PIDs of live processes whose environment has our ROS_DOMAIN_ID (none may be left behind)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == os.getpid():
            continue
        try:
            environ = (entry / "environ").read_bytes().split(b"\0")
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if f"ROS_DOMAIN_ID={domain}".encode() in environ and state != "Z":
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            found.append((int(entry.name), cmdline[:120]))
    return found


def assert_none_left(domain: str) -> None:
    """No process on our domain may outlive the command that started it (2 s grace to exit)."""
    deadline = time.monotonic() + 2.0
    while processes_on_domain(domain) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert processes_on_domain(domain) == []


def mcap_summary(path: Path) -> tuple[str, dict[str, str], dict[str, int]]:
    from mcap.reader import make_reader

    with path.open("rb") as stream:
        reader = make_reader(stream)
        header = reader.get_header()
        summary = reader.get_summary()
        schemas = {channel.topic: summary.schemas[channel.schema_id].name for channel in summary.channels.values()}
        counts = {summary.channels[k].topic: v for k, v in summary.statistics.channel_message_counts.items()}
    return header.profile, schemas, counts


def domain_args(env: dict[str, str]) -> list[str]:
    """The demo picks its own private domain unless told: use the test's, so leftovers are found."""
    return ["--domain-id", env["ROS_DOMAIN_ID"]]


def replay_check(mcap: Path, ros_env) -> str:
    """`paretolane replay MCAP --check` exits 0; its output."""
    check = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "replay", str(mcap), "--check"],
        env=ros_env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert check.returncode == 0, check.stdout + check.stderr
    return check.stdout


def start_demo(ros_env, tmp_path: Path) -> subprocess.Popen:
    """`paretolane demo` in its own session (as a shell runs a foreground job), output to files.

    Ctrl-C is restored to its default in the child: a suite started as a background job
    (`make test &`) inherits SIGINT ignored, and the demo would then not see the test's."""
    import signal

    return subprocess.Popen(
        [sys.executable, "-m", "paretolane.cli", "demo", "--out", str(tmp_path / "runs"), *domain_args(ros_env)],
        env=ros_env,
        stdout=(tmp_path / "demo.out").open("w"),
        stderr=(tmp_path / "demo.err").open("w"),
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


def wait_for_line(path_glob, tmp_path: Path, text: str, demo: subprocess.Popen, timeout: float = 120.0) -> Path:
    """Poll until a log file matching the glob contains `text` (the demo must still be running)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for path in tmp_path.glob(path_glob):
            if text in path.read_text(errors="replace"):
                return path
        assert demo.poll() is None, (tmp_path / "demo.err").read_text()
        time.sleep(0.01)
    raise AssertionError(f"no {text!r} in {path_glob} within {timeout:g} s")


def test_demo_end_to_end(ros_env, tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "demo", "--out", str(tmp_path), *domain_args(ros_env)],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=540,  # three runs; a fresh checkout's first planner also compiles its kernels
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert_none_left(ros_env["ROS_DOMAIN_ID"])
    folder = (tmp_path / "latest").resolve()
    report = json.loads((folder / "report.json").read_text())
    for name in ("selected", "baseline"):
        run = report[name]
        assert run["status"] == "OK"
        assert run["tracking"]["lateral_max_m"] < 0.15
        assert run["first_follower"]["min_net_gap_m"] > 0
        # the realistic mode: no target-lane vehicle brakes beyond follower_decel_max (4 m/s^2);
        # vehicle 11's ACC brakes by 2.79 at the cut-in (IDM, before the bound: -31.12)
        safety = run["safety"]
        assert -4.0 <= safety["min_follower_accel_m_s2"] < -2.5 and len(safety["followers"]) == 10
        assert safety["min_accel_any_vehicle_m_s2"] >= -9.0
        assert safety["hard_braking_events"] == safety["emergency_braking_events"] == safety["collisions"] == 0
        profile, schemas, counts = mcap_summary(folder / run["mcap"])
        assert profile == "ros2"
        assert (
            schemas["/traffic/state"] == "lc_msgs/msg/TrafficState" and schemas["/clock"] == "rosgraph_msgs/msg/Clock"
        )
        assert counts["/rsu/plan"] == 1 and counts["/rsu/lane_change_request"] == 1
        steps = counts["/traffic/state"]
        assert steps == counts["/clock"] and steps > 100
        duration_steps = round(run["plan"]["duration"] * 10)
        assert counts["/av_lc/control"] >= duration_steps  # one command per step of stage 2 and after
    assert report["selected"]["predicted"]["total"] <= report["baseline"]["predicted"]["total"]
    for name in ("front.png", "trajectories.png", "av_lc.png", "report.md"):
        assert (folder / name).stat().st_size > 500
    from paretolane.recording.runlog import read_run

    log = read_run(folder / "run.mcap")  # decodes with the mcap ROS 2 decoder
    assert log.plan.status == 0 and len(log.front.j_lc) > 1
    for name in ("selected", "baseline"):  # the simulator's account of its wall time is reported
        phases = report[name]["simulator_wall_time_by_phase_s"]
        assert set(phases) == {"plan wait", "command wait", "publishing", "stepping"}
        assert all(seconds > 0 for seconds in phases.values())
    report_md = (folder / "report.md").read_text()
    assert "simulator wall time (s): plan wait, command wait, publishing, stepping" in report_md
    assert "(realistic mode, builtin traffic)" in report_md and "follower 11: min acceleration (m/s^2)" in report_md
    # the third run: the receding-horizon RSU while vehicle 10 brakes hard in the lane change
    receding = report["receding"]
    assert receding["status"] == "OK" and receding["safety"]["collisions"] == 0
    # the onboard safety layer keeps the plan-once arm (offline) off vehicle 10 as well (5 collisions
    # without it); in the graph it bounds the receding run's commands while the RSU brakes
    assert receding["plan_once_offline"]["collisions"] == 0 and receding["replans"].get("brake", 0) >= 1
    assert receding["onboard_layer"].startswith("overrode") and "toward vehicle 10" in receding["onboard_layer"]
    assert report["selected"]["onboard_layer"] == report["baseline"]["onboard_layer"] == "never acted"
    assert "## Receding horizon" in report_md and (folder / "trajectories_receding.png").stat().st_size > 500


def test_same_parameters_bit_identical_runs(ros_env, tmp_path):
    from mcap.reader import make_reader
    from paretolane.graph.launch import run_graph

    def recorded(path: Path) -> tuple[list[bytes], dict]:
        states, plan = [], None
        with path.open("rb") as stream:
            for _, channel, message in make_reader(stream).iter_messages():
                if channel.topic == "/traffic/state":
                    states.append(message.data)
                elif channel.topic == "/rsu/plan":
                    plan = message.data
        return states, plan

    first = run_graph(tmp_path / "a.mcap", ros_env, tmp_path / "logs_a", "min_norm")
    second = run_graph(tmp_path / "b.mcap", ros_env, tmp_path / "logs_b", "min_norm")
    states_a, _ = recorded(first.mcap)
    states_b, _ = recorded(second.mcap)
    assert len(states_a) == len(states_b) and states_a == states_b  # every trajectory sample, byte for byte
    from paretolane.recording.runlog import read_run

    pa, pb = read_run(first.mcap).plan, read_run(second.mcap).plan
    for field in ("t_start", "t_end", "wait", "duration", "v_end", "distance", "j_lc", "j_tf", "evaluations"):
        assert getattr(pa, field) == getattr(pb, field), field
    assert list(pa.x_coeffs) == list(pb.x_coeffs) and list(pa.y_coeffs) == list(pb.y_coeffs)
    assert_none_left(ros_env["ROS_DOMAIN_ID"])
    for run in (first, second):  # the simulator's timing file accounts for every step it published
        timing = run.timing
        steps = len(states_a) - 1  # the steps between the first state published and the last
        assert timing["status"] == 0 and timing["simulated_s"] == pytest.approx(0.1 * steps)
        assert timing["simulated_s"] / timing["real_time_factor"] <= run.wall_time  # within the graph's run
        assert sum(timing["seconds"].values()) <= timing["wall_s"]
        assert timing["laps"]["plan wait"] == 1 and timing["laps"]["stepping"] == steps
        commands = read_run(run.mcap).counts["/av_lc/control"]
        # one wait per stage-2 step; the tracker also answers the last state, which ends the run
        assert timing["laps"]["command wait"] == commands - 1


def test_demo_refuses_bad_options_before_starting_anything(ros_env, tmp_path):
    demo = [sys.executable, "-m", "paretolane.cli", "demo", "--out", str(tmp_path / "runs"), *domain_args(ros_env)]
    for option, value, message in (
        ("--publish-lead", "-1", "argument --publish-lead: -1.0 out of range; allowed [0, 3600] s"),  # the node's range
        ("--publish-lead", "soon", "argument --publish-lead: expected float, got 'soon'"),
        ("--timeout", "0", "argument --timeout: 0.0 out of range; allowed [1, 86400] s"),
    ):
        result = subprocess.run([*demo, option, value], env=ros_env, capture_output=True, text=True, timeout=60)
        assert result.returncode == 2 and message in result.stderr, result.stderr
    assert not (tmp_path / "runs").exists()  # no run folder, no process
    assert_none_left(ros_env["ROS_DOMAIN_ID"])


def test_bench_graph_prints_the_real_time_factor_and_where_the_time_goes(ros_env):
    bench = [sys.executable, "-m", "paretolane.cli", "bench", "graph", *domain_args(ros_env)]
    result = subprocess.run([*bench, "--runs", "1"], env=ros_env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "run 1: 15.6 s simulated in" in result.stdout  # 2 s lead + the 3.6 s lane change + 10 s tail
    assert "real-time factor: median" in result.stdout and "(target >= 20)" in result.stdout
    assert "median wall time per run: plan wait" in result.stdout
    assert "machine speed: the fixed Python loop took" in result.stdout
    assert_none_left(ros_env["ROS_DOMAIN_ID"])
    refused = subprocess.run([*bench, "--runs", "0"], env=ros_env, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 2 and "argument --runs: 0 out of range; allowed [1, inf]" in refused.stderr
    refused = subprocess.run(  # replanning faster than the replan latency: refused before anything starts
        [*bench, "--replan-interval", "0.05"], env=ros_env, capture_output=True, text=True, timeout=60
    )
    assert refused.returncode == 2 and "--replan-interval 0.05 s is shorter than the replan latency" in refused.stderr


PROBE_HEAD = r"""
import math, time
import rclpy
from lc_msgs.msg import ControlCommand, LaneChangePlan, LaneChangeRequest, TrafficState, VehicleState
from lc_ros import qos
rclpy.init()
node = rclpy.create_node("probe")
def spin(seconds, until=lambda: False):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and not until():
        rclpy.spin_once(node, timeout_sec=0.05)
"""  # a probe process's start: the node and a spin helper; the tests append what they send and check


def run_probe(body: str, env: dict[str, str], timeout: float) -> subprocess.CompletedProcess:
    """A probe process: PROBE_HEAD, then `body` (what it sends and prints)."""
    return subprocess.run(
        [sys.executable, "-c", PROBE_HEAD + body], env=env, capture_output=True, text=True, timeout=timeout
    )


def test_planner_node_rejects_malformed_state_and_stays_up(process_group, ros_env):
    planner = process_group.start("rsu_planner", ["rsu_planner_node"])
    probe = r"""
plans = []
node.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, plans.append, qos.latched_qos())
state_pub = node.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
request_pub = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.latched_qos())
spin(20, lambda: state_pub.get_subscription_count() >= 1)
def send(t, speed):
    msg = TrafficState()
    msg.header.stamp.sec = t
    msg.vehicles = [VehicleState(id=0, lane=1, role=2, x=10.0, v=speed, length=5.0, width=2.0)]
    state_pub.publish(msg)
    request = LaneChangeRequest(vehicle_id=0, target_lane=0, t0=float(t))
    request.header.stamp.sec = t
    request_pub.publish(request)
send(300, math.nan)
spin(20, lambda: plans)
print("first", plans[-1].status, plans[-1].reason if plans else "none")
send(301, 20.0)  # finite, and no target-lane traffic: a free lane, planned
count = len(plans)
spin(20, lambda: len(plans) > count)
print("second", plans[-1].status, plans[-1].reason)
"""
    result = run_probe(probe, ros_env, timeout=60)
    assert "first 2 non-finite v for vehicle 0" in result.stdout, result.stdout + result.stderr
    assert "second 0 " in result.stdout, result.stdout + result.stderr
    # the answer to the last message came after every one before it was handled: alive now is enough
    assert planner.popen.poll() is None, "planner went down: " + planner.log_tail()
    assert "Traceback" not in planner.log_path.read_text()
    assert "warm-up plan: " in planner.log_path.read_text()  # the first request met a warm planner


def test_planner_node_without_a_buildable_scenario_skips_its_warm_up_plan(process_group):
    """The warm-up plan uses the node's own scenario; one it cannot build is logged, not fatal."""
    overlapping = "overrides:=[lane_change.distance_to_follower=1.0]"  # AV_LC alongside its follower
    planner = process_group.start("rsu_planner", ["rsu_planner_node", "--ros-args", "-p", overlapping])
    deadline = time.monotonic() + 60
    while "warm-up plan skipped: lane_change.distance_to_follower" not in planner.log_path.read_text():
        assert planner.popen.poll() is None, "planner went down: " + planner.log_tail()
        assert time.monotonic() < deadline, planner.log_tail()
        time.sleep(0.1)
    # it goes on to serve: its request subscription is there once its set-up has finished
    probe = r"""
request_pub = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.latched_qos())
spin(60, lambda: request_pub.get_subscription_count() >= 1)
print("served", request_pub.get_subscription_count())
"""
    result = run_probe(probe, process_group.env, timeout=90)
    assert "served 1" in result.stdout, result.stdout + result.stderr
    assert planner.popen.poll() is None, "planner went down: " + planner.log_tail()


def test_tracker_node_rejects_malformed_plan_and_state_and_stays_up(process_group, ros_env):
    """NaN plan coefficients, a state with a NaN speed and one without AV_LC are logged and
    ignored; a valid plan and state then get a finite command for that step."""
    tracker = process_group.start("mpc_tracker", ["mpc_tracker_node"])
    probe = r"""
commands = []
node.create_subscription(ControlCommand, qos.TOPIC_CONTROL, commands.append, qos.lockstep_qos())
plan_pub = node.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.latched_qos())
state_pub = node.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
request_pub = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.latched_qos())
spin(20, lambda: state_pub.get_subscription_count() >= 1 and plan_pub.get_subscription_count() >= 1)
spin(20, lambda: request_pub.get_subscription_count() >= 1)
request_pub.publish(LaneChangeRequest(request_id=7, vehicle_id=0, target_lane=0, t0=300.0))
def plan(x0):
    msg = LaneChangePlan(status=0, request_id=7, vehicle_id=0, t0=300.0, t_start=300.0, t_end=304.0, duration=4.0)
    msg.x_coeffs = [x0, 20.0, 0.0, 0.0, 0.0, 0.0]
    msg.y_coeffs = [0.0] * 6
    plan_pub.publish(msg)
def state(sec, vehicle_id, speed):
    msg = TrafficState()
    msg.header.stamp.sec = sec
    msg.vehicles = [VehicleState(id=vehicle_id, lane=1, role=2, x=-2.5, v=speed, length=5.0, width=2.0)]
    state_pub.publish(msg)
plan(math.nan)
spin(0.5)
plan(0.0)
spin(0.5)
state(300, 0, math.nan)
state(300, 7, 20.0)
spin(1.0)
print("commands after malformed", len(commands))
state(300, 0, 20.0)
spin(20, lambda: commands)
c = commands[0]
print("command", c.vehicle_id, c.header.stamp.sec, math.isfinite(c.acceleration) and math.isfinite(c.steering_angle))
"""
    result = run_probe(probe, ros_env, timeout=90)
    assert "commands after malformed 0" in result.stdout, result.stdout + result.stderr
    assert "command 0 300 True" in result.stdout, result.stdout + result.stderr
    assert tracker.popen.poll() is None, "tracker went down: " + tracker.log_tail()  # it answered the last one
    log = tracker.log_path.read_text()
    assert "Traceback" not in log
    assert "ignored plan: non-finite quintic coefficients" in log
    assert "non-finite v for vehicle 0" in log and "vehicle 0 not in the traffic state" in log, log


def test_simulator_ignores_a_malformed_plan_and_acts_on_the_next(process_group, ros_env):
    # the simulator alone: it warms up, asks for a plan at t0 = 300 s and waits for one
    sim = process_group.start(
        "vehicle_sim",
        ["vehicle_sim_node", "--ros-args", "-p", "step_timeout:=20.0", "-p", "infeasible_hold:=0.5"],
    )
    probe = r"""
requests = []
node.create_subscription(LaneChangeRequest, qos.TOPIC_REQUEST, requests.append, qos.latched_qos())
plan_pub = node.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.latched_qos())
spin(30, lambda: requests and plan_pub.get_subscription_count() >= 1)
t0, asked, vehicle = requests[-1].t0, requests[-1].request_id, requests[-1].vehicle_id
bad = LaneChangePlan(status=LaneChangePlan.STATUS_OK, request_id=asked, vehicle_id=vehicle, t0=t0)
bad.t_start, bad.t_end = math.nan, t0 + 5.0  # "feasible" with a NaN execution point
plan_pub.publish(bad)
spin(1.0)
stranger = LaneChangePlan(status=LaneChangePlan.STATUS_INFEASIBLE, request_id=asked, vehicle_id=vehicle + 1000, t0=t0)
plan_pub.publish(stranger)
stale = LaneChangePlan(status=LaneChangePlan.STATUS_INVALID_INPUT, request_id=asked - 1, vehicle_id=vehicle, t0=t0)
plan_pub.publish(stale)  # the same vehicle and t0, but the answer to an earlier request
spin(1.0)
answer = LaneChangePlan(status=LaneChangePlan.STATUS_INFEASIBLE, reason="probe", t0=t0, request_id=asked)
answer.vehicle_id = vehicle
plan_pub.publish(answer)
print("sent for t0", t0)
"""
    result = run_probe(probe, ros_env, timeout=90)
    assert "sent for t0 300.0" in result.stdout, result.stdout + result.stderr
    assert sim.popen.wait(timeout=60) == 0, sim.log_tail()  # held 0.5 s after the infeasible answer, then done
    log = sim.log_path.read_text()
    assert "ignored plan: non-finite t_start (t_start = nan)" in log, log
    assert "ignored plan for another vehicle (vehicle 1000)" in log, log
    assert "ignored plan for another request" in log, log
    assert "no feasible plan at t = 300.0 s: probe; AV_LC keeps its lane" in log, log
    assert "Traceback" not in log


def test_failed_node_is_named_and_recording_stays_readable(ros_env, tmp_path):
    from paretolane.graph.launch import GraphError, run_graph

    with pytest.raises(GraphError, match="node rsu_planner exited") as failure:
        run_graph(
            tmp_path / "broken.mcap",
            ros_env,
            tmp_path / "logs",
            "min_norm",
            planner_parameters=["planner_overrides:=['solver.population=-5']"],
        )
    assert "solver.population" in str(failure.value)  # the node's own error, quoted from its log
    assert_none_left(ros_env["ROS_DOMAIN_ID"])
    profile, schemas, _ = mcap_summary(tmp_path / "broken.mcap")  # closed cleanly on SIGINT
    assert profile == "ros2" and schemas["/rsu/plan"] == "lc_msgs/msg/LaneChangePlan"


@pytest.mark.parametrize(
    ("executable", "parameter", "named"),
    [
        ("vehicle_sim_node", "step_timeout:=0.01", "parameter step_timeout: "),  # below its range 0.1..600
        ("rsu_planner_node", "selection_rule:=7", "parameter selection_rule: "),  # an integer for a string
        ("mpc_tracker_node", "hold_after:=abc", "parameter hold_after: "),  # a string for a float
        ("vehicle_sim_node", "receding_interval:=0.05", "receding_interval: 0.05 s is shorter than"),  # < latency
        ("rsu_planner_node", "planner_overrides:=['replan.interval=0.05']", "replan.interval: 0.05 s is shorter"),
        ("vehicle_sim_node", "backend:=carla", "parameter backend: "),
        # the SUMO backend starts at t0 (publish_lead 0: in start-up) and names the missing file
        (
            "vehicle_sim_node",
            "overrides:=['backend=sumo', 'sumo.network=/nonexistent/x.net.xml']",
            "sumo.network: /nonexistent/x.net.xml: no such file",
        ),
    ],
)
def test_bad_node_parameter_exits_2_naming_it(ros_env, executable, parameter, named):
    import shutil

    result = subprocess.run(
        [shutil.which(executable), "--ros-args", "-p", parameter],
        env=ros_env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2, result.stdout + result.stderr
    output = result.stdout + result.stderr
    assert named in output and "Traceback" not in output
    assert_none_left(ros_env["ROS_DOMAIN_ID"])


def test_infeasible_plan_av_lc_stays_in_lane_and_stops(ros_env, tmp_path):
    """v_max 10 m/s makes every candidate infeasible (AV_LC drives 20 m/s): no lane change."""
    from paretolane.graph.launch import run_graph
    from paretolane.recording.runlog import read_run

    run = run_graph(
        tmp_path / "infeasible.mcap",
        ros_env,
        tmp_path / "logs",
        "min_norm",
        sim_parameters=["infeasible_hold:=12.0", "replan_interval:=4.0"],
        planner_parameters=["planner_overrides:=['constraints.v_max=10']"],
    )
    log = read_run(run.mcap)
    assert log.plan.status == 1 and "v_max" in log.plan.reason  # INFEASIBLE, naming the constraint
    assert log.counts["/rsu/lane_change_request"] >= 3  # retried at the interval
    assert log.counts.get("/av_lc/control", 0) == 0
    i = log.column(0)
    assert np.all(np.abs(log.y_front[:, i]) < 1e-9)  # stayed in its lane
    assert log.v[-1, i] < 0.5  # and came to a stop behind the stopped vehicles
    gap = log.x_front[:, log.column(1000)] - log.length[log.column(1000)] - log.x_front[:, i]
    assert gap.min() > 0
    assert_none_left(ros_env["ROS_DOMAIN_ID"])


def test_publishing_before_t0_leaves_the_run_from_t0_unchanged(ros_env, tmp_path):
    """publish_lead 1.5 s: the target lane is published from 298.5 s; from t0 on, the run equals the committed log."""
    from lc_ros.messages import ns_from_stamp
    from mcap.reader import make_reader
    from paretolane.graph.launch import run_graph
    from paretolane.recording.runlog import read_run

    run = run_graph(
        tmp_path / "lead.mcap", ros_env, tmp_path / "logs", "min_norm", sim_parameters=["publish_lead:=1.5"]
    )
    log = read_run(run.mcap)
    assert log.t[0] == pytest.approx(298.5) and np.isnan(log.x_front[0, log.column(0)])  # AV_LC enters at t0

    def states_from_t0(path: Path) -> list[bytes]:
        from mcap_ros2.decoder import DecoderFactory

        kept = []
        with path.open("rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for _, _, message, decoded in reader.iter_decoded_messages(topics=["/traffic/state"]):
                if ns_from_stamp(decoded.header.stamp) >= 300_000_000_000:
                    kept.append(message.data)
        return kept

    committed = Path(__file__).parents[1] / "data" / "paper_default_selected.mcap"
    assert_same_states(states_from_t0(run.mcap), states_from_t0(committed))
    reference = read_run(committed).plan
    assert log.plan.j_lc == reference.j_lc and list(log.plan.x_coeffs) == list(reference.x_coeffs)


COMMITTED_TOLERANCE = 1e-9  # m, m/s, m/s^2, rad: a committed log made on another CPU


def assert_same_states(ours: list[bytes], committed: list[bytes]) -> None:
    """The run's TrafficStates equal the committed log's: every stamp, id, lane and role exactly,
    every float within COMMITTED_TOLERANCE. Compiled kernels and BLAS round differently on
    another CPU (one ulp, 2.8e-17 m/s^2, seen on an AMD EPYC): a run on one machine is bit for
    bit the same run after run (`test_same_parameters_bit_identical_runs`); any real change of
    a model, a plan or the tracker moves some value by far more than 1e-9."""
    from lc_ros.messages import vehicles_from_cdr

    assert len(ours) == len(committed)
    for mine, theirs in zip(ours, committed, strict=True):
        a, b = vehicles_from_cdr(mine), vehicles_from_cdr(theirs)
        assert a.t_ns == b.t_ns
        for name in ("ids", "lanes", "roles"):
            assert np.array_equal(getattr(a, name), getattr(b, name)), (a.t_ns, name)
        for name in ("x", "y", "heading", "v", "a", "jerk", "length", "width"):
            assert np.allclose(getattr(a, name), getattr(b, name), rtol=0.0, atol=COMMITTED_TOLERANCE), (a.t_ns, name)


@pytest.mark.parametrize(
    ("interruption", "status", "message"),
    [
        ("tracker_killed", 1, "node mpc_tracker exited with status -9"),
        ("ctrl_c", 130, "interrupted; every node process stopped"),
    ],
)
def test_mid_run_failure_or_ctrl_c_stops_every_node_and_keeps_the_recording(
    ros_env, tmp_path, interruption, status, message
):
    """Once the simulator has reached t0: SIGKILL the tracker (a node dies mid-run), or SIGINT the
    demo alone as a terminal's Ctrl-C does (the nodes run in their own sessions). The demo names
    the failure, exits non-zero, stops every node, and the MCAP written so far opens."""
    import contextlib
    import signal

    demo = start_demo(ros_env, tmp_path)
    try:
        sim_log = wait_for_line("runs/*/logs/selected/vehicle_sim.log", tmp_path, "warm-up to t=", demo)
        if interruption == "tracker_killed":  # a process this demo started (its pid file), not found by name
            os.kill(int((sim_log.parent / "mpc_tracker.pid").read_text()), signal.SIGKILL)
        else:
            os.kill(demo.pid, signal.SIGINT)
        assert demo.wait(timeout=120) == status
    finally:
        if demo.poll() is None:  # the demo hung: stop it and the node groups it started, by pid
            os.kill(demo.pid, signal.SIGKILL)
            demo.wait(timeout=30)
            for pid_file in tmp_path.glob("runs/*/logs/*/*.pid"):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(int(pid_file.read_text()), signal.SIGKILL)
    assert message in (tmp_path / "demo.err").read_text()
    assert_none_left(ros_env["ROS_DOMAIN_ID"])
    profile, schemas, counts = mcap_summary(sim_log.parent.parent.parent / "run.mcap")  # closed on SIGINT
    assert profile == "ros2" and schemas["/traffic/state"] == "lc_msgs/msg/TrafficState"
    assert counts["/traffic/state"] > 0


HOSTILE_FLOOD = r"""
import random
rng = random.Random(14)
state_pub = node.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
request_pub = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.latched_qos())
plan_pub = node.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.latched_qos())
command_pub = node.create_publisher(ControlCommand, qos.TOPIC_CONTROL, qos.lockstep_qos())
spin(30, lambda: state_pub.get_subscription_count() >= 2 and plan_pub.get_subscription_count() >= 1)
values = [math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, 300.0, 1e12, -5.0]
for k in range(300):
    t = rng.choice(values)
    request_pub.publish(LaneChangeRequest(request_id=rng.getrandbits(64), vehicle_id=rng.choice([0, 7]),
                                          target_lane=rng.choice([0, 1, 5, -3]), t0=t))
    plan = LaneChangePlan(status=rng.choice([0, 1, 2, 3, 200]), request_id=rng.getrandbits(64), vehicle_id=0,
                          t0=t, t_start=rng.choice(values), t_end=rng.choice(values))
    plan.x_coeffs = [rng.choice(values) for _ in range(6)]
    plan.y_coeffs = [rng.choice(values) for _ in range(6)]
    plan_pub.publish(plan)
    state = TrafficState()
    state.header.stamp.sec = rng.randrange(0, 2**31)
    state.vehicles = [VehicleState(id=rng.choice([0, 1]), role=rng.choice([0, 2, 9]), x=rng.choice(values),
                                   v=rng.choice(values), length=rng.choice(values), width=1.0) for _ in range(3)]
    state_pub.publish(state)
    command = ControlCommand(vehicle_id=0, acceleration=rng.choice(values), steering_angle=rng.choice(values))
    command.header.stamp.sec = rng.randrange(0, 400)
    command_pub.publish(command)
    spin(0.002)
spin(2.0)
print("flooded")
"""


def test_one_planner_and_tracker_serve_three_runs_after_a_hostile_flood(process_group, ros_env):
    """Planner and tracker start once; a probe floods every topic they read with 300 hostile
    messages each (NaN/inf/1e300 times, 1e12 s plans, unknown lanes and roles, random ids);
    then the simulator runs the closed loop three times in a row, each to its end."""
    planner = process_group.start("rsu_planner", ["rsu_planner_node", "--ros-args", "-p", "use_sim_time:=true"])
    tracker = process_group.start("mpc_tracker", ["mpc_tracker_node", "--ros-args", "-p", "use_sim_time:=true"])
    flood = run_probe(HOSTILE_FLOOD, ros_env, timeout=120)
    assert "flooded" in flood.stdout, flood.stdout + flood.stderr
    for run in range(3):
        sim = process_group.start(
            f"vehicle_sim_{run}", ["vehicle_sim_node", "--ros-args", "-p", "expected_subscribers:=2"]
        )
        assert sim.popen.wait(timeout=120) == 0, sim.log_tail()
        log = sim.log_path.read_text()
        assert "plan: t_start 300.0 s" in log and "collisions: 0" in log, log
    for node in (planner, tracker):
        assert node.popen.poll() is None, f"{node.name} went down: " + node.log_tail()
    planner_log, tracker_log = planner.log_path.read_text(), tracker.log_path.read_text()
    assert "ignored request: t0 out of range" in planner_log and "Traceback" not in planner_log
    assert "ignored plan: plan too long" in tracker_log or "ignored plan: t0 out of range" in tracker_log
    assert "Traceback" not in tracker_log


def wait_for_text(process, text: str, timeout: float = 60.0) -> str:
    """The process's log once it holds `text`; fails naming the log if the process exits first."""
    deadline = time.monotonic() + timeout
    while text not in (log := process.log_path.read_text(errors="replace")):
        assert process.popen.poll() is None, f"{process.name} exited:\n{log}"
        assert time.monotonic() < deadline, f"no {text!r} in {process.name}'s log:\n{log}"
        time.sleep(0.05)
    return log


BYSTANDER = r"""
import rclpy
from rclpy.node import Node
from lc_msgs.msg import LaneChangeRequest, TrafficState
from lc_ros import qos
rclpy.init()
node = Node("bystander")
node.create_subscription(TrafficState, qos.TOPIC_STATE, lambda m: None, qos.lockstep_qos())
node.create_subscription(LaneChangeRequest, qos.TOPIC_REQUEST, lambda m: None, qos.queue_qos())
print("reading", flush=True)
rclpy.spin(node)
"""


def test_simulator_waits_for_its_named_readers_not_any_reader(process_group):
    """A third party reading the state makes the count, never a named reader: the simulator waits
    for the planner by name (and gives up naming it); counting alone, the bystander lets it start."""
    bystander = process_group.start("bystander", [sys.executable, "-c", BYSTANDER])
    wait_for_text(bystander, "reading")
    waits = ["-p", "expected_subscribers:=1", "-p", "startup_timeout:=3.0", "-p", "step_timeout:=0.5"]
    named = process_group.start(
        "vehicle_sim_named", ["vehicle_sim_node", "--ros-args", *waits, "-p", "expected_readers:=rsu_planner"]
    )
    assert named.popen.wait(timeout=120) == 3, named.log_tail()
    assert "no 1 subscriber(s) (rsu_planner) on /traffic/state within 3 s" in named.log_path.read_text()
    counted = process_group.start("vehicle_sim_counted", ["vehicle_sim_node", "--ros-args", *waits])
    assert counted.popen.wait(timeout=120) == 3, counted.log_tail()
    assert "no plan on /rsu/plan for request" in counted.log_path.read_text()  # it started: the request went out


def test_simulator_without_a_planner_exits_3_naming_the_missing_plan(process_group):
    sim = process_group.start("vehicle_sim", ["vehicle_sim_node", "--ros-args", "-p", "step_timeout:=0.5"])
    assert sim.popen.wait(timeout=120) == 3, sim.log_tail()
    log = sim.log_path.read_text()
    assert "lockstep stopped: no plan on /rsu/plan for request" in log and "at t0 = 300.00 s within 0.5 s" in log, log


def test_sigterm_closes_the_recording_cleanly(process_group, tmp_path):
    import signal

    from mcap.reader import make_reader

    out = tmp_path / "sigterm.mcap"
    recorder = process_group.start("recorder", [sys.executable, "-m", "paretolane.cli", "record", "--out", str(out)])
    wait_for_text(recorder, "recording")
    os.kill(recorder.popen.pid, signal.SIGTERM)
    assert recorder.popen.wait(timeout=30) == 0, recorder.log_tail()
    with out.open("rb") as stream:
        summary = make_reader(stream).get_summary()  # written at close: the file is complete
    assert summary is not None and summary.statistics.message_count == 0


def test_drawn_drivers_are_recorded_and_the_rsu_plans_with_its_own_model(ros_env, tmp_path):
    """Human drivers drawn per vehicle: the MCAP carries each one's true parameters
    (/traffic/drivers), and the RSU, which reads no driver file, planned with its nominal
    prediction model: `replay --check` with the nominal drivers re-plans the recorded plan."""
    from paretolane.graph.launch import node_list, run_graph
    from paretolane.recording.runlog import read_run
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import build_scene, load_scenario

    drawn = ["hv.reaction_time={dist: normal, mean: 1.0, sd: 0.3, min: 0.6, max: 1.8}"]
    run = run_graph(
        tmp_path / "drawn.mcap",
        ros_env,
        tmp_path / "logs",
        "min_norm",
        sim_parameters=[f"driver_overrides:={node_list(drawn)}"],
    )
    log = read_run(run.mcap)
    scene = build_scene(load_scenario(), load_drivers(overrides=drawn))
    assert log.drivers is not None and set(log.drivers) == set(scene.ids.tolist())
    recorded = [log.drivers[int(i)]["reaction_time"] for i in scene.ids]
    assert recorded == scene.params.reaction_time.tolist()
    humans = scene.params.model == 0
    assert len(set(scene.params.reaction_time[humans].tolist())) > 3  # really drawn
    replay_check(run.mcap, ros_env)
    assert_none_left(ros_env["ROS_DOMAIN_ID"])


def _receding_graph_equals_offline(ros_env, tmp_path, fault: str):
    """The receding-horizon RSU over the real graph on `fault`: the offline loop's decisions
    (plan, keeps, switches, brakes) and trajectories bit for bit, no collision, and replay --check
    re-derives every recorded answer; (log, planner's decisions, replay's output)."""
    from mpc_tracker.settings import load_mpc_settings
    from paretolane.config.inputs import planner_with_prediction
    from paretolane.graph.launch import node_list, run_graph
    from paretolane.offline.closed_loop import receding_run
    from paretolane.recording.runlog import read_run
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.metrics.safety import run_safety
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import build_scene, load_scenario

    from vehicle_sim import faults

    drivers = load_drivers()
    planner_overrides = planner_with_prediction(["replan.interval=0.5"], drivers)
    run = run_graph(
        tmp_path / f"{fault}.mcap", ros_env, tmp_path / "logs", "min_norm",
        sim_parameters=["receding_interval:=0.5", "receding_latency:=0.1", f"overrides:=['fault.kind={fault}']"],
        planner_parameters=[f"planner_overrides:={node_list(planner_overrides)}"],
    )  # fmt: skip
    log = read_run(run.mcap)
    config = load_scenario(overrides=[f"fault.kind={fault}"])
    scene = build_scene(config, drivers)
    offline, planner = receding_run(
        scene, config, load_planner_settings(overrides=planner_overrides), load_mpc_settings(), log.t[-1],
        lambda sim, t_start: faults.arm(sim, config["fault"], t_start),
    )  # fmt: skip
    assert [(p.action, p.revision) for p in log.plans] == [(d.action, d.plan.revision) for d in planner.log]
    k0 = int(np.flatnonzero(log.t >= offline.t[0] - 1e-9)[0])
    columns = [list(log.ids).index(v) for v in offline.ids]
    assert np.array_equal(log.x_front[k0:][:, columns], offline.x_front)
    assert np.allclose(log.y_front[k0:][:, columns], offline.y_front, atol=1e-9)
    assert np.array_equal(log.lanes[k0:][:, columns], offline.lanes)
    assert run_safety(log, drivers, 300.0)["collisions"] == 0
    return log, replay_check(run.mcap, ros_env)


def test_receding_horizon_graph_equals_the_offline_loop_and_replays(ros_env, tmp_path):
    """Vehicle 10 brakes hard one second into the lane change: the receding-horizon RSU over the
    real graph makes the offline loop's decisions (plan, keeps, a brake) and drives the
    same trajectories; no collision; replay --check re-derives every recorded answer."""
    log, replayed = _receding_graph_equals_offline(ros_env, tmp_path, "leader_brakes")
    assert "brake" in {p.action for p in log.plans}
    assert log.guard and {e.ahead_id for e in log.guard} == {10}  # the onboard layer acted, toward vehicle 10
    assert f"{len(log.plans)} plans (receding horizon" in replayed and "reproduced exactly" in replayed


def test_upstream_joiner_over_the_graph_equals_the_offline_loop_and_replays(ros_env, tmp_path):
    """The upstream joiner through the real graph: the simulator publishes it on the ramp, then in
    the target lane; the receding RSU's decisions and the trajectories are the offline loop's."""
    from vehicle_sim.faults import JOINER_ID
    from vehicle_sim.road import RAMP_LANE, TARGET_LANE

    log, _ = _receding_graph_equals_offline(ros_env, tmp_path, "upstream_joiner")
    j = log.column(JOINER_ID)
    assert log.lanes[0, j] == RAMP_LANE and log.lanes[-1, j] == TARGET_LANE


def test_graph_on_sumo_equals_the_offline_loop_on_sumo_and_replays(ros_env, tmp_path):
    """vehicle_sim with backend sumo over the real graph: the RSU and tracker unchanged, the same
    trajectories as the offline closed loop on SUMO, SUMO's files in sumo_folder, and
    replay --check re-derives the recorded plan."""
    from mpc_tracker.settings import load_mpc_settings
    from paretolane.config.inputs import planner_with_prediction
    from paretolane.graph.launch import run_graph
    from paretolane.offline.closed_loop import closed_loop_run
    from paretolane.recording.runlog import read_run
    from rsu_planner.settings import load_planner_settings
    from rsu_planner.state import planning_state
    from rsu_planner.trajectory import lane_change_start
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import build_scene, load_scenario

    run = run_graph(
        tmp_path / "sumo.mcap", ros_env, tmp_path / "logs", "min_norm",
        sim_parameters=["backend:=sumo", f"sumo_folder:={tmp_path / 'sumo'}"],
        planner_parameters=["overrides:=['backend=sumo']"],  # the RSU predicts the world SUMO drives
    )  # fmt: skip
    assert (tmp_path / "sumo" / "road.net.xml").is_file() and (tmp_path / "sumo" / "scene.rou.xml").is_file()
    assert run.timing["engine_step_s"] > 0
    log = read_run(run.mcap)
    drivers = load_drivers()
    settings = load_planner_settings(overrides=planner_with_prediction([], drivers))
    config = load_scenario(overrides=["backend=sumo"])
    scene = build_scene(config, drivers)
    state = planning_state(scene, config, settings)
    # the graph's plan, driven offline from the same scene: the RSU planned from SUMO's state at t0,
    # which is the scene's to 5e-7 m (SUMO's departure positions), and in SUMO's world a front moves
    # with that (the builtin world's did not); the distance offset from the plan's distance
    recorded = log.plan
    _, _, _, _, natural = lane_change_start(state, np.array([[recorded.wait, recorded.duration, recorded.v_end, 0.0]]))
    offset = round(float(recorded.distance - natural[0]) * 10) / 10  # decisions are on a 0.1 grid
    decisions = np.array([recorded.wait, recorded.duration, recorded.v_end, offset])
    assert recorded.t_start == pytest.approx(state.t0 + decisions[0])
    offline = closed_loop_run(scene, config, state, decisions, load_mpc_settings(), log.t[-1])
    k0 = int(np.flatnonzero(log.t >= offline.t[0] - 1e-9)[0])
    columns = [list(log.ids).index(v) for v in offline.ids]
    # not bit for bit as on the builtin engine: AV_LC differs by 2e-9 m from the first step of
    # stage 2 and the followers by up to 5e-7 m at the end (measured; cause not isolated)
    assert np.allclose(log.x_front[k0:][:, columns], offline.x_front, rtol=0, atol=1e-6)
    assert np.allclose(log.y_front[k0:][:, columns], offline.y_front, rtol=0, atol=1e-6)
    replayed = replay_check(run.mcap, ros_env)
    assert "plan reproduced exactly" in replayed


def test_a_scene_sumo_makes_runs_over_the_graph_and_replays(ros_env, tmp_path):
    """scenario_sumo_native.yaml over the real graph: the RSU plans at t0 = 60 s from the state
    SUMO's own traffic made, AV_LC arrives in the target lane, later flow vehicles are recorded
    beside the scene, and replay --check re-derives the plan."""
    from paretolane.graph.launch import run_graph
    from paretolane.recording.runlog import read_run
    from vehicle_sim.scenario import scenario_file

    path = scenario_file("sumo_native")
    run = run_graph(
        tmp_path / "native.mcap", ros_env, tmp_path / "logs", "min_norm",
        sim_parameters=[f"scenario_file:={path}"], planner_parameters=[f"scenario_file:={path}"],
    )  # fmt: skip
    log = read_run(run.mcap)
    assert log.t[0] == pytest.approx(60.0) and log.plan.status == 0
    av_lc = log.column(0)
    assert log.y_front[-1, av_lc] == pytest.approx(3.5, abs=0.05)
    later = log.ids >= 10000  # departed after t0: not in the scene, recorded beside it
    assert later.any() and np.all(np.isnan(log.x_front[0, later]))
    replayed = replay_check(run.mcap, ros_env)
    assert "plan reproduced exactly" in replayed


def test_two_lane_changers_on_sumo_over_the_graph_equal_the_services_loop_and_replay(ros_env, tmp_path):
    """`paretolane run` on scenario_sumo_two_lane_changers.yaml: two AVs ask at t0, the RSU plans
    AV_LC first and vehicle 1500 in the world AV_LC's plan commits, the tracker drives both (one
    MPC each), SUMO steps the traffic. Every published state equals, byte for byte, the same
    lockstep run in one process (`paretolane.offline.services_loop`); the run's own replay --check
    re-derives both plans; both end in the target lane, 1500 on SUMO's IDM after its t_end."""
    from mcap.reader import make_reader
    from mpc_tracker.settings import load_mpc_settings
    from paretolane.config.inputs import planner_with_prediction
    from paretolane.offline.services_loop import services_run
    from paretolane.recording.runlog import read_run
    from rsu_planner.settings import load_planner_settings
    from vehicle_sim.parameters import load_drivers
    from vehicle_sim.scenario import ROLE_AV, ROLE_AV_LC, load_scenario, scenario_file

    from lc_ros import messages, state_cdr

    command = ["run", "--out", str(tmp_path), "--domain-id", ros_env["ROS_DOMAIN_ID"]]
    done = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", *command], env=ros_env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "2 plans of 2 vehicles reproduced exactly" in done.stdout and "all hold" in done.stdout, done.stdout
    [mcap] = tmp_path.glob("*/run.mcap")
    log = read_run(mcap)
    plans = {p.vehicle_id: p for p in log.plans}
    assert sorted(plans) == [0, 1500] and all(p.status == 0 for p in plans.values())
    assert log.plans[0].vehicle_id == 0  # furthest along: planned first
    for vehicle in (0, 1500):
        assert log.y_front[-1, log.column(vehicle)] == pytest.approx(3.5, abs=0.05)
    tracker_log = next(tmp_path.glob("*/logs/mpc_tracker.log")).read_text()
    assert "vehicle 1500: tracking" in tracker_log and "no longer changing lanes" in tracker_log
    drivers = load_drivers()
    settings = load_planner_settings(overrides=planner_with_prediction([], drivers))
    alone = services_run(load_scenario(scenario_file("sumo_two_lane_changers")), drivers, settings, load_mpc_settings())
    assert alone.collisions == [] and len(alone.plans) == 2
    recorded = {}
    with mcap.open("rb") as stream:
        for _, _, message in make_reader(stream).iter_messages(topics=["/traffic/state"]):
            recorded[state_cdr.header_stamp_ns(message.data)] = state_cdr.signed_part(message.data)
    assert recorded == {t_ns: state_cdr.signed_part(data) for t_ns, data in alone.states.items()}  # but signatures
    t_end_ns = messages.ns_from_seconds(plans[1500].t_end)
    for t_ns, data in recorded.items():  # a lane changer until its t_end, then an AV on SUMO's model
        vehicles = messages.vehicles_from_cdr(data)
        role = int(vehicles.roles[list(vehicles.ids).index(1500)])
        assert role == (ROLE_AV if t_ns >= t_end_ns else ROLE_AV_LC), t_ns

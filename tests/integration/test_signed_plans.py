"""Forgeries from a third process on the graph's domain (issue #37): plans, traffic states,
requests and commands, taken without keys, rejected with them; the signed run then equals the
clean signed run byte for byte."""

import subprocess
import sys
import time

import pytest

# On every request, before the RSU can answer: INFEASIBLE (the car would stay in its lane)
# unsigned and as `rsu` with a key of its own; OK plans signed by that impostor and with the
# vehicle's real key (not permitted to plan); then a cancel of it, unsigned. On every state: a
# copy at the same stamp with the vehicles 20 m further on, unsigned and as an impostor
# `simulator`; a full-braking command for it, unsigned and with the RSU's real key (not
# permitted to command).
FORGER = r"""
import os
import rclpy
from cryptography.hazmat.primitives.asymmetric import ec
from rclpy.node import Node

from lc_msgs.msg import ControlCommand, LaneChangePlan, LaneChangeRequest, TrafficState
from lc_ros import messages, qos, signed_messages, state_cdr
from lc_ros.v2x_auth import Signer

rclpy.init()
node = Node("forger")
plans = node.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.queue_qos())
requests = node.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.queue_qos())
states = node.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
commands = node.create_publisher(ControlCommand, qos.TOPIC_CONTROL, qos.lockstep_qos())
keys = os.environ["FORGER_KEYS"]
impostor_rsu = Signer("rsu", ec.generate_private_key(ec.SECP256R1()))
impostor_simulator = Signer("simulator", ec.generate_private_key(ec.SECP256R1()))
vehicle, rsu = Signer.from_folder(keys, "vehicle-0"), Signer.from_folder(keys, "rsu")
forged = set()


def forge(request):
    if request.cancel or request.request_id in forged:
        return
    forged.add(request.request_id)
    now = node.get_clock().now().nanoseconds
    for signer in (None, impostor_rsu):
        plan = LaneChangePlan(request_id=request.request_id, vehicle_id=request.vehicle_id, t0=request.t0,
                              status=LaneChangePlan.STATUS_INFEASIBLE, reason="forged: no room")
        plans.publish(plan if signer is None else signed_messages.sign(plan, signer, now))
    for signer in (impostor_rsu, vehicle):
        plan = LaneChangePlan(request_id=request.request_id, vehicle_id=request.vehicle_id, t0=request.t0,
                              status=LaneChangePlan.STATUS_OK, t_start=request.t0, t_end=request.t0 + 2.0,
                              duration=2.0, x_coeffs=[0.0, 40.0, 0, 0, 0, 0], y_coeffs=[0.0] * 6)
        plans.publish(signed_messages.sign(plan, signer, now))
    cancel = LaneChangeRequest(request_id=request.request_id + 1, vehicle_id=request.vehicle_id, t0=request.t0,
                               target_lane=request.target_lane, cancel=True)
    cancel.header = request.header
    requests.publish(cancel)
    print("forged answers to request", request.request_id, flush=True)


def forge_state(data):
    t_ns, frame, columns = state_cdr.decode(data, 1000)
    if "forged" in frame:
        return
    columns = {name: values.copy() for name, values in columns.items()}
    columns["x"] += 20.0
    moved = state_cdr.encode(t_ns, frame + "-forged", columns)
    states.publish(moved)
    states.publish(signed_messages.sign_state(moved, impostor_simulator, t_ns))
    changers = columns["id"][columns["role"] == 2]
    for signer in (None, rsu):
        command = ControlCommand(vehicle_id=int(changers[0]) if len(changers) else 0, acceleration=-9.0)
        command.header.stamp = messages.stamp(t_ns)
        commands.publish(command if signer is None else signed_messages.sign(command, signer, t_ns))


node.create_subscription(LaneChangeRequest, qos.TOPIC_REQUEST, forge, qos.queue_qos())
node.create_subscription(TrafficState, qos.TOPIC_STATE, forge_state, qos.lockstep_qos(), raw=True)
print("forger ready", flush=True)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""


NODES = ("vehicle_sim", "mpc_tracker", "rsu_planner")


def _states(path, keys=None, everything=False) -> list[bytes]:
    """The recorded TrafficStates' bytes but their signatures (a new one each run: ECDSA's nonce):
    the simulator's (the recorder keeps all the topic carried): with `keys` those whose signature
    holds, else those not marked forged; or `everything`."""
    from lc_ros.signed_messages import PERMITTED
    from lc_ros.state_cdr import auth_of, decode, signed_part
    from lc_ros.v2x_auth import Envelope, Verifier
    from mcap.reader import make_reader

    with path.open("rb") as stream:
        states = [m.data for _, c, m in make_reader(stream).iter_messages() if c.topic == "/traffic/state"]
    if keys is not None:
        verifier, permitted = Verifier.from_folder(keys, 10**9), PERMITTED["TrafficState"]
        states = [d for d in states if verifier.check(signed_part(d), Envelope(*auth_of(d)), None, permitted) is None]
    elif not everything:
        states = [d for d in states if "forged" not in decode(d, 1000)[1]]
    return [signed_part(data) for data in states]


@pytest.mark.slow
def test_forgeries_are_taken_without_keys_and_rejected_with_them(process_group, ros_env, tmp_path):
    from lc_ros.v2x_auth import make_keys
    from paretolane.graph.launch import run_graph

    keys = tmp_path / "keys"
    make_keys(keys)
    clean = run_graph(tmp_path / "clean.mcap", ros_env, tmp_path / "logs_clean", "min_norm", keys=keys)
    clean_logs = {node: (tmp_path / "logs_clean" / f"{node}.log").read_text() for node in NODES}
    assert "rejected messages" not in clean_logs["vehicle_sim"]  # a clean signed run rejects nothing
    assert all("rejected messages: none" in clean_logs[node] for node in ("mpc_tracker", "rsu_planner")), clean_logs
    forger = process_group.start("forger", [sys.executable, "-c", FORGER], env=ros_env | {"FORGER_KEYS": str(keys)})
    deadline = time.monotonic() + 60
    while "forger ready" not in forger.log_path.read_text(errors="replace"):
        assert forger.popen.poll() is None and time.monotonic() < deadline, forger.log_tail()
        time.sleep(0.05)
    signed = run_graph(tmp_path / "signed.mcap", ros_env, tmp_path / "logs_signed", "min_norm", keys=keys)
    assert "forged answers to request" in forger.log_path.read_text()
    ours = _states(signed.mcap, keys)
    assert ours == _states(clean.mcap) and len(_states(signed.mcap, everything=True)) > len(ours)  # byte for byte
    logs = {node: (tmp_path / "logs_signed" / f"{node}.log").read_text() for node in NODES}
    expected = {
        "vehicle_sim": ["LaneChangePlan: unsigned: 1", "LaneChangePlan: bad signature: 2",
                        "LaneChangePlan: signer not permitted: 1", "ControlCommand: unsigned",
                        "ControlCommand: signer not permitted"],
        "mpc_tracker": ["LaneChangePlan: unsigned: 1", "LaneChangePlan: bad signature: 2",
                        "LaneChangePlan: signer not permitted: 1", "TrafficState: unsigned",
                        "TrafficState: bad signature", "LaneChangeRequest: unsigned: 1"],
        "rsu_planner": ["TrafficState: unsigned", "TrafficState: bad signature", "LaneChangeRequest: unsigned: 1"],
    }  # fmt: skip
    for node, lines in expected.items():
        assert all(line in logs[node] for line in lines), (node, lines, logs[node][-3000:])
    # the recordings checked after the fact: the clean one all held, the forgeries in the other named
    from paretolane.recording.signatures import SIGNED_TOPICS, check_signatures

    clean_check, forged_check = check_signatures(clean.mcap, keys), check_signatures(signed.mcap, keys)
    carried = set(SIGNED_TOPICS) - {"/rsu/merge_advice"}  # (the paper's scene has no lane drop: no gap advice)
    assert clean_check.rejected == 0 and set(clean_check.held) == carried, clean_check.line()
    assert forged_check.held == clean_check.held, forged_check.line()
    assert forged_check.failed["/rsu/plan"] == {"unsigned": 1, "bad signature": 2, "signer not permitted": 1}
    assert forged_check.failed["/rsu/lane_change_request"] == {"unsigned": 1}
    assert set(forged_check.failed["/traffic/state"]) == {"unsigned", "bad signature"}
    assert set(forged_check.failed["/av_lc/control"]) == {"unsigned", "signer not permitted"}
    for mcap, status in ((clean.mcap, 0), (signed.mcap, 1)):  # the run folder's keys/ found by default
        done = subprocess.run([sys.executable, "-m", "paretolane.cli", "replay", "--check", str(mcap)],
                              env=ros_env, capture_output=True, text=True, timeout=300)  # fmt: skip
        assert done.returncode == status and f"(keys {keys})" in done.stdout, done.stdout + done.stderr
    # the same forger against the same graph without keys: its answer, states and commands are taken
    unsigned = run_graph(tmp_path / "unsigned.mcap", ros_env, tmp_path / "logs_unsigned", "min_norm")
    assert _states(unsigned.mcap) != _states(clean.mcap)
    sim_log = (tmp_path / "logs_unsigned" / "vehicle_sim.log").read_text()
    # the simulator acted on a forgery: the forged refusal (when it beats the RSU's answer: a race the
    # forger wins only sometimes, now that the simulator waits for the RSU by name) or a forged
    # full-braking command, driven in its step (the tracker's own command then comes for a past step:
    # never in the clean run, where the simulator waits for it)
    assert "forged: no room" in sim_log or "command for a past or far step" in sim_log, sim_log[-2000:]
    assert "command for a past or far step" not in clean_logs["vehicle_sim"]


@pytest.mark.parametrize(
    ("node", "missing"),
    [("rsu_planner_node", "rsu.key: no usable private key for signer 'rsu'"),
     ("mpc_tracker_node", "vehicle-0.key: no usable private key for signer 'vehicle-0'"),
     ("vehicle_sim_node", "simulator.key: no usable private key for signer 'simulator'")],
)  # fmt: skip
def test_a_node_without_its_keys_refuses_to_start_in_one_line(ros_env, tmp_path, node, missing):
    done = subprocess.run([node, "--ros-args", "-p", f"keys_folder:={tmp_path}", "-p", "warm_up_plan:=false"]
                          if node == "rsu_planner_node" else [node, "--ros-args", "-p", f"keys_folder:={tmp_path}"],
                          env=ros_env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert f"{tmp_path}/{missing}" in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr

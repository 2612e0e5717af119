"""Forged plans from a third process on the graph's domain (issue #37): taken without keys,
rejected with them, and the signed run then equals the clean signed run byte for byte."""

import subprocess
import sys
import time

import pytest

# Answers every lane-change request at once, before the RSU can: an INFEASIBLE answer (the
# car would stay in its lane) unsigned, and the same claiming the RSU's name with a key of its own.
FORGER = r"""
import rclpy
from cryptography.hazmat.primitives.asymmetric import ec
from rclpy.node import Node

from lc_msgs.msg import LaneChangePlan, LaneChangeRequest
from lc_ros import qos, signed_messages
from lc_ros.v2x_auth import Signer

rclpy.init()
node = Node("forger")
plans = node.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.queue_qos())
impostor = Signer("rsu", ec.generate_private_key(ec.SECP256R1()))


def forge(request):
    for signer in (None, impostor):
        plan = LaneChangePlan(request_id=request.request_id, vehicle_id=request.vehicle_id, t0=request.t0,
                              status=LaneChangePlan.STATUS_INFEASIBLE, reason="forged: no room")
        if signer is not None:
            signed_messages.sign(plan, signer, node.get_clock().now().nanoseconds)
        plans.publish(plan)
    print("forged answers to request", request.request_id, flush=True)


node.create_subscription(LaneChangeRequest, qos.TOPIC_REQUEST, forge, qos.queue_qos())
print("forger ready", flush=True)
try:
    rclpy.spin(node)
except KeyboardInterrupt:
    pass
"""


def _states(path) -> list[bytes]:
    from mcap.reader import make_reader

    with path.open("rb") as stream:
        return [m.data for _, c, m in make_reader(stream).iter_messages() if c.topic == "/traffic/state"]


@pytest.mark.slow
def test_forged_answers_are_taken_without_keys_and_rejected_with_them(process_group, ros_env, tmp_path):
    from lc_ros.v2x_auth import make_keys
    from paretolane.graph.launch import run_graph

    keys = tmp_path / "keys"
    make_keys(keys)
    clean = run_graph(tmp_path / "clean.mcap", ros_env, tmp_path / "logs_clean", "min_norm", keys=keys)
    forger = process_group.start("forger", [sys.executable, "-c", FORGER])
    deadline = time.monotonic() + 60
    while "forger ready" not in forger.log_path.read_text(errors="replace"):
        assert forger.popen.poll() is None and time.monotonic() < deadline, forger.log_tail()
        time.sleep(0.05)
    signed = run_graph(tmp_path / "signed.mcap", ros_env, tmp_path / "logs_signed", "min_norm", keys=keys)
    assert "forged answers to request" in forger.log_path.read_text()
    assert _states(signed.mcap) == _states(clean.mcap)  # every trajectory sample, byte for byte
    for node in ("vehicle_sim", "mpc_tracker"):
        log = (tmp_path / "logs_signed" / f"{node}.log").read_text()
        assert "LaneChangePlan: unsigned: 1" in log and "LaneChangePlan: bad signature: 1" in log, log[-2000:]
    # the same forger against the same graph without keys: its answer is the one taken
    unsigned = run_graph(tmp_path / "unsigned.mcap", ros_env, tmp_path / "logs_unsigned", "min_norm")
    assert _states(unsigned.mcap) != _states(clean.mcap)
    sim_log = (tmp_path / "logs_unsigned" / "vehicle_sim.log").read_text()
    assert "forged: no room" in sim_log, sim_log[-2000:]


@pytest.mark.parametrize(
    ("node", "missing"),
    [("rsu_planner_node", "rsu.key: no usable private key for signer 'rsu'"),
     ("mpc_tracker_node", "root.crt: no usable certificate"), ("vehicle_sim_node", "root.crt: no usable certificate")],
)  # fmt: skip
def test_a_node_without_its_keys_refuses_to_start_in_one_line(ros_env, tmp_path, node, missing):
    done = subprocess.run([node, "--ros-args", "-p", f"keys_folder:={tmp_path}", "-p", "warm_up_plan:=false"]
                          if node == "rsu_planner_node" else [node, "--ros-args", "-p", f"keys_folder:={tmp_path}"],
                          env=ros_env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr, done.stderr
    assert f"{tmp_path}/{missing}" in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr

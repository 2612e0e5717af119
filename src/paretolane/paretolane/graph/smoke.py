"""Smoke graph: two OS processes exchange lc_msgs/TrafficState over DDS.

`paretolane smoke talk` publishes a fixed, known TrafficState; `paretolane smoke listen`
waits for one and writes it as JSON; `paretolane smoke run` starts both on a private
domain, checks the received content field by field and stops both processes.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from paretolane.graph.dds import graph_env
from paretolane.graph.processes import ProcessGroup

TOPIC = "/traffic/state"
SMOKE_VEHICLE_COUNT = 3
PUBLISH_PERIOD = 0.1  # s between smoke messages
LISTEN_TIMEOUT = 30.0  # s the listener waits for the first message


def smoke_traffic_state_dict() -> dict[str, Any]:
    """The known content the talker publishes (every field set to a distinct value)."""
    vehicles = []
    for i in range(SMOKE_VEHICLE_COUNT):
        vehicles.append(
            {
                "id": 10 + i,
                "lane": i % 2,
                "role": i % 3,
                "x": 100.25 + 30.5 * i,
                "y": 0.125 * i,
                "heading": 0.01 * i,
                "v": 20.0 + i,
                "a": -0.5 + 0.25 * i,
                "jerk": 0.0625 * i,
                "length": 5.0,
                "width": 2.0,
            }
        )
    return {
        "header": {"stamp": {"sec": 300, "nanosec": 500_000_000}, "frame_id": "road"},
        "vehicles": vehicles,
    }


def _build_message(data: dict[str, Any]):
    from lc_msgs.msg import TrafficState, VehicleState

    message = TrafficState()
    message.header.stamp.sec = data["header"]["stamp"]["sec"]
    message.header.stamp.nanosec = data["header"]["stamp"]["nanosec"]
    message.header.frame_id = data["header"]["frame_id"]
    message.vehicles = [VehicleState(**vehicle) for vehicle in data["vehicles"]]
    return message


def talk(duration: float) -> int:
    import rclpy

    rclpy.init()
    node = rclpy.create_node("paretolane_smoke_talker")
    publisher = node.create_publisher(_traffic_state_type(), TOPIC, 10)
    message = _build_message(smoke_traffic_state_dict())
    deadline = time.monotonic() + duration
    try:
        while time.monotonic() < deadline:
            publisher.publish(message)
            rclpy.spin_once(node, timeout_sec=PUBLISH_PERIOD)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def listen(out: Path, timeout: float) -> int:
    import rclpy

    from paretolane.recording.msg_convert import message_to_dict

    rclpy.init()
    node = rclpy.create_node("paretolane_smoke_listener")
    received: list[Any] = []
    node.create_subscription(_traffic_state_type(), TOPIC, received.append, 10)
    deadline = time.monotonic() + timeout
    try:
        while not received and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if not received:
        print(f"smoke listener: no message on {TOPIC} within {timeout:.0f} s", file=sys.stderr)
        return 1
    out.write_text(json.dumps(message_to_dict(received[0])))
    return 0


def _traffic_state_type():
    from lc_msgs.msg import TrafficState

    return TrafficState


def compare(received: dict[str, Any], expected: dict[str, Any]) -> list[str]:
    """Field-by-field differences between received and expected smoke content."""
    problems = []
    if received["header"] != expected["header"]:
        problems.append(f"header: got {received['header']}, expected {expected['header']}")
    if len(received["vehicles"]) != len(expected["vehicles"]):
        problems.append(f"vehicles: got {len(received['vehicles'])}, expected {len(expected['vehicles'])}")
    for index, (got, want) in enumerate(zip(received["vehicles"], expected["vehicles"], strict=False)):
        for key, value in want.items():
            if got.get(key) != value:
                problems.append(f"vehicles[{index}].{key}: got {got.get(key)!r}, expected {value!r}")
    return problems


def run(domain_id: int | None, log_dir: Path | None) -> int:
    """Start talker and listener as separate processes; 0 when the content matches."""
    domain, env = graph_env(domain_id)  # DdsConfigError: cli.main reports it
    logs = Path(log_dir) if log_dir else Path(tempfile.mkdtemp(prefix="paretolane-smoke-"))
    out = logs / "received.json"
    print(f"smoke graph on ROS_DOMAIN_ID={domain}, logs in {logs}")
    cli = [sys.executable, "-m", "paretolane.cli", "smoke"]
    with ProcessGroup(env, logs) as group:
        group.start("talker", [*cli, "talk", "--duration", str(LISTEN_TIMEOUT + 5)])
        listener = group.start("listener", [*cli, "listen", "--out", str(out)])
        status = listener.popen.wait(timeout=LISTEN_TIMEOUT + 10)
    if status != 0:
        print(f"smoke: listener failed (exit {status}):\n{listener.log_tail()}", file=sys.stderr)
        return 1
    problems = compare(json.loads(out.read_text()), smoke_traffic_state_dict())
    for problem in problems:
        print(f"smoke: {problem}", file=sys.stderr)
    if problems:
        return 1
    print(f"smoke: TrafficState with {SMOKE_VEHICLE_COUNT} vehicles received intact across processes")
    return 0

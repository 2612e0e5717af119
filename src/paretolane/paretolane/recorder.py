"""`paretolane record`: every project topic, as serialized CDR, into a rosbag2-compatible MCAP.

Profile `ros2`; one schema per type named `pkg/msg/Type`, encoding `ros2msg`, data = the
type's .msg text followed by each dependency's text under a line of 80 '=' and
`MSG: pkg/Type` (as rosbag2 writes it); messages `cdr`, exactly the bytes received.
log_time = receive time (wall clock, ns); publish_time = the message's stamp (sim time):
its first field (every stamped project type and /clock), or for a MarkerArray its first
marker's (the receive time only for an empty one). SIGINT/SIGTERM close the file cleanly; the chunks written before an
abrupt kill remain readable.
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time
from pathlib import Path

from lc_ros.state_cdr import STAMP_FIRST, STAMP_OF_FIRST_ELEMENT, header_stamp_ns

from lc_ros import qos
from paretolane.options import at_least

# topic -> (type, QoS profile factory, where its stamp is)
TOPICS = {
    qos.TOPIC_CLOCK: ("rosgraph_msgs/msg/Clock", qos.lockstep_qos, STAMP_FIRST),
    qos.TOPIC_STATE: ("lc_msgs/msg/TrafficState", qos.lockstep_qos, STAMP_FIRST),
    qos.TOPIC_REQUEST: ("lc_msgs/msg/LaneChangeRequest", qos.queue_qos, STAMP_FIRST),
    qos.TOPIC_PLAN: ("lc_msgs/msg/LaneChangePlan", qos.queue_qos, STAMP_FIRST),
    qos.TOPIC_FRONT: ("lc_msgs/msg/ParetoFront", qos.latched_qos, STAMP_FIRST),
    qos.TOPIC_CONTROL: ("lc_msgs/msg/ControlCommand", qos.lockstep_qos, STAMP_FIRST),
    qos.TOPIC_DRIVERS: ("lc_msgs/msg/DriverTable", qos.latched_qos, STAMP_FIRST),
    qos.TOPIC_PLAN_PATH: ("nav_msgs/msg/Path", qos.latched_qos, STAMP_FIRST),
    qos.TOPIC_MARKERS: ("visualization_msgs/msg/MarkerArray", qos.lockstep_qos, STAMP_OF_FIRST_ELEMENT),
}
PRIMITIVES = {
    "bool",
    "byte",
    "char",
    "float32",
    "float64",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "string",
    "wstring",
}
SEPARATOR = "=" * 80
DRAIN_ROUNDS = 200  # on stop: spin until a round brings nothing new (at most this many rounds)
DRAIN_WAIT = 0.05  # s per drain round


def _msg_file(package: str, name: str) -> Path:
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        candidate = Path(prefix) / "share" / package / "msg" / f"{name}.msg"
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"{package}/msg/{name}.msg not found on AMENT_PREFIX_PATH")


def _dependencies(package: str, text: str) -> list[tuple[str, str]]:
    found = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or "=" in line:  # blank, comment, or a constant (always primitive)
            continue
        base = line.split()[0].split("[", 1)[0].split("<=", 1)[0]
        if base in PRIMITIVES:
            continue
        pkg, _, name = base.rpartition("/")
        found.append((pkg or package, name))
    return found


def ros2msg_schema(type_name: str) -> bytes:
    """The rosbag2 schema text of `pkg/msg/Type` with all its dependencies."""
    package, _, name = type_name.split("/")
    top = _msg_file(package, name).read_text()
    parts, seen, queue = [top], set(), _dependencies(package, top)
    while queue:
        dep_package, dep_name = queue.pop(0)
        if (dep_package, dep_name) in seen:
            continue
        seen.add((dep_package, dep_name))
        text = _msg_file(dep_package, dep_name).read_text()
        parts.append(f"{SEPARATOR}\nMSG: {dep_package}/{dep_name}\n{text}")
        queue.extend(_dependencies(dep_package, text))
    return "\n".join(part.rstrip("\n") for part in parts).encode() + b"\n"


class McapRecorder:
    """An open MCAP file with one channel per topic."""

    def __init__(self, path: Path, topics: dict = TOPICS):
        from mcap.writer import Writer

        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = path.open("wb")
        self.writer = Writer(self._stream, chunk_size=64 * 1024)
        self.writer.start(profile="ros2", library="paretolane-recorder")
        self.channels, self.stamp_at, self.counts = {}, {}, {}
        for topic, (type_name, _, stamp_at) in topics.items():
            schema = self.writer.register_schema(type_name, "ros2msg", ros2msg_schema(type_name))
            self.channels[topic] = self.writer.register_channel(topic, "cdr", schema)
            self.stamp_at[topic] = stamp_at
            self.counts[topic] = 0
        self.closed = False

    def write(self, topic: str, data: bytes, log_time: int | None = None) -> None:
        log_time = time.time_ns() if log_time is None else log_time
        stamp = header_stamp_ns(data, self.stamp_at[topic])
        self.writer.add_message(
            self.channels[topic], log_time, data, stamp if stamp is not None else log_time, sequence=self.counts[topic]
        )
        self.counts[topic] += 1

    def close(self) -> None:
        if not self.closed:
            self.writer.finish()
            self._stream.close()
            self.closed = True


def _message_class(type_name: str):
    import importlib

    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def run(out: Path, duration: float | None, ready_topics: list[str] = ()) -> int:
    import rclpy
    from lc_ros.lean_executor import LeanExecutor
    from rclpy.executors import ExternalShutdownException
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    stopping = {"flag": False}

    def stop(signum, frame):  # SIGINT / SIGTERM: finish taking what arrived, then close the file
        stopping["flag"] = True

    # handlers first: a stop that comes while starting up must still leave a valid file
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    recorder = McapRecorder(out)
    node = None
    try:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        node = Node("paretolane_recorder")
        for topic, (type_name, qos_profile, _) in TOPICS.items():
            node.create_subscription(
                _message_class(type_name),
                topic,
                lambda data, topic=topic: recorder.write(topic, data),
                qos_profile(),
                raw=True,
            )
        executor = LeanExecutor(context=node.context)  # one for the run, its wait set reused (lean_executor)
        executor.add_node(node)
        print(f"recording {len(TOPICS)} topics to {out}", flush=True)
        deadline = None if duration is None else time.monotonic() + duration
        waiting = list(ready_topics)
        while not stopping["flag"] and (deadline is None or time.monotonic() < deadline):
            executor.spin_once(timeout_sec=0.02 if waiting else 0.1)
            # discovery is pairwise: say when this recorder sees the publishers it must not miss
            if waiting and all(node.count_publishers(topic) >= 1 for topic in waiting):
                print(f"ready: publishers seen on {', '.join(waiting)}", flush=True)
                waiting = []
        drained = sum(recorder.counts.values())
        for _ in range(DRAIN_ROUNDS):  # messages already delivered to this process are written too
            executor.spin_once(timeout_sec=DRAIN_WAIT)
            total = sum(recorder.counts.values())
            if total == drained:
                break
            drained = total
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        recorder.close()
        total = sum(recorder.counts.values())
        print(
            f"closed {out}: {total} messages (" + ", ".join(f"{t} {n}" for t, n in recorder.counts.items() if n) + ")",
            flush=True,
        )
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, required=True, help="MCAP file to write")
    parser.add_argument(
        "--duration", type=at_least(float, 0.0), help="stop after this many seconds (default: until Ctrl-C)"
    )
    parser.add_argument(
        "--ready-when",
        nargs="*",
        default=[],
        metavar="TOPIC",
        help="print 'ready' once publishers on these topics are discovered",
    )


def main(args: argparse.Namespace) -> int:
    if args.out.exists():
        print(f"paretolane record: {args.out} exists; refusing to overwrite a recording", file=sys.stderr)
        return 2
    try:  # the file can be made there: checked before anything starts (a read-only folder, a file in the way)
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.open("wb").close()
        args.out.unlink()
    except OSError as error:
        print(f"paretolane record: --out {args.out}: cannot write there ({error.strerror or error})", file=sys.stderr)
        return 2
    return run(args.out, args.duration, args.ready_when)

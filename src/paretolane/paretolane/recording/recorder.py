"""`paretolane record`: every project topic, as serialized CDR, into a rosbag2-compatible MCAP.

Profile `ros2`; one schema per type named `pkg/msg/Type`, encoding `ros2msg`, data = the
type's .msg text followed by each dependency's text under a line of 80 '=' and
`MSG: pkg/Type` (as rosbag2 writes it); messages `cdr`, exactly the bytes received.
log_time = receive time (wall clock, ns); publish_time = the message's stamp (sim time):
its first field (every stamped project type and /clock), or for a MarkerArray its first
marker's (the receive time only for an empty one). SIGINT/SIGTERM close the file cleanly.

The file is written through (the stream flushed after each message): every chunk is in the
file as soon as it is complete, and the chunk in progress is closed at least every
FLUSH_INTERVAL, so a SIGKILL or a full disk loses at most that much; such a file has no
summary and every reader of the project reads it up to its last whole chunk
(paretolane.recording.reader), `--recover` rewrites that part as a closed file. A recorder that
cannot write says so in one line and exits 1 (the graph then stops the run, naming it).
"""

from __future__ import annotations

import os
import signal
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from lc_ros.state_cdr import STAMP_FIRST, STAMP_OF_FIRST_ELEMENT, header_stamp_ns

from lc_ros import qos

NODE_NAME = "paretolane_recorder"  # the recorder's node: a reader the simulators wait for by name
METADATA = "paretolane"  # the name of the metadata record `record --metadata` writes
# topic -> (type, QoS profile factory, where its stamp is)
TOPICS = {
    qos.TOPIC_CLOCK: ("rosgraph_msgs/msg/Clock", qos.lockstep_qos, STAMP_FIRST),
    qos.TOPIC_STATE: ("lc_msgs/msg/TrafficState", qos.lockstep_qos, STAMP_FIRST),
    qos.TOPIC_REQUEST: ("lc_msgs/msg/LaneChangeRequest", qos.queue_qos, STAMP_FIRST),
    qos.TOPIC_PLAN: ("lc_msgs/msg/LaneChangePlan", qos.queue_qos, STAMP_FIRST),
    qos.TOPIC_FRONT: ("lc_msgs/msg/ParetoFront", qos.latched_qos, STAMP_FIRST),
    qos.TOPIC_CONTROL: ("lc_msgs/msg/ControlCommand", qos.lockstep_qos, STAMP_FIRST),
    qos.TOPIC_DRIVERS: ("lc_msgs/msg/DriverTable", qos.latched_qos, STAMP_FIRST),
    qos.TOPIC_EVENTS: ("lc_msgs/msg/VehicleEvent", qos.queue_qos, STAMP_FIRST),
    qos.TOPIC_PLAN_PATH: ("nav_msgs/msg/Path", qos.latched_qos, STAMP_FIRST),
    qos.TOPIC_ADVICE: ("lc_msgs/msg/MergeAdvice", qos.queue_qos, STAMP_FIRST),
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
CHUNK_SIZE = 64 * 1024  # bytes of messages per chunk (before compression)
FLUSH_INTERVAL = 1.0  # s (wall clock): the chunk in progress is closed and written at least this often


class RecordingError(RuntimeError):
    """The recording cannot be written (disk full, file gone): one line naming the file and the cause."""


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


def recorded_before_auth(schema_data: bytes, type_name: str) -> bool:
    """Whether a recording's schema is today's `type_name` but for its last field, the auth (a
    recording made before that kind was signed: `lc_ros.state_cdr.with_empty_auth` reads it)."""
    try:
        top = _msg_file(*type_name.split("/")[::2]).read_text().rstrip("\n").splitlines()
    except (FileNotFoundError, TypeError):  # not one of ours (or no pkg/msg/Type name)
        return False
    if not top or not top[-1].startswith("lc_msgs/Signature auth"):
        return False
    recorded = schema_data.decode(errors="replace").split(SEPARATOR)[0].rstrip("\n").splitlines()
    return recorded == top[:-1]


class McapRecorder:
    """An open MCAP file with one channel per topic."""

    def __init__(self, path: Path, topics: dict = TOPICS, metadata: dict[str, str] | None = None):
        from mcap.writer import Writer

        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self._stream = path.open("wb")
        self.writer = Writer(self._stream, chunk_size=CHUNK_SIZE)
        self.writer.start(profile="ros2", library="paretolane-recorder")
        if metadata:
            self.writer.add_metadata(METADATA, metadata)
        self.channels, self.stamp_at, self.counts = {}, {}, {}
        for topic, (type_name, _, stamp_at) in topics.items():
            schema = self.writer.register_schema(type_name, "ros2msg", ros2msg_schema(type_name))
            self.channels[topic] = self.writer.register_channel(topic, "cdr", schema)
            self.stamp_at[topic] = stamp_at
            self.counts[topic] = 0
        self.closed, self.failed, self.flushed_at = False, None, time.monotonic()

    def write(self, topic: str, data: bytes, log_time: int | None = None) -> None:
        """Add one message (RecordingError once the file cannot be written)."""
        if self.failed is not None:
            raise RecordingError(self.failed)
        log_time = time.time_ns() if log_time is None else log_time
        stamp = header_stamp_ns(data, self.stamp_at[topic])
        with self._writing():
            self.writer.add_message(
                self.channels[topic],
                log_time,
                data,
                stamp if stamp is not None else log_time,
                sequence=self.counts[topic],
            )
        self.counts[topic] += 1

    def flush_if_due(self) -> None:
        """Close and write the chunk in progress if FLUSH_INTERVAL has passed since the last time."""
        if self.failed is None and time.monotonic() - self.flushed_at >= FLUSH_INTERVAL:
            with self._writing():
                self.writer.flush()
            self.flushed_at = time.monotonic()

    def close(self) -> None:
        """Finish the file (its summary); after a write failure only close it: what was written
        stays readable. Never raises: a failure is in `failed`."""
        if self.closed:
            return
        self.closed = True
        try:
            if self.failed is None:
                with self._writing():
                    self.writer.finish()
        except RecordingError:
            pass  # said by `failed`
        finally:
            try:
                self._stream.close()
            except OSError as error:  # what the buffer still held: the disk took no more
                self.failed = self.failed or f"cannot write {self.path}: {error.strerror or error}"

    @contextmanager
    def _writing(self):
        try:
            yield
        except OSError as error:
            self.failed = f"cannot write {self.path}: {error.strerror or error}"
            raise RecordingError(self.failed) from None


def recover(source: Path, out: Path) -> int:
    """`paretolane record --recover SOURCE --out OUT`: the readable messages of a cut-off recording
    (no summary) as a closed file, schemas and channels as recorded; a closed SOURCE is copied whole."""
    from mcap.writer import Writer

    from paretolane.recording.reader import open_reader

    counts: dict[str, int] = {}
    with source.open("rb") as stream, out.open("wb") as target:
        reader, writer = open_reader(stream), Writer(target, chunk_size=CHUNK_SIZE)
        writer.start(profile="ros2", library="paretolane-recorder --recover")
        schemas, channels, last = {}, {}, None
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.id not in channels:
                if schema is not None and schema.id not in schemas:
                    schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
                schema_id = schemas[schema.id] if schema is not None else 0
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schema_id, dict(channel.metadata)
                )
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time,
                               sequence=message.sequence)  # fmt: skip
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            last = message.publish_time
        writer.finish()
    cut = "cut off" if reader.truncated else "closed already"
    until = f", up to {last / 1e9:.2f} s (sim time)" if last is not None else ""
    print(
        f"recovered {sum(counts.values())} messages of {source} ({cut}){until} into {out}: "
        + (", ".join(f"{t} {n}" for t, n in counts.items()) or "none")
    )
    return 0


def _message_class(type_name: str):
    import importlib

    package, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def run(out: Path, duration: float | None, ready_topics: list[str] = (), metadata: dict[str, str] | None = None) -> int:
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
    recorder = McapRecorder(out, metadata=metadata)
    node = None
    try:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        node = Node(NODE_NAME)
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
            recorder.flush_if_due()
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
    except RecordingError:
        pass  # reported below
    finally:
        recorder.close()
        total = sum(recorder.counts.values())
        if recorder.failed is None:
            print(
                f"closed {out}: {total} messages ("
                + ", ".join(f"{t} {n}" for t, n in recorder.counts.items() if n) + ")",
                flush=True,
            )  # fmt: skip
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if recorder.failed is not None:
        print(
            f"paretolane record: {recorder.failed}; recording stopped after {total} messages "
            f"(`paretolane record --recover {out} --out FILE` reads what was written)",
            file=sys.stderr,
            flush=True,
        )
        return 1
    return 0

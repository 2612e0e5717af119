"""`paretolane bench link`: what each topic costs on the RSU-vehicle link, and the plan's delivery time.

Sizes are the serialized (CDR) bytes DDS carries per message, before RTPS/UDP/IP headers
(about 90 bytes more per datagram): TrafficState with 20, 200 and 1000 vehicles written as
the simulator writes it, and the plan, front, command, request and driver table of a
recorded run (tests/data). Bandwidth: bytes x the simulator's 10 Hz (its rate in real time;
the state, clock and command are sent every step, the others once per lane change).

Delivery time: a sender publishes LaneChangePlans (header stamp = its wall clock) to a
receiver that records now - stamp, on loopback and, where the machine allows network
namespaces, from an "RSU" namespace to a "vehicle" one over a veth pair with the network
DDS profile (paretolane.graph.netns): one machine, one clock, so the difference is exact.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

SIM_RATE_HZ = 10.0  # the simulator's steps per second in real time (dt = 0.1 s)
PER_DATAGRAM_OVERHEAD = 90  # bytes of RTPS + UDP + IPv4 headers around one DATA submessage (approx.)
LINK_MBIT_S = 3.0  # a V2X link at its lowest data rate (ITS-G5 / 802.11p: 3-27 Mbit/s)


def traffic_state_bytes(vehicles: int) -> int:
    from lc_ros import messages

    n = vehicles
    columns = messages.state_columns(
        np.arange(n), np.zeros(n), np.zeros(n), 25.0 * np.arange(n), np.zeros(n), np.zeros(n),
        np.full(n, 25.0), np.zeros(n), np.zeros(n), np.full(n, 5.0), np.full(n, 2.0),
    )  # fmt: skip
    return len(messages.traffic_state_cdr(300 * 10**9, columns))


def recorded_sizes(path: Path) -> dict[str, int]:
    """Largest message of each topic in a recorded run (bytes)."""
    from mcap.reader import make_reader

    sizes: dict[str, int] = {}
    with path.open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages():
            sizes[channel.topic] = max(sizes.get(channel.topic, 0), len(message.data))
    return sizes


SENDER = r"""
import sys, time
import rclpy
from lc_msgs.msg import LaneChangePlan
from lc_ros import qos
rclpy.init()
node = rclpy.create_node("link_sender")
pub = node.create_publisher(LaneChangePlan, "/link/plan", qos.reliable(100, False))
deadline = time.monotonic() + 30
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    time.sleep(0.05)
time.sleep(0.5)  # let the match settle both ways
for k in range(int(sys.argv[1])):
    msg = LaneChangePlan(vehicle_id=k, x_coeffs=[1.0] * 6, y_coeffs=[2.0] * 6, reason="")
    now = time.time_ns()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(now, 10**9)
    pub.publish(msg)
    time.sleep(0.05)
time.sleep(1.0)
node.destroy_node()
rclpy.try_shutdown()
"""

RECEIVER = r"""
import json, sys, time
import rclpy
from lc_msgs.msg import LaneChangePlan
from lc_ros import qos
rclpy.init()
node = rclpy.create_node("link_receiver")
delays = []
def got(msg):
    delays.append((time.time_ns() - (msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec)) / 1e6)
node.create_subscription(LaneChangePlan, "/link/plan", got, qos.reliable(100, False))
count, deadline = int(sys.argv[1]), time.monotonic() + 60
while len(delays) < count and time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)
print(json.dumps(delays))
node.destroy_node()
rclpy.try_shutdown()
"""


def delivery_ms(sender_env, receiver_env, count: int, sender_prefix=(), receiver_prefix=()) -> list[float]:
    """One-way delays (ms) of `count` plans from a sender process to a receiver process."""
    receiver = subprocess.Popen(
        [*receiver_prefix, sys.executable, "-c", RECEIVER, str(count)],
        env=receiver_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    sender = subprocess.Popen(
        [*sender_prefix, sys.executable, "-c", SENDER, str(count)],
        env=sender_env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True,
    )  # fmt: skip
    try:
        out, err = receiver.communicate(timeout=90)
        sender.wait(timeout=30)
    finally:
        for process in (receiver, sender):
            if process.poll() is None:
                process.kill()
                process.wait()
    if receiver.returncode != 0:
        raise RuntimeError(f"link receiver failed: {err.strip()[-300:]}")
    return json.loads(out)


def signing_costs(sizes: dict[str, int], repeats: int = 200) -> None:
    """Sign and verify p50 per message (lc_ros.v2x_auth, real keys in a temporary folder) and the
    bytes signing adds, for one TrafficState per step and for every vehicle signing its own
    10 Hz status message (as each vehicle signs its CAM), against the V2X link's budget."""
    import tempfile
    import time

    from lc_ros.v2x_auth import Signer, Verifier, make_keys

    with tempfile.TemporaryDirectory(prefix="paretolane-keys-") as folder:
        make_keys(Path(folder) / "keys", ("rsu",))
        signer = Signer.from_folder(Path(folder) / "keys", "rsu")
        verifier = Verifier.from_folder(Path(folder) / "keys", window_ns=10**9)
    print(f"signing (ECDSA P-256, SHA-256; p50 of {repeats} messages each, this machine):")
    added = []
    for topic, size in sizes.items():
        payload = bytes(size)
        signing, checking = [], []
        for k in range(repeats):
            started = time.perf_counter()
            envelope = signer.sign(payload, k)
            signing.append(time.perf_counter() - started)
            started = time.perf_counter()
            verifier.check(payload, envelope, k)
            checking.append(time.perf_counter() - started)
        added.append(envelope.size)
        print(f"  {topic:36} sign {1e6 * np.median(signing):6.0f} us, verify {1e6 * np.median(checking):6.0f} us, "
              f"+{envelope.size} B ({100 * envelope.size / size:.1f} %)")  # fmt: skip
    extra = max(added)
    for n in (20, 200, 1000):
        one = extra * 8 * SIM_RATE_HZ / 1e3
        each = n * extra * 8 * SIM_RATE_HZ / 1e6
        print(f"  {n} vehicles: one signed state per step +{one:.1f} kbit/s; each vehicle signing its own "
              f"status +{each:.3f} Mbit/s ({100 * each / LINK_MBIT_S:.0f} % of "
              f"{LINK_MBIT_S:g} Mbit/s)")  # fmt: skip


def bench_link(args) -> int:
    from paretolane.graph.dds import graph_env
    from paretolane.graph.netns import NamespaceError, TwoHosts, host_env

    data = Path(__file__).resolve()
    for parent in data.parents:  # the recorded run of the repository's test data
        if (parent / "tests" / "data" / "paper_default_selected.mcap").is_file():
            data = parent / "tests" / "data" / "paper_default_selected.mcap"
            break
    sizes = {f"/traffic/state ({n} vehicles)": traffic_state_bytes(n) for n in (20, 200, 1000)}
    every_step = {key for key in sizes} | {"/clock", "/av_lc/control"}
    if data.is_file():
        recorded = recorded_sizes(data)
        for topic in ("/clock", "/av_lc/control", "/rsu/lane_change_request", "/rsu/plan", "/rsu/pareto_front"):
            if topic in recorded:
                sizes[topic] = recorded[topic]
    print(
        f"bytes per message (CDR, before ~{PER_DATAGRAM_OVERHEAD} B of RTPS/UDP/IP headers) and at {SIM_RATE_HZ:g} Hz:"
    )
    for topic, size in sizes.items():
        rate = (
            f"{(size + PER_DATAGRAM_OVERHEAD) * 8 * SIM_RATE_HZ / 1e3:8.1f} kbit/s"
            if topic in every_step
            else "once per lane change"
        )
        print(f"  {topic:36} {size:8d} B   {rate}")
    for n in (20, 200, 1000):
        state = sizes[f"/traffic/state ({n} vehicles)"] + PER_DATAGRAM_OVERHEAD
        total = (
            (state + 2 * PER_DATAGRAM_OVERHEAD + sizes.get("/clock", 8) + sizes.get("/av_lc/control", 40))
            * 8
            * SIM_RATE_HZ
        )
        share = 100 * total / (LINK_MBIT_S * 1e6)
        print(
            f"  every step with {n} vehicles: {total / 1e6:.3f} Mbit/s, {share:.1f} % of a {LINK_MBIT_S:g} Mbit/s link"
        )
    signing_costs(sizes)
    domain, env = graph_env(args.domain_id)
    loopback = delivery_ms(env, env, args.messages)
    p50, p90 = np.percentile(loopback, [50, 90])
    print(f"plan delivery on loopback ({len(loopback)} plans): p50 {p50:.2f} ms, p90 {p90:.2f} ms")
    try:
        with TwoHosts() as (rsu, vehicle):
            rsu_env, vehicle_env = host_env(rsu, domain, env), host_env(vehicle, domain, env)
            across = delivery_ms(rsu_env, vehicle_env, args.messages, rsu.prefix, vehicle.prefix)
    except NamespaceError as error:
        print(f"plan delivery across namespaces: not measured ({error})")
        return 0
    print(
        f"plan delivery RSU -> vehicle across two namespaces (veth, network profile, {len(across)} plans): "
        f"p50 {np.percentile(across, 50):.2f} ms, p90 {np.percentile(across, 90):.2f} ms"
    )
    return 0

"""The RSU and the vehicle on two "hosts": private network namespaces joined by a veth pair,
each with the network DDS profile (unicast discovery, sockets on its own address only)."""

from __future__ import annotations

import ipaddress
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from paretolane.graph.dds import node_env
from paretolane.graph.netns import NamespaceError, TwoHosts, graph_placement, host_env, namespaces
from test_graph import assert_none_left
from test_smoke_dds import _bound_udp_sockets

# one worker runs them all (make test's --dist loadgroup): each checks that no namespace of the
# project is left, which another worker's two hosts, alive meanwhile, would fail
pytestmark = [pytest.mark.ros, pytest.mark.slow, pytest.mark.xdist_group("network_namespaces")]
CLI = [sys.executable, "-m", "paretolane.cli"]


@pytest.fixture
def hosts():
    """(rsu, vehicle) namespaces, removed afterwards; skipped where the machine refuses them."""
    pair = TwoHosts()
    try:
        rsu, vehicle = pair.__enter__()
    except NamespaceError as error:
        pytest.skip(f"this machine refuses to create a network namespace: {error}")
    try:
        yield rsu, vehicle
    finally:
        pair.remove()
        assert not set(pair.names) & set(namespaces()), "a namespace of the test was left behind"


def test_a_traffic_state_crosses_the_link_and_sockets_stay_on_each_hosts_address(
    hosts, process_group, ros_env, tmp_path
):
    rsu, vehicle = hosts
    domain = int(ros_env["ROS_DOMAIN_ID"])  # leased for this test
    out = tmp_path / "received.json"
    listener = process_group.start(
        "listener", [*rsu.prefix, *CLI, "smoke", "listen", "--out", str(out), "--timeout", "40"], host_env(rsu, domain)
    )
    talker = process_group.start(
        "talker", [*vehicle.prefix, *CLI, "smoke", "talk", "--duration", "40"], host_env(vehicle, domain)
    )
    deadline = time.monotonic() + 45
    while listener.popen.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    assert listener.popen.returncode == 0, listener.log_path.read_text()
    assert json.loads(out.read_text())["vehicles"][1]["v"] == 21.0  # the smoke message, intact
    sockets = _bound_udp_sockets(talker.popen.pid)
    assert sockets and {address for address, _ in sockets} == {vehicle.address}, sockets
    assert not any(ipaddress.ip_address(a).is_unspecified for a, _ in sockets)  # never 0.0.0.0


def test_closed_loop_across_two_hosts_equals_the_loopback_run(hosts, ros_env, tmp_path):
    """rsu_planner in one namespace; vehicle_sim, mpc_tracker and the recorder in the other:
    the recorded trajectories and plan are byte for byte those of the loopback run."""
    from paretolane.graph.launch import run_graph

    rsu, vehicle = hosts
    domain = int(ros_env["ROS_DOMAIN_ID"])
    placement = graph_placement(rsu, vehicle, domain)
    across = run_graph(tmp_path / "across.mcap", ros_env, tmp_path / "logs_a", "min_norm", placement=placement)
    local = run_graph(tmp_path / "local.mcap", ros_env, tmp_path / "logs_b", "min_norm")
    assert recorded(across.mcap) == recorded(local.mcap)
    assert_none_left(str(domain))


PLAN_FIELDS = ("status", "t0", "t_start", "t_end", "x_start", "wait", "duration", "v_end", "distance", "j_lc", "j_tf")


def recorded(path: Path) -> tuple[list[bytes], list, bytes | None]:
    """Every TrafficState's bytes (not its signature), the plan's fields (not its request id and
    wall time) and the driver table's bytes, as recorded: what must not differ run to run."""
    from lc_ros.state_cdr import signed_part
    from paretolane.recording.runlog import read_run

    states, drivers = [], None
    with path.open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages():
            if channel.topic == "/traffic/state":
                states.append(signed_part(message.data))
            elif channel.topic == "/traffic/drivers":
                drivers = message.data[4:]  # after the CDR header: the stamp, ids, names, values, engine
    plan = read_run(path).plan
    fields = [getattr(plan, name) for name in PLAN_FIELDS] + [list(plan.x_coeffs), list(plan.y_coeffs)]
    return states, fields, drivers


def test_bench_link_prints_sizes_and_delivery_times(ros_env):
    done = subprocess.run(
        [*CLI, "bench", "link", "--messages", "5"], env=ros_env, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    sizes = {
        line.split()[0] + line.split()[1]: int(line.split()[-4])
        for line in done.stdout.splitlines()
        if "vehicles)" in line and "kbit/s" in line
    }
    assert sizes["/traffic/state(20"] < sizes["/traffic/state(200"] < sizes["/traffic/state(1000"]
    signed = [line for line in done.stdout.splitlines() if " sign " in line and "verify" in line]
    assert len(signed) == len(sizes) + 5 and all(" +8" in line or " +9" in line for line in signed), signed
    assert "1000 vehicles: one signed state per step +" in done.stdout
    assert "plan delivery on loopback (5 plans): p50" in done.stdout
    assert "across two namespaces" in done.stdout or "not measured" in done.stdout
    assert not [name for name in namespaces() if name.startswith("pl")]


def test_network_profile_is_unicast_on_the_hosts_address_and_refuses_bad_input():
    from paretolane.graph.dds import DdsConfigError, network_profile_xml

    xml = network_profile_xml("10.231.0.1", ["10.231.0.2"])
    assert "<interfaceWhiteList><address>10.231.0.1</address></interfaceWhiteList>" in xml
    assert "multicast" not in xml.lower() and "SHM" not in xml  # unicast UDP only: the link carries it all
    assert xml.count("<udpv4><address>10.231.0.2</address></udpv4>") == 1  # the peer, in the discovery list
    with pytest.raises(DdsConfigError, match=r"'rsu\.local' is not an IPv4 address"):
        network_profile_xml("rsu.local", [])
    base = {k: v for k, v in os.environ.items() if "PROFILES_FILE" not in k}
    with pytest.raises(DdsConfigError, match="needs PARETOLANE_DDS_ADDRESS"):
        node_env(5, {**base, "PARETOLANE_DDS_PROFILE": "network"})


INJECTOR = r"""
import sys, time
import rclpy
from lc_msgs.msg import LaneChangePlan
from lc_ros import qos
rclpy.init()
node = rclpy.create_node("intruder")
plans = node.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.queue_qos())
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline:
    plans.publish(LaneChangePlan(request_id=7, status=LaneChangePlan.STATUS_INFEASIBLE, reason="injected"))
    rclpy.spin_once(node, timeout_sec=0.1)
"""
LISTENER = r"""
import sys, time
import rclpy
from lc_msgs.msg import LaneChangePlan
from lc_ros import qos
rclpy.init()
node = rclpy.create_node("vehicle_side")
received = []
node.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, received.append, qos.queue_qos())
deadline = time.monotonic() + float(sys.argv[1])
while time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.1)
print("plans received", len(received), flush=True)
"""


def test_a_host_on_the_link_that_is_not_a_peer_gets_nothing_through_the_firewall(process_group, ros_env, tmp_path):
    """A third namespace on the RSU's and the vehicle's link injects plans: they arrive while
    the DDS ports are open to the link, none once the generated nftables rules are loaded in
    the two hosts, while the RSU and the vehicle still talk."""
    from dataclasses import replace

    from paretolane.graph import firewall
    from paretolane.graph.netns import SharedLink

    if subprocess.run(["sh", "-c", "command -v nft"], capture_output=True).returncode != 0:
        pytest.skip("nft not installed (scripts/setup.sh installs Debian's nftables)")
    link = SharedLink(("rsu", "veh", "other"))
    try:
        hosts = link.__enter__()
    except NamespaceError as error:
        pytest.skip(f"this machine refuses to create a network namespace: {error}")
    try:
        rsu, vehicle, intruder = hosts
        rsu, vehicle = replace(rsu, peer=vehicle.address), replace(vehicle, peer=rsu.address)  # the deployment's peers
        domain = int(ros_env["ROS_DOMAIN_ID"])

        def injected(phase: str) -> int:
            listener = process_group.start(f"listener_{phase}", [*vehicle.prefix, sys.executable, "-c", LISTENER, "12"],
                                           host_env(vehicle, domain))  # fmt: skip
            process_group.start(f"intruder_{phase}", [*intruder.prefix, sys.executable, "-c", INJECTOR, "12"],
                                host_env(intruder, domain))  # fmt: skip
            listener.popen.wait(timeout=60)
            text = listener.log_path.read_text()
            assert listener.popen.returncode == 0 and "plans received" in text, text
            return int(text.split("plans received")[1].split()[0])

        assert injected("open") > 0  # the attack: the ports are open to anyone on the link
        for host in (rsu, vehicle):
            firewall.apply(firewall.nft_ruleset(host.address, [host.peer], domain), host.prefix)
        assert injected("closed") == 0 and firewall.dropped(vehicle.prefix) > 0
        out = tmp_path / "received.json"
        listener = process_group.start("smoke_listen", [*vehicle.prefix, *CLI, "smoke", "listen", "--out", str(out),
                                                        "--timeout", "40"], host_env(vehicle, domain))  # fmt: skip
        process_group.start(
            "smoke_talk", [*rsu.prefix, *CLI, "smoke", "talk", "--duration", "40"], host_env(rsu, domain)
        )
        listener.popen.wait(timeout=60)
        assert listener.popen.returncode == 0 and json.loads(out.read_text())["vehicles"][1]["v"] == 21.0
    finally:
        process_group.stop()
        link.remove()
    assert not {link.switch, *link.names} & set(namespaces()), "a namespace of the test was left behind"

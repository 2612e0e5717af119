"""Two OS processes exchange lc_msgs/TrafficState over DDS on a private, loopback domain."""

from __future__ import annotations

import ipaddress
import json
import os
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from paretolane.graph import smoke

pytestmark = pytest.mark.ros
CLI = [sys.executable, "-m", "paretolane.cli", "smoke"]


def test_traffic_state_crosses_processes_field_by_field(process_group, tmp_path: Path):
    out = tmp_path / "received.json"
    talker = process_group.start("talker", [*CLI, "talk", "--duration", "40"])
    listener = process_group.start("listener", [*CLI, "listen", "--out", str(out), "--timeout", "30"])
    assert listener.popen.wait(timeout=40) == 0, listener.log_tail()
    assert talker.popen.poll() is None, "talker exited early: " + talker.log_tail()

    received = json.loads(out.read_text())
    expected = smoke.smoke_traffic_state_dict()
    assert received["header"]["stamp"] == {"sec": 300, "nanosec": 500_000_000}
    assert received["header"]["frame_id"] == "road"
    assert len(received["vehicles"]) == smoke.SMOKE_VEHICLE_COUNT
    for got, want in zip(received["vehicles"], expected["vehicles"], strict=True):
        for key, value in want.items():
            assert got[key] == value, key
    assert smoke.compare(received, expected) == []


def test_compare_reports_each_differing_field():
    expected = smoke.smoke_traffic_state_dict()
    received = json.loads(json.dumps(expected))
    received["vehicles"][1]["v"] = 0.0
    assert smoke.compare(received, expected) == ["vehicles[1].v: got 0.0, expected 21.0"]


def test_dds_sockets_bind_only_loopback(process_group):
    talkers = [process_group.start(f"talker{i}", [*CLI, "talk", "--duration", "20"]) for i in range(2)]
    deadline = time.monotonic() + 10
    sockets: set[tuple[str, int]] = set()
    while time.monotonic() < deadline:
        sockets = set().union(*(_bound_udp_sockets(t.popen.pid) for t in talkers))
        if len(sockets) >= 6:  # both participants have opened their discovery and data sockets
            break
        time.sleep(0.2)
    assert len(sockets) >= 6, f"DDS processes opened too few UDP sockets: {sockets}"
    assert all(ipaddress.ip_address(address).is_loopback for address, _ in sockets), sockets


def test_node_env_refuses_to_run_without_profile():
    from paretolane.graph.dds import DdsConfigError, node_env

    base = {k: v for k, v in os.environ.items() if "PROFILES_FILE" not in k}
    base.pop("PARETOLANE_DDS_PROFILE", None)
    with pytest.raises(DdsConfigError, match="no Fast DDS profile"):
        node_env(5, base)
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in node_env(5, {**base, "PARETOLANE_DDS_PROFILE": "off"})
    with pytest.raises(DdsConfigError, match="out of range"):
        node_env(400)


def _bound_udp_sockets(pid: int) -> set[tuple[str, int]]:
    """(local address, port) of the UDP sockets (v4 and v6) that process `pid` holds open."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    addresses = set()
    for table, family in (("udp", socket.AF_INET), ("udp6", socket.AF_INET6)):
        lines = Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]
        for line in lines:
            fields = line.split()
            if fields[9] in inodes:
                address_hex, port_hex = fields[1].split(":")
                raw = bytes.fromhex(address_hex)
                # /proc prints the address as host-order 32-bit words
                words = struct.unpack(f"<{len(raw) // 4}I", raw)
                address = socket.inet_ntop(family, struct.pack(f">{len(words)}I", *words))
                addresses.add((address, int(port_hex, 16)))
    return addresses


@pytest.mark.slow
def test_topic_list_info_echo_against_a_running_talker(process_group, ros_env):
    process_group.start("talker", [*CLI, "talk", "--duration", "30"])
    topic = [sys.executable, "-m", "paretolane.cli", "topic"]

    def run(*args):
        return subprocess.run([*topic, *args], env=ros_env, capture_output=True, text=True, timeout=60)

    listed = run("list", "-t")
    assert "/traffic/state [lc_msgs/msg/TrafficState]" in listed.stdout, listed.stderr
    info = run("info", "/traffic/state")
    assert "Type: lc_msgs/msg/TrafficState" in info.stdout and "Publisher count: 1" in info.stdout
    echo = run("echo", "/traffic/state", "--once", "--field", "vehicles.2.v", "--timeout", "20")
    assert echo.returncode == 0 and echo.stdout.startswith("22.0")
    missing = run("info", "/nothing/here", "--wait", "0.5")
    assert missing.returncode == 1 and "topic /nothing/here not found" in missing.stderr


def test_smoke_run_starts_both_processes_and_checks_the_content(tmp_path: Path):
    """`paretolane smoke run`: its own talker and listener processes on a private domain."""
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "smoke", "run"],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert "TrafficState with 3 vehicles received intact across processes" in result.stdout

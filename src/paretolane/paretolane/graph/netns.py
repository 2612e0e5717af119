"""Two "hosts" on this machine: private network namespaces joined by a veth pair.

`TwoHosts` creates namespaces `<prefix>-rsu` and `<prefix>-veh`, each with its own network
stack (loopback and one end of a veth pair), addresses from 10.231.0.0/16 (a private range;
a /30 per pair, chosen from the process id so that parallel runs do not meet), and removes
them on exit, also on an exception or Ctrl-C. Nothing is routed to the machine's real
interfaces: a process inside sees only the veth and its own loopback. Needs root (or
CAP_SYS_ADMIN); `NamespaceError` says why when the machine refuses.

A process runs on a host with `host.prefix + argv` (`ip netns exec NAME`, which execs: the
PID is the process's own, so it is stopped by PID and process group like any other).
"""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass

ADDRESS_RANGE = "10.231.0.0/16"


class NamespaceError(RuntimeError):
    """The machine refused to create a network namespace (the message says what it said)."""


@dataclass(frozen=True)
class Host:
    name: str  # network namespace
    address: str  # its end of the veth pair
    peer: str  # the other host's address

    @property
    def prefix(self) -> list[str]:
        return ["ip", "netns", "exec", self.name]


def _ip(*args: str) -> None:
    done = subprocess.run(["ip", *args], capture_output=True, text=True, timeout=30)
    if done.returncode != 0:
        raise NamespaceError(f"ip {' '.join(args)}: {done.stderr.strip() or done.returncode}")


def _move_in(host: Host, link: str, prefix_length: int) -> None:
    """Put veth end `link` into `host`'s namespace with its address, and bring it and lo up."""
    _ip("link", "set", link, "netns", host.name)
    _ip("-n", host.name, "addr", "add", f"{host.address}/{prefix_length}", "dev", link)
    _ip("-n", host.name, "link", "set", link, "up")
    _ip("-n", host.name, "link", "set", "lo", "up")


class _Namespaces:
    """Network namespaces a `with` block made: deleted on exit (their veth ends go with them)."""

    created: list[str]

    def __exit__(self, *exc) -> bool:
        self.remove()
        return False

    def remove(self) -> None:
        """Delete the namespaces this object created."""
        while self.created:
            name = self.created.pop()
            subprocess.run(["ip", "netns", "del", name], capture_output=True, timeout=30)


class TwoHosts(_Namespaces):
    """`with TwoHosts() as (rsu, vehicle):` two namespaces joined by a veth pair."""

    def __init__(self, tag: int | None = None):
        tag = os.getpid() if tag is None else tag
        self.block = tag % 16384  # one /30 of 10.231.0.0/16 per run
        third, fourth = self.block // 64, (self.block % 64) * 4  # the /30's network address
        first, second = f"10.231.{third}.{fourth + 1}", f"10.231.{third}.{fourth + 2}"
        self.names = (f"pl{tag}-rsu", f"pl{tag}-veh")
        self.links = (f"pl{tag % 100000}r", f"pl{tag % 100000}v")  # interface names: 15 characters at most
        self.rsu = Host(self.names[0], first, second)
        self.vehicle = Host(self.names[1], second, first)
        self.created: list[str] = []

    def __enter__(self) -> tuple[Host, Host]:
        try:
            for name in self.names:
                _ip("netns", "add", name)
                self.created.append(name)
            _ip("link", "add", self.links[0], "type", "veth", "peer", "name", self.links[1])
            for host, link in zip((self.rsu, self.vehicle), self.links, strict=True):
                _move_in(host, link, 30)
        except BaseException:
            self.remove()
            raise
        return self.rsu, self.vehicle


class SharedLink(_Namespaces):
    """`with SharedLink(("rsu", "veh", "other")) as hosts:` one namespace per role on one link
    (a bridge in a switch namespace of its own, as hosts on one Ethernet segment or radio
    channel), addresses from 10.232.0.0/16 (a /29 per run, from the process id); each host's
    `peer` lists every other host. Removed on exit, also on an exception or Ctrl-C."""

    def __init__(self, roles: tuple[str, ...], tag: int | None = None):
        if not 2 <= len(roles) <= 6:
            raise ValueError(f"a shared link holds 2-6 hosts (a /29), not {len(roles)}")
        tag = os.getpid() if tag is None else tag
        block = (tag % 8192) * 8  # the /29's network address within 10.232.0.0/16
        addresses = [f"10.232.{(block + k + 1) // 256}.{(block + k + 1) % 256}" for k in range(len(roles))]
        self.switch = f"pl{tag}-sw"
        self.names = tuple(f"pl{tag}-{role}" for role in roles)
        self.links = [(f"pl{tag % 100000}h{k}", f"pl{tag % 100000}s{k}") for k in range(len(roles))]
        self.hosts = tuple(
            Host(name, address, ",".join(a for a in addresses if a != address))
            for name, address in zip(self.names, addresses, strict=True)
        )
        self.created: list[str] = []

    def __enter__(self) -> tuple[Host, ...]:
        try:
            for name in (self.switch, *self.names):
                _ip("netns", "add", name)
                self.created.append(name)
            _ip("-n", self.switch, "link", "add", "br0", "type", "bridge")
            _ip("-n", self.switch, "link", "set", "br0", "up")
            for host, (inside, outside) in zip(self.hosts, self.links, strict=True):
                _ip("link", "add", inside, "type", "veth", "peer", "name", outside)
                _ip("link", "set", outside, "netns", self.switch)
                _ip("-n", self.switch, "link", "set", outside, "master", "br0")
                _ip("-n", self.switch, "link", "set", outside, "up")
                _move_in(host, inside, 29)
        except BaseException:
            self.remove()
            raise
        return self.hosts


def namespaces() -> list[str]:
    """Names of the machine's named network namespaces (for tests: none of ours left)."""
    done = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True, timeout=30)
    return [line.split()[0] for line in done.stdout.splitlines() if line.strip()]


def host_env(host: Host, domain: int, base: dict | None = None) -> dict[str, str]:
    """A node environment on `host`: the network DDS profile for its address and its peer."""
    from paretolane.graph.dds import node_env

    env = {**(os.environ if base is None else base), "PARETOLANE_DDS_PROFILE": "network"}
    env.update(PARETOLANE_DDS_ADDRESS=host.address, PARETOLANE_DDS_PEERS=host.peer)
    return node_env(domain, env)


def graph_placement(rsu: Host, vehicle: Host, domain: int, base: dict | None = None) -> dict:
    """`paretolane.graph.launch.run_graph`'s placement: the planner on the RSU host; the simulator,
    the tracker and the recorder on the vehicle host."""
    on_vehicle = (vehicle.prefix, host_env(vehicle, domain, base))
    return {
        "rsu_planner": (rsu.prefix, host_env(rsu, domain, base)),
        **{name: on_vehicle for name in ("recorder", "mpc_tracker", "vehicle_sim")},
    }

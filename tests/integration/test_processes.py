"""ProcessGroup stops exactly what it started, helpers left in a group included."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from paretolane.graph.processes import ProcessGroup, group_alive


def test_stop_waits_for_a_helper_that_outlives_its_leader_briefly(tmp_path: Path) -> None:
    group = ProcessGroup(dict(os.environ), tmp_path)
    # the leader exits at once; its child stays in the group for a moment, like a worker
    # noticing that its parent has gone
    # the helper lives until the group's SIGINT, then takes 0.3 s to go (no race with a timer)
    helper = (
        "import signal, sys, time; signal.signal(signal.SIGINT, lambda *_: (time.sleep(0.3), sys.exit(0))); "
        "signal.pause()"
    )
    leader = group.start("leader", ["sh", "-c", f'{sys.executable} -c "{helper}" & exit 0'])
    leader.popen.wait()
    assert group_alive(leader.popen.pid)
    group.stop()
    assert not group_alive(leader.popen.pid)


def test_stop_kills_a_helper_that_would_outlive_its_leader(tmp_path: Path) -> None:
    group = ProcessGroup(dict(os.environ), tmp_path)
    leader = group.start("leader", ["sh", "-c", "sleep 600 & exit 0"])
    leader.popen.wait()
    group.stop()
    assert not group_alive(leader.popen.pid)


def test_private_domains_are_leased_one_run_each(tmp_path):
    """Two leases never hold one domain, in this process or across processes (an flock per
    domain); a lease released, or its process gone, frees its domain."""
    import fcntl
    import tempfile

    from paretolane.graph.dds import DomainLease

    def free(domain: int) -> bool:
        with (Path(tempfile.gettempdir()) / "paretolane-dds" / f"domain-{domain}.lock").open("a") as handle:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return False
            return True

    first, second = DomainLease(salt=3), DomainLease(salt=3)  # the same first choice
    assert first.domain != second.domain and not free(first.domain)
    holder = subprocess.Popen(
        [sys.executable, "-c", "import time; from paretolane.graph.dds import DomainLease; "
         "lease = DomainLease(salt=3); print(lease.domain, flush=True); time.sleep(30)"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        held = int(holder.stdout.readline())
        assert held not in (first.domain, second.domain) and not free(held)
    finally:
        holder.kill()
        holder.wait()
    assert free(held)  # its process is gone: so is its claim
    first.release()
    assert free(first.domain)
    second.release()


@pytest.mark.parametrize("shared", [1, 42, 101])
def test_a_lease_never_takes_the_environments_own_domain(monkeypatch, shared):
    """Every process of a shell that sourced env.sh carries its ROS_DOMAIN_ID (42 unless set):
    a private run on it would meet them (and a test would count them as left behind). Leases
    whose first choice is that very domain walk past it (at the range's ends too)."""
    import os

    from paretolane.graph.dds import HIGHEST_PRIVATE_DOMAIN_ID, LOWEST_PRIVATE_DOMAIN_ID, DomainLease, private_domain_id

    monkeypatch.setenv("ROS_DOMAIN_ID", str(shared))
    span = HIGHEST_PRIVATE_DOMAIN_ID - LOWEST_PRIVATE_DOMAIN_ID + 1
    salt = (shared - LOWEST_PRIVATE_DOMAIN_ID - os.getpid() * 7) % span
    assert private_domain_id(salt) == shared
    leases = [DomainLease(salt=salt) for _ in range(3)]
    try:
        domains = [lease.domain for lease in leases]
        assert shared not in domains and len(set(domains)) == 3
    finally:
        for lease in leases:
            lease.release()

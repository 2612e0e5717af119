"""Shared fixtures: a private DDS domain and a process group that always cleans up."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

REPO_ROOT = Path(__file__).resolve().parent.parent

# `make mutation` derandomises hypothesis so a mutant's verdict does not depend on the draw
settings.register_profile("mutation", derandomize=True, database=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


@pytest.fixture
def ros_env(tmp_path: Path):
    """Environment for node processes: loopback profile, a private domain leased for this test
    (no other test, suite or run on this machine has it meanwhile)."""
    from paretolane.graph.dds import DomainLease, node_env

    lease = DomainLease(int.from_bytes(os.urandom(2), "little"))
    yield node_env(lease.domain)
    lease.release()


@pytest.fixture
def process_group(ros_env: dict[str, str], tmp_path: Path):
    """A ProcessGroup stopped at teardown; asserts no started process is left running."""
    from paretolane.graph.processes import ProcessGroup, group_alive

    group = ProcessGroup(ros_env, tmp_path / "logs")
    try:
        yield group
    finally:
        group.stop()
        for process in group.processes:
            assert process.popen.poll() is not None, f"{process.name} still running"
            assert not group_alive(process.popen.pid), f"{process.name}'s group left processes"

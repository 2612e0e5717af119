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


FAIL_ON_SKIP = "PARETOLANE_FAIL_ON_SKIP"  # .ci/run sets it: on CI's machine every test must run
_SKIPPED: list[str] = []


def pytest_runtest_logreport(report):
    if report.skipped and os.environ.get(FAIL_ON_SKIP):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        _SKIPPED.append(f"{report.nodeid}: {reason}")


def pytest_sessionfinish(session, exitstatus):
    """With PARETOLANE_FAIL_ON_SKIP a skipped test fails the run, named with its reason (a test
    that skips itself where namespaces or nft are missing must not pass CI unseen)."""
    if _SKIPPED and exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        if reporter is not None:
            reporter.ensure_newline()
            reporter.write_line(f"{FAIL_ON_SKIP}: {len(_SKIPPED)} tests skipped, which must run here:", red=True)
            for line in _SKIPPED:
                reporter.write_line(f"  {line}", red=True)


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

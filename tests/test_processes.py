"""ProcessGroup stops exactly what it started, helpers left in a group included."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from paretolane.processes import ProcessGroup, group_alive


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

"""Start node processes and stop exactly those, by process group, on every exit path."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

# How long a process gets to exit after SIGINT, then after SIGTERM, before SIGKILL (s).
STOP_GRACE_SIGINT = 5.0
STOP_GRACE_SIGTERM = 2.0
# How long a group's remaining members get to exit after its leader has been reaped (s).
STOP_GRACE_GROUP = 2.0
# How often stop() looks again whether processes have exited (s).
STOP_POLL_INTERVAL = 0.05


@dataclass
class NodeProcess:
    """One started process: its name (for messages), Popen handle and log file."""

    name: str
    popen: subprocess.Popen
    log_path: Path

    def log_tail(self, lines: int = 20) -> str:
        try:
            return "\n".join(self.log_path.read_text(errors="replace").splitlines()[-lines:])
        except OSError:
            return ""


@dataclass
class ProcessGroup:
    """Processes started in their own sessions; `stop()` signals each process group.

    Use as a context manager so the processes are stopped on success, failure and
    Ctrl-C alike. Nothing is ever killed by name.
    """

    env: Mapping[str, str]
    log_dir: Path
    processes: list[NodeProcess] = field(default_factory=list)

    def start(self, name: str, argv: Sequence[str], env: Mapping[str, str] | None = None) -> NodeProcess:
        """Start `argv` in its own process group, with the group's environment (or `env`)."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        log_path = self.log_dir / f"{name}.log"
        with log_path.open("wb") as log:
            popen = subprocess.Popen(
                list(argv),
                env=dict(self.env if env is None else env),
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=subprocess.STDOUT,
                start_new_session=True,  # own process group: stop() reaches its children too
            )
        # beside the log, so a user (or a test) can tell exactly which processes this run owns
        (self.log_dir / f"{name}.pid").write_text(f"{popen.pid}\n")
        process = NodeProcess(name, popen, log_path)
        self.processes.append(process)
        return process

    def failed(self) -> list[NodeProcess]:
        """Processes that have exited with a non-zero status."""
        return [p for p in self.processes if p.popen.poll() not in (None, 0)]

    def stop(self) -> None:
        """SIGINT each process group, then SIGTERM, then SIGKILL; reap every process."""
        for sig, grace in (
            (signal.SIGINT, STOP_GRACE_SIGINT),
            (signal.SIGTERM, STOP_GRACE_SIGTERM),
        ):
            alive = [p for p in self.processes if p.popen.poll() is None]
            if not alive:
                break
            for process in alive:
                _signal_group(process.popen.pid, sig)
            deadline = time.monotonic() + grace
            while time.monotonic() < deadline and any(p.popen.poll() is None for p in alive):
                time.sleep(STOP_POLL_INTERVAL)
        for process in self.processes:
            if process.popen.poll() is None:
                _signal_group(process.popen.pid, signal.SIGKILL)
            process.popen.wait()
        for process in self.processes:
            # a node's helpers (the planner's evaluation worker, multiprocessing's resource
            # tracker) exit when their parent has gone, a moment after it: wait for that, then
            # kill what is left of the group and wait until it is gone
            pgid = process.popen.pid
            if not _wait_group_gone(pgid, STOP_GRACE_GROUP):
                _signal_group(pgid, signal.SIGKILL)
                _wait_group_gone(pgid, STOP_GRACE_SIGTERM)

    def __enter__(self) -> ProcessGroup:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.stop()


def _signal_group(pgid: int, sig: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pgid, sig)


def group_alive(pgid: int) -> bool:
    """Whether any process of group `pgid` is still running (zombies, already dead, do not count)."""
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                # fields after the command's closing parenthesis: state, ppid, pgrp, ...
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:  # exited while we looked
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                return True
    return False


def _wait_group_gone(pgid: int, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while group_alive(pgid):
        if time.monotonic() >= deadline:
            return False
        time.sleep(STOP_POLL_INTERVAL)
    return True

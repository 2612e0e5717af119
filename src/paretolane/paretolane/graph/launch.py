"""Start the node graph as separate OS processes, supervise it, and stop exactly those processes."""

from __future__ import annotations

import json
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from lc_ros import qos
from paretolane.graph.processes import NodeProcess, ProcessGroup
from paretolane.recording.recorder import NODE_NAME as RECORDER_NODE

STARTUP_TIMEOUT = 120.0  # s for the recorder to open its file and see the planner and tracker: a fresh
# checkout's first planner compiles its kernels and plans once before it publishes (tens of s on a busy machine)
POLL = 0.05  # s between supervision checks
TIMING_FILE = "vehicle_sim_timing.json"  # in the run's log folder


class GraphError(RuntimeError):
    """A node process failed; the message names it and quotes its log."""


@dataclass
class GraphRun:
    mcap: Path
    wall_time: float
    logs: Path
    timing: dict  # the simulator's timing file: real-time factor and wall time per phase (vehicle_sim.wall_clock)


def _executable(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        raise GraphError(f"entry script {name!r} not found: run inside the environment (source scripts/env.sh)")
    return path


def _wait_for_log(group: ProcessGroup, process: NodeProcess, text: str, missing: str, finish_first=False) -> None:
    """Wait until `text` is in the process's log; GraphError if any started process exits first.

    With `finish_first`, another process's exit is reported once `text` is there (or the wait
    timed out): the recorder opens its file before a failed start is reported, so that the
    failed run still leaves a readable recording."""
    deadline = time.monotonic() + STARTUP_TIMEOUT
    exited: list[NodeProcess] = []
    while text not in process.log_path.read_text(errors="replace"):
        exited = [p for p in group.processes if p.popen.poll() is not None]
        if exited and (not finish_first or process in exited):
            break
        if time.monotonic() > deadline:
            raise GraphError(f"{missing} within {STARTUP_TIMEOUT:g} s:\n{process.log_tail()}")
        time.sleep(POLL)
    exited = exited or [p for p in group.processes if p.popen.poll() is not None]
    if exited:
        raise GraphError(f"node {exited[0].name} exited during start-up:\n{exited[0].log_tail()}")


def node_list(values: list[str]) -> str:
    """A string-array ROS parameter value on the command line: ['a=1', 'b=2']."""
    return "[" + ", ".join(f"'{v}'" for v in values) + "]"


UNSIGNED_HELP = (
    "run without V2X signatures (default: keys of its own in the run folder's keys/, as `paretolane keys init` "
    "makes them: the RSU signs plans and fronts, the simulator states and requests, the tracker commands; each "
    "node takes only messages whose signature holds, from the signer permitted to send them)"
)


def run_keys(folder: Path, unsigned: bool) -> Path | None:
    """A run's own V2X deployment (`folder`/keys: a root, the RSU's and the vehicles' keys), or None."""
    if unsigned:
        return None
    from lc_ros.v2x_auth import make_keys

    make_keys(folder / "keys")
    return folder / "keys"


def _stopped(process) -> str:
    status = process.popen.returncode
    how = f"exited with status {status}" if status else "stopped unexpectedly"
    return f"node {process.name} {how}:\n{process.log_tail()}"


def supervise(group: ProcessGroup, sim: NodeProcess, recorder: NodeProcess, timeout: float) -> None:
    """Until the simulator `sim` has ended the run; GraphError when the recorder stops first, the run
    takes longer than `timeout` s, the simulator fails, or another node is gone at its end."""
    deadline = time.monotonic() + timeout
    while sim.popen.poll() is None:
        if recorder.popen.poll() is not None:
            raise GraphError(_stopped(recorder))
        if time.monotonic() > deadline:
            raise GraphError(f"simulation did not finish within {timeout:g} s")
        time.sleep(POLL)
    if sim.popen.returncode != 0:
        raise GraphError(f"node {sim.name} exited with status {sim.popen.returncode}:\n{sim.log_tail()}")
    gone = next((p for p in group.processes if p is not sim and p.popen.poll() is not None), None)
    if gone is not None:
        raise GraphError(_stopped(gone) + "\n(the simulator finished the run without it: its recording is kept)")


def run_graph(
    out_mcap: Path,
    env: dict[str, str],
    log_dir: Path,
    selection_rule: str,
    sim_parameters: list[str] = (),
    planner_parameters: list[str] = (),
    timeout: float = 600.0,
    placement: dict | None = None,
    keys: Path | None = None,
) -> GraphRun:
    """Recorder, planner, tracker and simulator as separate processes; returns when the simulator ends.
    With `keys` (`paretolane keys init`) every message a node acts on is signed and checked
    (lc_ros.signed_messages: who may send what).

    `placement` puts nodes on other hosts: node name -> (argv prefix, environment), e.g.
    `ip netns exec NS` and that namespace's DDS profile (paretolane.graph.netns); the others run
    here with `env`."""
    started = time.monotonic()
    placement = placement or {}
    with ProcessGroup(env, log_dir) as group:

        def start(name: str, argv: list[str]):
            prefix, node_env = placement.get(name, ([], None))
            return group.start(name, [*prefix, *argv], node_env)

        recorder = start(
            "recorder",
            [
                sys.executable,
                "-m",
                "paretolane.cli",
                "record",
                "--out",
                str(out_mcap),
                "--ready-when",
                qos.TOPIC_PLAN,
                qos.TOPIC_FRONT,
                qos.TOPIC_CONTROL,
            ],
        )
        # the planner and tracker start beside the recorder (they publish only once the simulator
        # asks); the simulator starts once the recorder has opened its file and seen their publishers
        signed = [] if keys is None else ["-p", f"keys_folder:={Path(keys).resolve()}"]
        ros_args = ["--ros-args", "-p", "use_sim_time:=true", *signed]
        planner = [_executable("rsu_planner_node"), *ros_args, "-p", f"selection_rule:={selection_rule}"]
        start("rsu_planner", planner + [x for p in planner_parameters for x in ("-p", p)])
        start("mpc_tracker", [_executable("mpc_tracker_node"), *ros_args])
        _wait_for_log(group, recorder, "recording", "recorder did not open its file", finish_first=True)
        _wait_for_log(group, recorder, "ready:", "recorder did not discover the planner and tracker")
        sim = start(
            "vehicle_sim",
            [
                _executable("vehicle_sim_node"),
                "--ros-args",
                "-p",
                "expected_subscribers:=3",
                "-p",
                f"expected_readers:={RECORDER_NODE},rsu_planner,mpc_tracker",  # not any third reader
                "-p",
                f"timing_file:={(log_dir / TIMING_FILE).resolve()}",
                *signed,
                *[x for p in sim_parameters for x in ("-p", p)],
            ],
        )
        # the recorder gone ends the run; the planner or the tracker gone, the simulator goes on
        # without it (its watchdog: the car stays safe on its own) and the run fails at its end
        supervise(group, sim, recorder, timeout)
    # the group is stopped: the recorder has closed the MCAP on SIGINT
    if recorder.popen.returncode != 0:
        raise GraphError(f"recorder exited with status {recorder.popen.returncode}:\n{recorder.log_tail()}")
    return GraphRun(out_mcap, time.monotonic() - started, log_dir, json.loads((log_dir / TIMING_FILE).read_text()))

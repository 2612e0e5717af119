"""Issue 35 as an attacker and a crash would try it: a flood of requests over DDS, a recorder
killed or out of disk, a stop during a solver's long solve. Real processes, real DDS on a
private loopback domain, the real OSQP; each case fails on the code before the fix."""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import time

import pytest
from test_graph import PROBE_HEAD, assert_none_left, domain_args, wait_for_text

STATES = r"""
import random, sys
rng = random.Random(35)  # positions that do not compress: every state costs its ~3 KB in the file
pub = node.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
spin(30, lambda: pub.get_subscription_count() >= 1)
spin(0.5)
for k in range(int(sys.argv[1])):
    msg = TrafficState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(300_000_000_000 + k * 100_000_000, 10**9)
    msg.vehicles = [VehicleState(id=j, lane=0, role=1, x=rng.uniform(0, 1e4), v=rng.uniform(0, 30), length=5.0,
                                 width=2.0) for j in range(40)]
    pub.publish(msg)
    time.sleep(0.001)  # the recorder keeps up: none is replaced unread in the writer
spin(1.0)
print("sent", int(sys.argv[1]), flush=True)
"""


def publish_states(env: dict, count: int) -> None:
    probe = subprocess.run([sys.executable, "-c", PROBE_HEAD + STATES, str(count)], env=env, capture_output=True,
                           text=True, timeout=120)  # fmt: skip
    assert f"sent {count}" in probe.stdout, probe.stdout + probe.stderr


def non_seeking_count(path) -> int:
    """Messages the third-party mcap reader reads from the start of a file (no summary needed)."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader

    count = 0
    with path.open("rb") as stream:
        try:
            for _ in NonSeekingReader(stream).iter_messages(log_time_order=False):
                count += 1
        except McapError:
            pass  # the cut-off end
    return count


def test_a_recording_flushed_as_it_goes_still_closes_whole(tmp_path):
    """Chunks closed early (the recorder's flush interval) and a clean close: the summary is there."""
    from mcap.reader import make_reader
    from paretolane.recording.recorder import McapRecorder

    from lc_ros import qos

    recorder = McapRecorder(tmp_path / "flushed.mcap")
    for k in range(50):
        recorder.write(qos.TOPIC_STATE, b"\x00\x01\x00\x00" + k.to_bytes(4, "little") + bytes(3000))
        if k % 10 == 0:
            recorder.flushed_at = -math.inf  # due now
            recorder.flush_if_due()
    recorder.close()
    with (tmp_path / "flushed.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary.statistics.message_count == 50 and summary.statistics.chunk_count >= 5


@pytest.mark.slow
@pytest.mark.parametrize("states", [20, 300])  # within the first chunk, and over many chunks
def test_a_recorder_killed_mid_run_leaves_every_message_written_before_the_kill(process_group, tmp_path, states):
    from mcap.reader import make_reader

    out = tmp_path / "killed.mcap"
    recorder = process_group.start("recorder", [sys.executable, "-m", "paretolane.cli", "record", "--out", str(out)])
    wait_for_text(recorder, "recording")
    publish_states(process_group.env, states)
    time.sleep(1.5)  # > the recorder's FLUSH_INTERVAL: everything received is in the file by now
    os.killpg(recorder.popen.pid, signal.SIGKILL)
    recorder.popen.wait(timeout=30)
    assert non_seeking_count(out) == states  # the mcap library's own reader, from the start
    replay = subprocess.run([sys.executable, "-m", "paretolane.cli", "replay", str(out), "--rate", "1000"],
                            env=process_group.env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert replay.returncode == 0 and f"replayed {states} messages" in replay.stdout, replay.stdout + replay.stderr
    closed = tmp_path / "recovered.mcap"
    recover = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "record", "--recover", str(out), "--out", str(closed)],
        env=process_group.env, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert recover.returncode == 0 and f"recovered {states} messages" in recover.stdout, recover.stderr
    with closed.open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary.statistics.message_count == states


@pytest.mark.skipif(shutil.which("unshare") is None or os.geteuid() != 0, reason="needs root and unshare(1)")
@pytest.mark.parametrize("size_kib", [24, 60, 200])
def test_a_full_disk_stops_the_recorder_in_one_line_and_what_was_written_is_recoverable(
    process_group, tmp_path, size_kib
):
    """A tmpfs of `size_kib` KiB in a mount namespace of the recorder's own (gone with it):
    the recorder says in one line that it cannot write, exits 1, and the part written reads back."""
    from mcap.reader import make_reader

    disk, closed = tmp_path / "disk", tmp_path / "recovered.mcap"
    disk.mkdir()
    script = (
        f"mount -t tmpfs -o size={size_kib}k paretolane-test {disk} || exit 97; "
        f"{sys.executable} -m paretolane.cli record --out {disk}/run.mcap 2>{tmp_path}/record.err; "
        f"echo status=$?; {sys.executable} -m paretolane.cli record --recover {disk}/run.mcap --out {closed}"
    )
    recorder = process_group.start("recorder", ["unshare", "--mount", "--propagation", "private", "sh", "-c", script])
    wait_for_text(recorder, "recording")
    publish_states(process_group.env, 1000)  # ~2.9 MB of states: far more than the disk
    assert recorder.popen.wait(timeout=60) == 0, recorder.log_tail()
    log, err = recorder.log_path.read_text(), (tmp_path / "record.err").read_text()
    assert "status=1" in log, log
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert f"cannot write {disk}/run.mcap: No space left on device; recording stopped after" in err, err
    assert "recovered" in log, log
    with closed.open("rb") as stream:
        recovered = make_reader(stream).get_summary().statistics.message_count
    assert 0 < recovered < 1000


LONG_SOLVE = r"""
import faulthandler, signal, sys, time
import numpy as np
import rclpy
if sys.argv[3] == "ignored":  # as a background job's child inherits it (`make test &`, nohup)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
START_DISPOSITION = signal.getsignal(signal.SIGINT)  # inherited through exec, as is the mask
# a mask blocking SIGINT, inherited from the thread that started us, would hide what is tested
INHERITED_BLOCKED = signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})
sys.path.insert(0, sys.argv[1])
from references import lane_change_reference
from mpc_tracker.mpc import LtvMpc
from mpc_tracker.settings import load_mpc_settings

rclpy.init()  # the node's signal handlers (SIGINT, SIGTERM), as in mpc_tracker_node
settings = load_mpc_settings(overrides=[f"osqp.time_limit={sys.argv[2]}"])
mpc, ref = LtvMpc(settings), lane_change_reference()
DT = settings["sample_time"]
state = np.array([0.0, 0.3, 0.0, 20.0])
mpc.control(state, ref.window(DT, settings["prediction_horizon"] + 1, DT))  # sets the problem up
mpc.problem.update_settings(check_termination=0, max_iter=10**9)  # every solve runs to its time limit
faulthandler.register(signal.SIGUSR1, all_threads=True)  # the test's look inside, should it hang
print("solving", flush=True)
print("SIGINT at start:", START_DISPOSITION, "inherited blocked:", sorted(INHERITED_BLOCKED), flush=True)
k, result = 1, None
try:  # as lc_ros.ros_shell.spin_until_stopped: a Ctrl-C is a KeyboardInterrupt (rclpy chains Python's handler)
    while rclpy.ok():
        k, result = k + 1, None
        result = mpc.control(state, ref.window(k * DT, settings["prediction_horizon"] + 1, DT))
except KeyboardInterrupt:
    pass
print("stopped after", k, "solves:", result.status if result else "in the solve it interrupted", flush=True)
"""


@pytest.mark.parametrize(
    ("stop", "sigint"), [(signal.SIGINT, "default"), (signal.SIGINT, "ignored"), (signal.SIGTERM, "default")]
)
@pytest.mark.parametrize("time_limit", [0.3, 1.0, 30.0])
def test_a_stop_during_a_long_solve_ends_the_process_within_two_seconds(tmp_path, stop, sigint, time_limit):
    """OSQP takes a Ctrl-C that comes during its solve (it returns 'interrupted'); the tracker
    hands it on to the process and stops in that call, also where SIGINT came ignored (a background
    job's child: rclpy's handler alone took it, from its own thread, and now and then only after
    the next 30 s solve had begun). SIGTERM waits for the solve: osqp.time_limit bounds it (a
    30 s limit is only stopped in time by SIGINT)."""
    from conftest import REPO_ROOT

    argv = [sys.executable, "-c", LONG_SOLVE, str(REPO_ROOT / "tests"), str(time_limit), sigint]
    process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                               start_new_session=True)  # fmt: skip
    try:
        assert process.stdout.readline().strip() == "solving"
        time.sleep(0.5)  # inside a solve
        sent = time.monotonic()
        os.killpg(process.pid, stop)
        if stop == signal.SIGTERM and time_limit > 2.0:
            with pytest.raises(subprocess.TimeoutExpired):  # what the time limit is for
                process.wait(timeout=2.0)
            return
        try:
            process.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            os.kill(process.pid, signal.SIGUSR1)  # its threads' stacks, for the failure message
            time.sleep(1.0)
            os.killpg(process.pid, signal.SIGKILL)
            pytest.fail(f"not stopped 10 s after {stop.name}:\n{process.communicate()[0]}")
        took = time.monotonic() - sent
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    out = process.stdout.read()
    assert "stopped after" in out and "Traceback" not in out, out
    assert took < 2.0, f"{took:.2f} s: {out}"
    if stop == signal.SIGINT:
        assert "in the solve it interrupted" in out, out


@pytest.mark.slow
def test_a_flood_of_twenty_thousand_requests_over_dds_is_answered_and_a_real_one_planned(ros_env):
    """`paretolane bench rsu`'s flood case against a real planner node: every flooded request
    reaches the planner (its own count), and the real request after them is planned OK."""
    bench = [sys.executable, "-m", "paretolane.cli", "bench", "rsu", "--bursts", "1", "--repeats", "1"]
    result = subprocess.run([*bench, "--flood", "20000", *domain_args(ros_env)], env=ros_env, capture_output=True,
                            text=True, timeout=300)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "the real request after it: OK after" in result.stdout, result.stdout
    assert "planner's own count of what it refused: request: rejected by the queue: 20000" in result.stdout, (
        result.stdout
    )
    assert_none_left(ros_env["ROS_DOMAIN_ID"])

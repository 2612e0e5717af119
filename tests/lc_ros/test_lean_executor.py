"""LeanExecutor serves subscriptions (in order), parameter services and Ctrl-C like rclpy's own."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest

pytestmark = pytest.mark.ros

SERVES = r"""
import time
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter_client import AsyncParameterClient
from std_msgs.msg import String
from lc_ros.lean_executor import LeanExecutor
rclpy.init()
served = rclpy.create_node("served")
served.declare_parameter("answer", 42)
received, raw = [], []
served.create_subscription(String, "probe", lambda m: received.append(m.data), 10)
served.create_subscription(String, "probe", raw.append, 10, raw=True)
lean = LeanExecutor(context=served.context)
lean.add_node(served)
client_node = rclpy.create_node("client")
publisher = client_node.create_publisher(String, "probe", 10)
standard = SingleThreadedExecutor(context=client_node.context)
standard.add_node(client_node)
deadline = time.monotonic() + 20
while publisher.get_subscription_count() < 2 and time.monotonic() < deadline:
    time.sleep(0.05)
for k in range(5):
    publisher.publish(String(data=f"m{k}"))
while (len(received) < 5 or len(raw) < 5) and time.monotonic() < deadline:
    lean.spin_once(timeout_sec=0.1)
print("received", received)
print("raw bytes", all(isinstance(r, bytes) for r in raw), len(raw))
client = AsyncParameterClient(client_node, "served")
client.wait_for_services(timeout_sec=10)
future = client.get_parameters(["answer"])
while not future.done() and time.monotonic() < deadline:
    lean.spin_once(timeout_sec=0.05)  # serves the request
    standard.spin_once(timeout_sec=0.05)  # takes the response
print("answer", future.result().values[0].integer_value if future.done() else None)
waits = []
for _ in range(3):  # nothing left to do: each call waits out its timeout (a lower bound, whatever the load)
    started = time.monotonic()
    lean.spin_once(timeout_sec=0.2)
    waits.append(time.monotonic() - started)
print("idle wait", min(waits) >= 0.19)
import os
print("timer slack", open(f"/proc/{os.getpid()}/timerslack_ns").read().strip())
"""


def test_lean_executor_serves_subscriptions_in_order_and_parameter_services(ros_env):
    result = subprocess.run([sys.executable, "-c", SERVES], env=ros_env, capture_output=True, text=True, timeout=90)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "received ['m0', 'm1', 'm2', 'm3', 'm4']" in result.stdout
    assert "raw bytes True 5" in result.stdout
    assert "answer 42" in result.stdout
    assert "idle wait True" in result.stdout  # a timeout with nothing to do waits, it does not spin
    assert "timer slack 1\n" in result.stdout  # zero-timeout waits end at once (TIMER_SLACK_NS)


STOPS = r"""
import faulthandler
import signal
import rclpy
from lc_ros.ros_shell import spin_until_stopped
faulthandler.register(signal.SIGUSR1, all_threads=True)  # the test asks where it hangs, if it does
rclpy.init()
node = rclpy.create_node("stops")
print("spinning", flush=True)
spin_until_stopped(node)  # no timeout: only Ctrl-C wakes it; then the nodes' clean-up
print("stopped", flush=True)
"""


def _ignore_sigint() -> None:  # what a shell without job control gives a job it starts with `&`
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("inherited", ["default", "ignored"])
def test_lean_executor_wakes_on_ctrl_c(ros_env, inherited):
    process = subprocess.Popen(
        [sys.executable, "-c", STOPS],
        env=ros_env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        preexec_fn=_ignore_sigint if inherited == "ignored" else None,
    )
    try:
        assert process.stdout.readline().strip() == "spinning"
        time.sleep(0.5)
        process.send_signal(signal.SIGINT)
        try:
            output, _ = process.communicate(timeout=20)
        except subprocess.TimeoutExpired:  # seen once under a full suite: say where it waits
            process.send_signal(signal.SIGUSR1)
            time.sleep(2)
            process.kill()
            output, _ = process.communicate()
            pytest.fail("no exit 20 s after SIGINT; its threads:\n" + output)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    assert process.returncode == 0, output
    assert "stopped" in output


INTERRUPTED_EARLY = r"""
import importlib.abc
import sys

import rclpy
from lc_ros.ros_shell import spin_until_stopped, start_node


class CtrlC(importlib.abc.MetaPathFinder):  # Ctrl-C arriving while the executor is imported
    def find_spec(self, name, path, target=None):
        if name == "lc_ros.lean_executor":
            raise KeyboardInterrupt


sys.modules.pop("lc_ros.lean_executor", None)
sys.meta_path.insert(0, CtrlC())
rclpy.init()
spin_until_stopped(rclpy.create_node("early"))
print("stopped", rclpy.ok(), flush=True)
rclpy.init()


class Starting:
    def __init__(self):  # Ctrl-C during a node's start-up (its warm-up)
        raise KeyboardInterrupt


start_node(Starting, "starting")
"""


def test_ctrl_c_before_the_spin_or_during_start_up_stops_without_a_traceback(ros_env):
    result = subprocess.run(
        [sys.executable, "-c", INTERRUPTED_EARLY], env=ros_env, capture_output=True, text=True, timeout=60
    )
    assert "stopped False" in result.stdout, result.stdout + result.stderr
    assert result.returncode == 130 and "Traceback" not in result.stderr, result.stderr


def test_lean_executor_refuses_timers(ros_env):
    body = (
        "import rclpy\nfrom lc_ros.lean_executor import LeanExecutor\nrclpy.init()\n"
        "node = rclpy.create_node('timed')\nnode.create_timer(1.0, lambda: None)\n"
        "LeanExecutor(context=node.context).add_node(node)\n"
    )
    result = subprocess.run([sys.executable, "-c", body], env=ros_env, capture_output=True, text=True, timeout=60)
    assert result.returncode != 0
    assert "LeanExecutor does not serve timers; node timed has one" in result.stderr

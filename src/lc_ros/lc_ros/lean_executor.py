"""A single-threaded rclpy executor that waits on one reused wait set and calls callbacks directly.

rclpy's SingleThreadedExecutor gathers every entity, builds a new wait set (entering each
handle's context) and wraps each callback in a Task on every spin_once; with a timeout it
also creates a timer. Measured here (2-core VM, 2026-12-12), a node receiving a 1.7 kB
TrafficState from another process spent 415 us of CPU per message with it (raw bytes) and
103 us with a reused wait set; every node of the lockstep receives several messages per
simulation step, on two cores, so that overhead was most of a step.

This executor serves what the project's nodes have: subscriptions, services (the
parameter services), guard conditions and waitables (QoS event handlers). Callbacks run
synchronously in spin_once; coroutine callbacks and timers are not supported (a node with
a timer is refused when added). Entities are destroyed only from the spinning thread
(single-threaded nodes), so handles are not held across the wait as rclpy does for
multi-threaded use.
"""

from __future__ import annotations

import ctypes
import inspect
import sys

from rclpy.executors import Executor, ExternalShutdownException, ShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

from lc_ros.state_cdr import NANOSECONDS

# Linux lets a thread's timed wait end up to its timer slack (50 us by default) late; rmw's
# wait with a zero timeout is a timed wait, and cost ~105 us here with the default, ~35 us
# with 1 ns. Set for the thread that creates the executor (the one that spins it).
TIMER_SLACK_NS = 1
PR_SET_TIMERSLACK = 29  # prctl option, linux/prctl.h


class LeanExecutor(Executor):
    """Executor whose spin_once waits on a reused wait set and runs the ready callbacks in place."""

    def __init__(self, *, context=None) -> None:
        super().__init__(context=context)
        _set_timer_slack(TIMER_SLACK_NS)
        self._wait_set = None
        self._wait_set_size: tuple[int, ...] | None = None

    def add_node(self, node) -> bool:
        if list(node.timers):
            raise ValueError(f"LeanExecutor does not serve timers; node {node.get_name()} has one")
        return super().add_node(node)

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait up to `timeout_sec` (None: for ever) and run every callback that is ready then."""
        if self._is_shutdown:
            return
        nodes = self.get_nodes()
        subscriptions = [s for n in nodes for s in n.subscriptions]
        services = [s for n in nodes for s in n.services]
        guards = [g for n in nodes for g in n.guards]
        waitables = [w for n in nodes for w in n.waitables]
        events = sum(w.get_num_entities().num_events for w in waitables)
        wait_set = self._reused_wait_set((len(subscriptions), len(guards) + 2, len(services), events))
        wait_set.clear_entities()
        sub_indices = [wait_set.add_subscription(s.handle) for s in subscriptions]
        srv_indices = [wait_set.add_service(s.handle) for s in services]
        guard_indices = [wait_set.add_guard_condition(g.handle) for g in guards]
        wait_set.add_guard_condition(self._guard.handle)  # wake(), shutdown, nodes added
        sigint = wait_set.add_guard_condition(self._sigint_gc.handle)  # Ctrl-C, SIGTERM
        for waitable in waitables:
            waitable.add_to_wait_set(wait_set)
        wait_set.wait(-1 if timeout_sec is None or timeout_sec < 0 else round(timeout_sec * NANOSECONDS))
        if self._is_shutdown:
            raise ShutdownException()
        # rclpy's signal handler wakes the wait before it shuts the context down: the wake taken here
        # is gone, so waiting again (the context still ok) could wait for ever (seen: 1 run in ~200
        # with SIGINT inherited ignored, where no KeyboardInterrupt comes); the signal itself stops it
        if not self._context.ok() or wait_set.is_ready("guard_condition", sigint):
            raise ExternalShutdownException()
        for subscription, index in zip(subscriptions, sub_indices, strict=True):
            if wait_set.is_ready("subscription", index):
                _run_subscription(subscription)
        for service, index in zip(services, srv_indices, strict=True):
            if wait_set.is_ready("service", index):
                _run_service(service)
        for guard, index in zip(guards, guard_indices, strict=True):
            if wait_set.is_ready("guard_condition", index) and guard.callback is not None:
                _called(guard.callback)
        for waitable in waitables:
            if waitable.is_ready(wait_set):
                _awaited(waitable.execute(waitable.take_data()))

    def spin_once_until_future_complete(self, future, timeout_sec: float | None = None) -> None:
        future.add_done_callback(lambda _: self.wake())
        self.spin_once(timeout_sec)

    def _reused_wait_set(self, size: tuple[int, int, int, int]):
        if size != self._wait_set_size:
            subscriptions, guards, services, events = size
            self._wait_set = _rclpy.WaitSet(subscriptions, guards, 0, 0, services, events, self._context.handle)
            self._wait_set_size = size
        return self._wait_set


def _set_timer_slack(nanoseconds: int) -> None:
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_TIMERSLACK, nanoseconds, 0, 0, 0)


def _run_subscription(subscription: Subscription) -> None:
    with subscription.handle:
        taken = subscription.handle.take_message(subscription.msg_type, subscription.raw)
    if taken is None:  # woken, but the message went (e.g. a keep-last history overwritten)
        return
    if subscription._callback_type is Subscription.CallbackType.MessageOnly:
        _called(subscription.callback, taken[0])
    else:
        _called(subscription.callback, *taken)


def _run_service(service) -> None:
    with service.handle:
        request, header = service.handle.service_take_request(service.srv_type.Request)
    if header is None:
        return
    service.send_response(_called(service.callback, request, service.srv_type.Response()), header)


def _called(callback, *args):
    result = callback(*args)
    if inspect.iscoroutine(result):
        return _awaited(result)
    return result


def _awaited(coroutine):
    """Run a coroutine that never suspends (rclpy's event handlers) to its end."""
    try:
        coroutine.send(None)
    except StopIteration as done:
        return done.value
    coroutine.close()
    raise RuntimeError("LeanExecutor runs callbacks synchronously; this one awaited something")

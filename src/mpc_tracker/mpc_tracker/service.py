"""What the tracker decides, without ROS: requests, plans and traffic states in, commands out.

The mpc_tracker node holds one `TrackerService` and publishes the ControlCommands it returns.
It tracks the answer to the latest request it saw for the vehicle, once per request (plans
that arrive before their request, which another topic carries, wait for it); it answers every
traffic state from the plan's t_start on, once per stamp; and it keeps nothing across
manoeuvres: a new plan or a simulation clock that goes back (a new run) drops the old plan
and its answered stamps.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from lc_ros.rejections import Rejections, kind_of

from lc_ros import messages, state_cdr, validation
from mpc_tracker.mpc import LtvMpc
from mpc_tracker.reference import reference_from_quintic

EARLY_PLANS = 100  # plans kept while their request has not been seen


class TrackerService:
    """One LTV-MPC per accepted plan; commands stamped with the state they answer."""

    def __init__(self, settings: dict, hold_after: float, info: Callable[[str], None], warn: Callable[[str], None]):
        self.settings, self.hold_after, self.info, self.warn = settings, hold_after, info, warn
        self.rejections = Rejections(warn)
        self.plan = self.reference = self.mpc = None
        self.answered: set[int] = set()
        self.latest_state: bytes | None = None
        self.latest_ns: int | None = None
        self.requests: dict[int, int] = {}  # vehicle id -> id of its latest lane-change request
        self.replans: dict[int, int] = {}  # replan request id -> the stamp (ns) its answer applies from
        self.answers: dict[int, object] = {}  # replan request id -> its answer, until it applies
        self.early: dict[int, object] = {}  # request id -> a plan that came before its request

    def drop(self, why: str) -> None:
        if self.plan is not None:
            self.info(f"stopped tracking the plan for request {self.plan.request_id}: {why}")
        self.plan = self.reference = self.mpc = None
        self.answered, self.replans, self.answers = set(), {}, {}

    def on_request(self, msg) -> list:
        if validation.request_problem(msg) is not None:
            return []  # the planner answers it; nothing to track
        if msg.replan and self.plan is not None and msg.vehicle_id == self.plan.vehicle_id:
            # a receding-horizon replan: its answer applies from t0 + latency; until then the
            # current plan is tracked, and from then on every state waits for the answer
            self.replans[msg.request_id] = messages.ns_from_seconds(msg.t0 + msg.latency)
            early = self.early.pop(msg.request_id, None)
            return self.on_plan(early) if early is not None else []
        self.requests[msg.vehicle_id] = msg.request_id
        early = self.early.pop(msg.request_id, None)
        return self.on_plan(early) if early is not None else []

    def on_plan(self, msg) -> list:
        problem = validation.plan_problem(msg)
        if problem is not None:
            self.rejections.reject(f"plan: {problem[0]}", problem[1])
            return []
        if msg.request_id in self.replans:
            self.answers[msg.request_id] = msg
            return self.on_state(self.latest_state) if self.latest_state is not None else []
        if self.requests.get(msg.vehicle_id) != msg.request_id:
            self.early[msg.request_id] = msg  # its request may still be on its way; an older one is superseded
            while len(self.early) > EARLY_PLANS:
                self.early.pop(next(iter(self.early)))
            self.rejections.reject("plan for no outstanding request (yet)", f"request {msg.request_id}")
            return []
        if self.plan is not None and self.plan.request_id == msg.request_id:
            return []  # the same answer again (a late joiner's transient-local copy)
        if msg.status != validation.PLAN_STATUS_OK:
            self.drop(f"plan status {msg.status}: {msg.reason}")
            return []
        s = self.settings
        self.reference = reference_from_quintic(
            np.array(msg.x_coeffs), np.array(msg.y_coeffs), msg.t_start, msg.t_end, s["sample_time"],
            s["wheelbase"], hold_after=self.hold_after,
        )  # fmt: skip
        self.plan, self.mpc, self.answered = msg, LtvMpc(s), set()
        self.replans, self.answers = {}, {}
        self.info(f"tracking the plan from t_start {msg.t_start:.1f} s to t_end {msg.t_end:.1f} s")
        # the state at t_start may have come before the plan
        return self.on_state(self.latest_state) if self.latest_state is not None else []

    def _switch(self, msg) -> None:
        """A replan's answer takes effect: a new revision's quintics become the reference (the
        MPC keeps its state: no jump in command); a cancel stops tracking; a kept plan changes nothing."""
        from lc_msgs.msg import LaneChangePlan

        if msg.status == LaneChangePlan.STATUS_CANCELLED:
            self.drop(f"lane change cancelled: {msg.reason}")
            return
        if (
            msg.status not in (LaneChangePlan.STATUS_OK, LaneChangePlan.STATUS_ABORTED)
            or msg.revision == self.plan.revision
        ):
            return
        s = self.settings
        self.reference = reference_from_quintic(
            np.array(msg.x_coeffs), np.array(msg.y_coeffs), msg.t_start, msg.t_end, s["sample_time"],
            s["wheelbase"], hold_after=self.hold_after,
        )  # fmt: skip
        self.plan = msg
        self.info(
            f"revision {msg.revision} ({msg.action}) from t = {msg.effective_time:.2f} s: t_end {msg.t_end:.1f} s"
        )

    def on_state(self, data: bytes) -> list:
        from lc_msgs.msg import ControlCommand

        t_ns = state_cdr.header_stamp_ns(data)
        if t_ns is None:
            self.rejections.reject("traffic state too short for its header", f"{len(data)} bytes")
            return []
        if self.latest_ns is not None and t_ns < self.latest_ns:
            self.drop("the simulation time went back (a new run)")
        self.latest_state, self.latest_ns = data, t_ns
        for request_id, effective_ns in sorted(self.replans.items(), key=lambda item: item[1]):
            if effective_ns > t_ns:
                break
            if request_id not in self.answers:
                return []  # this state needs the replan's answer first
            self._switch(self.answers.pop(request_id))
            del self.replans[request_id]
        plan = self.plan
        t = messages.seconds_from_ns(t_ns)
        if plan is None or t < plan.t_start - 1e-9 or t_ns in self.answered:
            return []
        if plan.follow_after and t >= plan.t_end - 1e-9:
            return []  # arrived: AV_LC follows on its own model from here
        try:
            av_lc = messages.vehicle_from_cdr(data, plan.vehicle_id)  # arrays of one vehicle
        except ValueError as error:
            self.rejections.reject(f"traffic state: {kind_of(str(error))}", str(error))
            return []
        self.answered.add(t_ns)
        if self.mpc.steps == 0:  # stage switch: continue from IDM's acceleration
            self.mpc.take_over(float(av_lc.a[0]))
        state = np.array([av_lc.x_front[0], av_lc.y_front[0], av_lc.heading[0], av_lc.v[0]])
        s = self.settings
        result = self.mpc.control(state, self.reference.window(t, s["prediction_horizon"] + 1, s["sample_time"]))
        if result.fallback:
            self.warn(f"t = {t:.2f} s: {result.status}")
        command = ControlCommand(vehicle_id=plan.vehicle_id, acceleration=result.accel, steering_angle=result.steer)
        command.header.stamp = messages.stamp(t_ns)
        return [command]

"""What the RSU decides, without ROS: traffic states and requests in, plans to publish out.

The rsu_planner node holds one `PlannerService` and only moves messages: each callback
hands the service what arrived and publishes the `Answer`s it returns. Messages are lc_msgs
objects (they import without rclpy); states stay CDR bytes until a request plans from one.
Every request is answered once: INVALID_INPUT with the reason when it or its state is
unusable (at once for a bad request, when its state comes for a bad state), INFEASIBLE or
OK with the plan, ERROR if the planner itself failed.
"""

from __future__ import annotations

import copy
import dataclasses
import traceback
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from lc_ros.rejections import Rejections, kind_of
from vehicle_sim.scenario import ORIGIN_LANE, TARGET_LANE, SceneInputError, scene_from_state

from lc_ros import messages, state_cdr, validation
from rsu_planner.plan_message import decision_message, plan_messages
from rsu_planner.planner import PlanResult, plan
from rsu_planner.receding import RecedingPlanner, lateral_from_states
from rsu_planner.settings import prediction_drivers
from rsu_planner.state import planning_state

STATE_MEMORY = 200  # recent traffic states kept for a request that arrives after its state
MAX_PENDING = 100  # requests waiting for their state; one more is answered INVALID_INPUT


@dataclass
class Answer:
    """A plan to publish, with its front and the planner's result (None for a refusal)."""

    plan: object  # lc_msgs/LaneChangePlan
    front: object | None = None  # lc_msgs/ParetoFront
    result: PlanResult | None = None


class PlannerService:
    """The RSU's protocol: recent states by stamp, pending requests, one answer per request."""

    def __init__(
        self, config: dict, settings: dict, evaluator, warn: Callable[[str], None], error=None, on_wall_time=False
    ):
        """`on_wall_time`: the node runs on its machine's clock, not the lockstep's simulation time
        (only then does `replan.max_wall_ms` cap a replan)."""
        self.config, self.settings, self.evaluator = config, settings, evaluator
        self.on_wall_time = on_wall_time
        self.drivers = prediction_drivers(settings)  # the RSU's own model: it observes states, not drivers
        self.error = error if error is not None else warn
        self.states: dict[int, bytes] = {}  # stamp (ns) -> serialized TrafficState, oldest first
        self.pending: list = []
        self.rejections = Rejections(warn)
        self.receding = settings["replan"]["interval"] > 0  # replans: one RecedingPlanner per vehicle
        self.manoeuvres: dict[int, RecedingPlanner] = {}

    def on_state(self, data: bytes) -> list[Answer]:
        stamp_ns = state_cdr.header_stamp_ns(data)
        if stamp_ns is None:
            self.rejections.reject("traffic state too short for its header", f"{len(data)} bytes")
            return []
        if self.states and stamp_ns < next(reversed(self.states)):  # time went back: a new simulation run
            self.states.clear()
            self.manoeuvres.clear()
        self.states[stamp_ns] = data
        while len(self.states) > STATE_MEMORY:
            self.states.pop(next(iter(self.states)))
        return self._plan_pending() if self.pending else []

    def on_request(self, msg) -> list[Answer]:
        problem = validation.request_problem(msg)
        if problem is not None:
            return [self._refuse(msg, problem[1], problem[0])]
        if len(self.pending) >= MAX_PENDING:
            return [self._refuse(msg, f"{MAX_PENDING} requests already wait for their state", "queue full")]
        self.pending.append(msg)
        return self._plan_pending()

    def _refuse(self, request, reason: str, cause: str, status: int | None = None) -> Answer:
        from lc_msgs.msg import LaneChangePlan

        msg = LaneChangePlan(
            status=LaneChangePlan.STATUS_INVALID_INPUT if status is None else status,
            reason=reason,
            vehicle_id=request.vehicle_id,
            t0=request.t0,
            request_id=request.request_id,
        )
        msg.header.stamp = request.header.stamp
        self.rejections.reject(f"request: {cause}", f"request {request.request_id}, t0 = {request.t0:.6g} s: {reason}")
        return Answer(msg)

    def _plan_pending(self) -> list[Answer]:
        """Answer every pending request whose state has come; requests for the same vehicle,
        lane and t0 share one plan (the same inputs give the same plan), each with its own id."""
        answers, planned = [], {}
        for request in list(self.pending):
            t_ns = messages.ns_from_seconds(request.t0)
            if t_ns in self.states:
                self.pending.remove(request)
                key = (t_ns, request.vehicle_id, request.target_lane)
                if key not in planned:
                    planned[key] = self._plan(request, t_ns)
                answers.append(_readdressed(planned[key], request))
        return answers

    def _plan(self, request, t_ns: int) -> Answer:
        from lc_msgs.msg import LaneChangePlan

        try:
            vehicles = messages.vehicles_from_cdr(self.states[t_ns])
            if self.receding:  # the lane it changes from, also once it is past the lane line
                vehicles = _in_origin_lane(vehicles, request.vehicle_id, request.target_lane)
            scene = scene_from_state(
                vehicles,
                request.vehicle_id,
                request.target_lane,
                self.drivers,
                self.config["lane_change"]["stage1_leader"],
                self.settings["selection_radius"],
            )
            state = planning_state(scene, self.config, self.settings)
            if self.receding:
                self._check_replan(request, t_ns)
        except (ValueError, SceneInputError) as error:
            return self._refuse(request, str(error), kind_of(str(error)))
        try:
            if self.receding:
                return self._receding(request, t_ns, scene, state, vehicles)
            result = plan(state, self.settings, evaluator=self.evaluator)
            plan_msg, front_msg = plan_messages(result, state, request.vehicle_id, t_ns, request.request_id)
        except Exception as error:  # the planner's own failure: answered, logged, the node stays up
            self.error(traceback.format_exc())
            return self._refuse(request, f"planner failed: {error}", "planner failed", LaneChangePlan.STATUS_ERROR)
        return Answer(plan_msg, front_msg, result)

    def _check_replan(self, request, t_ns: int) -> None:
        """A replan needs a state after the manoeuvre's last decision and the state one step before."""
        if not request.replan or request.vehicle_id not in self.manoeuvres:
            return
        last = self.manoeuvres[request.vehicle_id].log[-1].t
        if request.t0 <= last:
            raise SceneInputError(f"replan from t0 = {request.t0:.2f} s, not after the last one at {last:.2f} s")
        if t_ns - messages.ns_from_seconds(self.config["dt"]) not in self.states:
            raise SceneInputError(f"no traffic state one step before t0 = {request.t0:.2f} s (AV_LC's heading rate)")

    def _receding(self, request, t_ns: int, scene, state, vehicles) -> Answer:
        """A first request starts the vehicle's manoeuvre (the plan-once RSU's plan); a replan
        request updates it from the observed state (rsu_planner.receding)."""
        key = request.vehicle_id
        effective = request.t0 + request.latency
        if not request.replan or key not in self.manoeuvres:
            planner = RecedingPlanner(self.config, self.settings, on_wall_time=self.on_wall_time)
            self.manoeuvres[key] = planner
            result = plan(state, self.settings, evaluator=self.evaluator)
            planner.start(scene, result)
            plan_msg, front_msg = plan_messages(result, state, request.vehicle_id, t_ns, request.request_id)
            plan_msg.revision = planner.active.revision if planner.active is not None else 0
            plan_msg.action, plan_msg.effective_time, plan_msg.follow_after = planner.log[-1].action, effective, True
            return Answer(plan_msg, front_msg, result)
        before = self.states[t_ns - messages.ns_from_seconds(self.config["dt"])]
        i = int(np.flatnonzero(vehicles.ids == request.vehicle_id)[0])
        previous = messages.vehicles_from_cdr(before)
        j = int(np.flatnonzero(previous.ids == request.vehicle_id)[0])
        lateral = lateral_from_states(
            vehicles.y_front[i],
            vehicles.heading[i],
            vehicles.v[i],
            vehicles.a[i],
            previous.heading[j],
            self.config["dt"],
        )
        decision = self.manoeuvres[key].update(scene, lateral)
        msg = decision_message(
            decision, request.vehicle_id, t_ns, request.request_id, effective, self.settings["selection"]["rule"]
        )
        return Answer(msg, None, decision.result)


def _in_origin_lane(vehicles, vehicle_id: int, target_lane: int):
    """The decoded state with the changing vehicle in the lane it changes from (the other one)."""
    lanes = vehicles.lanes.copy()
    lanes[vehicles.ids == vehicle_id] = ORIGIN_LANE if target_lane == TARGET_LANE else TARGET_LANE
    return dataclasses.replace(vehicles, lanes=lanes)


def _readdressed(answer: Answer, request) -> Answer:
    """The same answer for another request of the same vehicle, lane and t0: its own request id."""
    if answer.plan.request_id == request.request_id:
        return answer
    plan, front = copy.copy(answer.plan), copy.copy(answer.front)
    plan.request_id = request.request_id
    if front is not None:
        front.request_id = request.request_id
    return Answer(plan, front, answer.result)

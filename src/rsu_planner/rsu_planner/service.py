"""What the RSU decides, without ROS: traffic states and requests in, plans to publish out.

The rsu_planner node holds one `PlannerService` and only moves messages: each callback
hands the service what arrived and publishes the `Answer`s it returns. Messages are lc_msgs
objects (they import without rclpy); states stay CDR bytes until a request plans from one.
Every request is answered once: CANCELLED at once for a cancel (the vehicle gave its plan
up: its commitment is dropped), INVALID_INPUT with the reason when it or its state is unusable
(at once for a bad request, when its state comes for a bad state), EXPIRED or REJECTED by the
queue (its state gone or never to come; too far ahead, its vehicle's share or the queue full),
INFEASIBLE or OK with the plan, ERROR if the planner itself failed.
Requests are served in the queue's order (rsu_planner.request_queue), one at a time; each
vehicle's active plan is a commitment that the plans after it respect (rsu_planner.commitments).
"""

from __future__ import annotations

import copy
import dataclasses
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from lc_ros.rejections import Rejections, kind_of
from vehicle_sim.road import ROLE_AV, ROLE_AV_LC
from vehicle_sim.scenario import ORIGIN_LANE, TARGET_LANE, SceneInputError, scene_from_state

from lc_ros import messages, request_cdr, state_cdr, validation
from rsu_planner.commitments import Commitment, commitment_from_motion
from rsu_planner.evaluation import insertion_steps
from rsu_planner.plan_message import decision_message, plan_messages
from rsu_planner.planner import STATUS_OK, PlanResult, plan
from rsu_planner.receding import RecedingPlanner, lateral_from_states
from rsu_planner.request_queue import EXPIRED, Refusal, RequestQueue, StateClock
from rsu_planner.settings import prediction_drivers
from rsu_planner.state import planning_state
from rsu_planner.trajectory import lane_change_motion

STATE_MEMORY = 200  # recent traffic states kept for a request that arrives after its state
ANSWER_MEMORY = 200  # recent answers kept by request id: a request sent again gets the same answer


@dataclass
class Answer:
    """A plan to publish, with its front and the planner's result (None for a refusal)."""

    plan: object  # lc_msgs/LaneChangePlan
    front: object | None = None  # lc_msgs/ParetoFront
    result: PlanResult | None = None
    queue_delay: float = 0.0  # s from the call that made it plannable (its request or state) to its plan's start
    plan_time: float = 0.0  # s its plan took (shared by the requests of one entry)
    state: object | None = None  # the PlanningState it was planned in (None for a refusal)


class PlannerService:
    """The RSU's protocol: recent states by stamp, a queue of requests served in order, one
    answer per request, and every vehicle's active plan (a commitment the next plans respect)."""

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
        r = settings["requests"]
        self.queue = RequestQueue(r["queue_entries"], r["vehicle_share"], messages.ns_from_seconds(r["horizon"]))
        self.answered: OrderedDict[int, Answer] = OrderedDict()
        self.rejections = Rejections(warn)
        self.receding = settings["replan"]["interval"] > 0  # replans: one RecedingPlanner per vehicle
        self.manoeuvres: dict[int, RecedingPlanner] = {}
        self.commitments: dict[int, Commitment] = {}  # vehicle id -> its active plan's motion

    @property
    def pending(self) -> list:
        """The requests waiting for their state."""
        return self.queue.requests()

    def on_state(self, data: bytes) -> list[Answer]:
        stamp_ns = state_cdr.header_stamp_ns(data)
        if stamp_ns is None:
            self.rejections.reject("traffic state too short for its header", f"{len(data)} bytes")
            return []
        if self.states and stamp_ns < next(reversed(self.states)):  # time went back: a new simulation run
            self.states.clear()
            self.manoeuvres.clear()
            self.commitments.clear()
        self.states[stamp_ns] = data
        while len(self.states) > STATE_MEMORY:
            self.states.pop(next(iter(self.states)))
        if not len(self.queue):
            return []
        return self._refusals(self.queue.expire(self._clock())) + self._plan_pending()

    def on_request(self, msg) -> list[Answer]:
        return self.on_requests([msg])

    def on_serialized_requests(self, batch: list[bytes], admit: Callable[[object], bool] | None = None) -> list[Answer]:
        """`on_requests` for requests as the node takes them, CDR bytes (lc_ros.request_cdr);
        bytes that are no LaneChangeRequest are counted and logged, and get no answer (they
        name no request); nor does a request `admit` refuses (its signature: the node's check)."""
        return self.on_requests(parse_requests(batch, self.rejections, admit))

    def on_requests(self, requests: list) -> list[Answer]:
        """Requests that arrived together: each admitted (checked, queued or answered at once)
        before any is planned; the plans first, then the admission's answers, so that a flood's
        refusals taken in the same batch never delay a plan. A cancel is a barrier: what came
        before it is planned before it, as if each request had come alone."""
        plans, admitted = [], []
        for msg in requests:
            if msg.cancel:
                plans += self._plan_pending()
            admitted += self._admit(msg)
        return plans + self._plan_pending() + admitted

    def _admit(self, msg) -> list[Answer]:
        """A request checked and queued; the answers it gets at once (its refusal, its cancel's,
        a repeat's earlier answer, or those of an entry it evicts)."""
        problem = validation.request_problem(msg)
        if problem is not None:
            return [self._refuse(msg, problem[1], problem[0])]
        if msg.cancel:
            return [self._cancel(msg)]
        again = self.answered.get(msg.request_id)
        if again is not None and _same_request(again.plan, msg):  # sent again: the answer again
            self.rejections.reject("request: sent again", f"request {msg.request_id}: answered again")
            return [again]
        return self._refusals(self.queue.add(msg, messages.ns_from_seconds(msg.t0), self._clock()))

    def _cancel(self, msg) -> Answer:
        """The vehicle gave its plan up at t0: its commitment (and receding manoeuvre) is dropped at
        once, so no later plan keeps clear of a lane change that will not happen; answered CANCELLED."""
        from lc_msgs.msg import LaneChangePlan

        dropped = self.commitments.pop(msg.vehicle_id, None)
        self.manoeuvres.pop(msg.vehicle_id, None)
        reason = "given up by the vehicle" if dropped is not None else "no active plan to cancel"
        answer = LaneChangePlan(status=LaneChangePlan.STATUS_CANCELLED, reason=reason, vehicle_id=msg.vehicle_id,
                                t0=msg.t0, request_id=msg.request_id)  # fmt: skip
        answer.header.stamp = msg.header.stamp
        return Answer(answer)

    def _clock(self) -> StateClock:
        if not self.states:
            return StateClock(None, None, self.states.__contains__)
        return StateClock(next(iter(self.states)), next(reversed(self.states)), self.states.__contains__)

    def _refusals(self, refusals: list[Refusal]) -> list[Answer]:
        """The queue's EXPIRED and REJECTED answers (rsu_planner.request_queue)."""
        from lc_msgs.msg import LaneChangePlan

        answers = []
        for refusal in refusals:
            expired = refusal.status == EXPIRED
            status = LaneChangePlan.STATUS_EXPIRED if expired else LaneChangePlan.STATUS_REJECTED
            cause = "expired" if expired else "rejected by the queue"
            answers += [self._refuse(request, refusal.reason, cause, status) for request in refusal.requests]
        return answers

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
        """Answer every queued request whose state has come, in the queue's order
        (rsu_planner.request_queue); the requests of one entry share its plan, each with its own id."""
        answers, called, decoded = [], time.perf_counter(), {}
        ready = self.queue.take_ready(lambda t_ns: t_ns in self.states, lambda e: self._position(e, decoded))
        for entry in ready:
            started = time.perf_counter()
            answer = self._plan(entry.requests[0], entry.t_ns)
            answer.queue_delay, answer.plan_time = started - called, time.perf_counter() - started
            for request in entry.answered_requests():
                answers.append(self._remember(_readdressed(answer, request)))
        return answers

    def _position(self, entry, decoded: dict) -> float:
        """The requesting vehicle's x in its state (the queue's tie-break), -inf when not there;
        `decoded`: the states decoded so far, by stamp (each once)."""
        if entry.t_ns not in decoded:
            try:
                decoded[entry.t_ns] = messages.vehicles_from_cdr(self.states[entry.t_ns])
            except ValueError:
                decoded[entry.t_ns] = None
        vehicles = decoded[entry.t_ns]
        if vehicles is None:
            return -np.inf
        where = np.flatnonzero(vehicles.ids == entry.vehicle_id)
        return float(vehicles.x_front[where[0]]) if where.size else -np.inf

    def _remember(self, answer: Answer) -> Answer:
        self.answered[answer.plan.request_id] = answer
        self.answered.move_to_end(answer.plan.request_id)
        while len(self.answered) > ANSWER_MEMORY:
            self.answered.popitem(last=False)
        return answer

    def _plan(self, request, t_ns: int) -> Answer:
        from lc_msgs.msg import LaneChangePlan

        try:
            vehicles = messages.vehicles_from_cdr(self.states[t_ns])
            _check_request(request, vehicles, self.commitments.get(request.vehicle_id))
            others = tuple(
                c for v, c in self.commitments.items() if v != request.vehicle_id and c.t_end >= request.t0 - 1e-9
            )
            vehicles = _as_traffic(vehicles, request.vehicle_id, {c.vehicle_id for c in others})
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
            state = planning_state(scene, self.config, self.settings, others)
            if self.receding:
                self._check_replan(request, t_ns)
        except (ValueError, SceneInputError) as error:
            return self._refuse(request, str(error), kind_of(str(error)))
        try:
            if self.receding:
                return self._receding(request, t_ns, scene, state, vehicles, others)
            result = plan(state, self.settings, evaluator=self.evaluator)
            self._commit(request.vehicle_id, state, result)
            plan_msg, front_msg = plan_messages(result, state, request.vehicle_id, t_ns, request.request_id)
        except Exception as error:  # the planner's own failure: answered, logged, the node stays up
            self.error(traceback.format_exc())
            return self._refuse(request, f"planner failed: {error}", "planner failed", LaneChangePlan.STATUS_ERROR)
        return Answer(plan_msg, front_msg, result, state=state)

    def _commit(self, vehicle_id: int, state, result: PlanResult) -> None:
        """The plan-once RSU's plan becomes the vehicle's commitment (or its last one is dropped)."""
        if result.status != STATUS_OK:
            self.commitments.pop(vehicle_id, None)
            return
        motion = lane_change_motion(state, result.selected.decisions[None, :])  # (no prediction needed)
        k_insert = int(insertion_steps(state, motion)[0])
        self.commitments[vehicle_id] = commitment_from_motion(state, motion, 0, k_insert, revision=0)

    def _check_replan(self, request, t_ns: int) -> None:
        """A replan needs a state after the manoeuvre's last decision and the state one step before."""
        if not request.replan or request.vehicle_id not in self.manoeuvres:
            return
        last = self.manoeuvres[request.vehicle_id].log[-1].t
        if request.t0 <= last:
            raise SceneInputError(f"replan from t0 = {request.t0:.2f} s, not after the last one at {last:.2f} s")
        if t_ns - messages.ns_from_seconds(self.config["dt"]) not in self.states:
            raise SceneInputError(f"no traffic state one step before t0 = {request.t0:.2f} s (AV_LC's heading rate)")

    def _receding(self, request, t_ns: int, scene, state, vehicles, others) -> Answer:
        """A first request starts the vehicle's manoeuvre (the plan-once RSU's plan); a replan
        request updates it from the observed state (rsu_planner.receding)."""
        key = request.vehicle_id
        effective = request.t0 + request.latency
        if not request.replan or key not in self.manoeuvres:
            planner = RecedingPlanner(self.config, self.settings, on_wall_time=self.on_wall_time, commitments=others)
            self.manoeuvres[key] = planner
            result = plan(state, self.settings, evaluator=self.evaluator)
            planner.start(scene, result)
            self._commit_active(key, planner)
            plan_msg, front_msg = plan_messages(result, state, request.vehicle_id, t_ns, request.request_id)
            plan_msg.revision = planner.active.revision if planner.active is not None else 0
            plan_msg.action, plan_msg.effective_time, plan_msg.follow_after = planner.log[-1].action, effective, True
            return Answer(plan_msg, front_msg, result, state=state)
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
        planner = self.manoeuvres[key]
        planner.commitments = others
        decision = planner.update(scene, lateral)
        self._commit_active(key, planner)
        msg = decision_message(
            decision, request.vehicle_id, t_ns, request.request_id, effective, self.settings["selection"]["rule"]
        )
        return Answer(msg, None, decision.result)

    def _commit_active(self, vehicle_id: int, planner: RecedingPlanner) -> None:
        if planner.active is not None and planner.active.commitment is not None:
            self.commitments[vehicle_id] = planner.active.commitment
        else:
            self.commitments.pop(vehicle_id, None)


def parse_requests(batch: list[bytes], rejections: Rejections, admit: Callable[[object], bool] | None = None) -> list:
    """The LaneChangeRequests in `batch` (CDR bytes, lc_ros.request_cdr) that `admit` takes (None: all);
    bytes that are no LaneChangeRequest are counted in `rejections` and logged."""
    requests = []
    for data in batch:
        try:
            msg = request_cdr.request_from_cdr(data)
        except ValueError as error:
            rejections.reject("request: not a LaneChangeRequest", str(error))
            continue
        if admit is None or admit(msg):
            requests.append(msg)
    return requests


def _check_request(request, vehicles, commitment: Commitment | None) -> None:
    """A first request for a vehicle that is changing lanes on a plan, or into its own lane: refused."""
    if request.replan:
        return
    if commitment is not None and request.t0 > commitment.t[0] + 1e-9 and commitment.merging_at(request.t0):
        raise SceneInputError(
            f"vehicle {request.vehicle_id} is already changing lanes (plan revision {commitment.revision}, "
            f"{commitment.t_start:.1f}-{commitment.t_end:.1f} s)"
        )
    where = np.flatnonzero(vehicles.ids == request.vehicle_id)
    if where.size and vehicles.lanes[where[0]] == request.target_lane:
        raise SceneInputError(f"vehicle {request.vehicle_id} is in lane {request.target_lane} already")


def _as_traffic(vehicles, vehicle_id: int, committed: set[int]):
    """The decoded state with every other lane changer that has no active plan as ordinary AV
    traffic (one whose plan ended is in its new lane; one with a plan is its commitment)."""
    idle = (vehicles.roles == ROLE_AV_LC) & (vehicles.ids != vehicle_id) & ~np.isin(vehicles.ids, list(committed))
    if not idle.any():
        return vehicles
    roles = vehicles.roles.copy()
    roles[idle] = ROLE_AV
    return dataclasses.replace(vehicles, roles=roles)


def _same_request(plan_msg, request) -> bool:
    """Whether a remembered answer (found by the request's id) is to this request: same vehicle and t0."""
    return plan_msg.vehicle_id == request.vehicle_id and abs(plan_msg.t0 - request.t0) < 1e-9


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
    return dataclasses.replace(answer, plan=plan, front=front)

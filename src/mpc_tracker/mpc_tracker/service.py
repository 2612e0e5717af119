"""What the tracker decides, without ROS: requests, plans and traffic states in, commands out.

The mpc_tracker node holds one `TrackerService` and publishes the ControlCommands it returns.
It tracks, per vehicle, the answer to the latest request it saw for that vehicle, once per
request (plans that arrive before their request, which another topic carries, wait for it),
each with its own LTV-MPC (`VehicleTrack`), every command bounded by the onboard safety layer
(`vehicle_sim.onboard_guard`) toward the vehicles ahead in the state it answers; it answers
every traffic state from each plan's t_start on, once per stamp and vehicle, while the state
shows the vehicle as a lane changer
(ROLE_AV_LC; the simulator gives one back to its model, published as an AV, once it has
settled in its new lane: past t_end too); it keeps nothing across manoeuvres: a new plan
drops the vehicle's old one, a simulation clock that goes back (a new run) drops every plan
and its answered stamps.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from lc_ros.rejections import Rejections, kind_of
from vehicle_sim.onboard_guard import GuardSettings, guard_command

from lc_ros import messages, state_cdr, validation
from mpc_tracker.mpc import LtvMpc
from mpc_tracker.reference import reference_from_quintic

EARLY_PLANS = 100  # plans kept while their request has not been seen
MAX_TRACKS = 100  # vehicles tracked at once; a plan for one more is refused


class VehicleTrack:
    """One vehicle's plan, its reference, its LTV-MPC, the stamps answered and its pending replans."""

    def __init__(self, plan, settings: dict, hold_after: float):
        self.settings, self.hold_after = settings, hold_after
        self.plan, self.mpc, self.answered = plan, LtvMpc(settings), set()
        self.reference = self._reference(plan)
        self.replans: dict[int, int] = {}  # replan request id -> the stamp (ns) its answer applies from
        self.answers: dict[int, object] = {}  # replan request id -> its answer, until it applies

    def _reference(self, msg):
        s = self.settings
        return reference_from_quintic(
            np.array(msg.x_coeffs), np.array(msg.y_coeffs), msg.t_start, msg.t_end, s["sample_time"],
            s["wheelbase"], hold_after=self.hold_after,
        )  # fmt: skip

    def switch(self, msg, info: Callable[[str], None]) -> bool:
        """A replan's answer takes effect: a new revision's quintics become the reference (the
        MPC keeps its state: no jump in command); a kept plan changes nothing. False: a cancel
        (stop tracking)."""
        if msg.status == validation.PLAN_STATUS_CANCELLED:
            return False
        if (
            msg.status not in (validation.PLAN_STATUS_OK, validation.PLAN_STATUS_ABORTED)
            or msg.revision == self.plan.revision
        ):
            return True
        self.reference, self.plan = self._reference(msg), msg
        info(f"revision {msg.revision} ({msg.action}) from t = {msg.effective_time:.2f} s: t_end {msg.t_end:.1f} s")
        return True

    def due_replans(self, t_ns: int) -> list[int] | None:
        """The replans whose answers apply at or before t_ns, in order; None if one has not come yet."""
        due = [rid for rid, effective in sorted(self.replans.items(), key=lambda item: item[1]) if effective <= t_ns]
        return None if any(rid not in self.answers for rid in due) else due


class TrackerService:
    """One LTV-MPC per tracked vehicle's accepted plan; commands stamped with the state they answer."""

    def __init__(
        self,
        settings: dict,
        hold_after: float,
        info: Callable[[str], None],
        warn: Callable[[str], None],
        lane_width: float,
    ):
        self.settings, self.hold_after, self.info, self.warn = settings, hold_after, info, warn
        self.guard, self.lane_width = GuardSettings.of(settings), lane_width
        self.rejections = Rejections(warn)
        self.tracks: dict[int, VehicleTrack] = {}  # vehicle id -> what is tracked for it
        self.latest_state: bytes | None = None
        self.latest_ns: int | None = None
        self.requests: dict[int, int] = {}  # vehicle id -> id of its latest lane-change request
        self.early: dict[int, object] = {}  # request id -> a plan that came before its request

    def drop(self, vehicle_id: int, why: str) -> None:
        track = self.tracks.pop(vehicle_id, None)
        if track is not None:
            self.info(f"stopped tracking the plan for request {track.plan.request_id}: {why}")

    def on_request(self, msg) -> list:
        if validation.request_problem(msg) is not None:
            return []  # the planner answers it; nothing to track
        track = self.tracks.get(msg.vehicle_id)
        if msg.replan and track is not None:
            # a receding-horizon replan: its answer applies from t0 + latency; until then the
            # current plan is tracked, and from then on every state waits for the answer
            track.replans[msg.request_id] = messages.ns_from_seconds(msg.t0 + msg.latency)
        else:
            self.requests[msg.vehicle_id] = msg.request_id
        early = self.early.pop(msg.request_id, None)
        return self.on_plan(early) if early is not None else []

    def on_plan(self, msg) -> list:
        problem = validation.plan_problem(msg)
        if problem is not None:
            self.rejections.reject(f"plan: {problem[0]}", problem[1])
            return []
        track = self.tracks.get(msg.vehicle_id)
        if track is not None and msg.request_id in track.replans:
            track.answers[msg.request_id] = msg
            return self._answer_latest()
        if self.requests.get(msg.vehicle_id) != msg.request_id:
            self.early[msg.request_id] = msg  # its request may still be on its way; an older one is superseded
            while len(self.early) > EARLY_PLANS:
                self.early.pop(next(iter(self.early)))
            self.rejections.reject("plan for no outstanding request (yet)", f"request {msg.request_id}")
            return []
        if track is not None and track.plan.request_id == msg.request_id:
            return []  # the same answer again (a late joiner's transient-local copy)
        if msg.status != validation.PLAN_STATUS_OK:
            self.drop(msg.vehicle_id, f"plan status {msg.status}: {msg.reason}")
            return []
        if track is None and len(self.tracks) >= MAX_TRACKS:
            self.rejections.reject("plan for one vehicle more than the tracker serves", f"vehicle {msg.vehicle_id}")
            return []
        self.tracks[msg.vehicle_id] = VehicleTrack(msg, self.settings, self.hold_after)
        self.info(
            f"vehicle {msg.vehicle_id}: tracking the plan from t_start {msg.t_start:.1f} s to t_end {msg.t_end:.1f} s"
        )
        return self._answer_latest()  # the state at t_start may have come before the plan

    def _answer_latest(self) -> list:
        return self.on_state(self.latest_state) if self.latest_state is not None else []

    def on_state(self, data: bytes) -> list:
        t_ns = state_cdr.header_stamp_ns(data)
        if t_ns is None:
            self.rejections.reject("traffic state too short for its header", f"{len(data)} bytes")
            return []
        if self.latest_ns is not None and t_ns < self.latest_ns:
            for vehicle_id in list(self.tracks):
                self.drop(vehicle_id, "the simulation time went back (a new run)")
        self.latest_state, self.latest_ns = data, t_ns
        commands = []
        for vehicle_id in sorted(self.tracks):
            command = self._command(self.tracks[vehicle_id], data, t_ns)
            if command is not None:
                commands.append(command)
        return commands

    def _command(self, track: VehicleTrack, data: bytes, t_ns: int):
        """The vehicle's command answering the state at t_ns, or None (not due, or waiting)."""
        from lc_msgs.msg import ControlCommand

        due = track.due_replans(t_ns)
        if due is None:
            return None  # this state needs a replan's answer first
        for request_id in due:
            answer = track.answers.pop(request_id)
            del track.replans[request_id]
            if not track.switch(answer, self.info):
                self.drop(track.plan.vehicle_id, f"lane change cancelled: {answer.reason}")
                return None
        plan = track.plan
        t = messages.seconds_from_ns(t_ns)
        if t < plan.t_start - 1e-9 or t_ns in track.answered:
            return None
        try:
            traffic = messages.vehicles_from_cdr(data)  # every vehicle: the safety layer's view
            i = traffic.index_of(plan.vehicle_id)
        except ValueError as error:
            self.rejections.reject(f"traffic state: {kind_of(str(error))}", str(error))
            return None
        vehicle = traffic.one(i)  # the MPC's state from its own arrays (bit for bit as recorded)
        if vehicle.roles[0] != messages.ROLE_AV_LC:  # the simulator says it has arrived: its own model drives it
            self.drop(plan.vehicle_id, "it is no longer changing lanes in the traffic state")
            return None
        track.answered.add(t_ns)
        if track.mpc.steps == 0:  # stage switch: continue from IDM's acceleration
            track.mpc.take_over(float(vehicle.a[0]))
        state = np.array([vehicle.x_front[0], vehicle.y_front[0], vehicle.heading[0], vehicle.v[0]])
        s = self.settings
        result = track.mpc.control(state, track.reference.window(t, s["prediction_horizon"] + 1, s["sample_time"]))
        if result.fallback:
            self.warn(f"vehicle {plan.vehicle_id}, t = {t:.2f} s: {result.status}")
        guard = guard_command(
            result.accel, i, traffic.x_front, traffic.y, traffic.heading, traffic.v, traffic.a, traffic.length,
            traffic.width, self.lane_width, self.guard,
        )  # fmt: skip
        command = ControlCommand(
            vehicle_id=plan.vehicle_id,
            acceleration=guard.accel,
            steering_angle=result.steer,
            planned_acceleration=result.accel,
            guard=guard.kind,
        )
        if guard.acted:
            track.mpc.applied(guard.accel)
            command.guard_vehicle_id, command.guard_gap = int(traffic.ids[guard.vehicle]), guard.gap
        command.header.stamp = messages.stamp(t_ns)
        return command

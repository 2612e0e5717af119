"""The simulator's side of the lockstep, without ROS: what to publish, what to wait for, when to step.

The vehicle_sim node holds one `Lockstep` and runs it as

    while True:
        publish(lockstep.outbox())          # this step's state, and a lane-change request if one is due
        while lockstep.waiting_for():        # the plan answering the request, or this step's command
            spin, handing plans and commands to lockstep.on_plan / on_command, until it is there
            or lockstep.timed_out(now) raises MissingInputError naming it
        if not lockstep.advance():           # the run is over
            break

Before t0 only the target lane exists (its warm-up, published from t0 - publish_lead);
AV_LC and the stopped vehicles enter at t0, where the request is made. A plan counts only
if it answers the outstanding request (`request_id`) for AV_LC; an OK plan schedules the
lane change and the run ends `tail` after t_end; otherwise AV_LC keeps its lane, asks again
every `replan_interval`, and the run ends `infeasible_hold` after t0. From t_start on,
every step waits for the command stamped with its state and drives AV_LC's bicycle model
with it. The stepping itself is the scenario's backend from t0 (vehicle_sim.engines: the
builtin SceneSimulator, as in every offline run, or SUMO); `close()` ends a SUMO run.

With a `watchdog` (s of wall clock; one at or above the step timeout never acts: that ends the
run first) the run never waits longer for an input than it: no plan for a request, the RSU is
silent: AV_LC keeps its lane and asks no more; no replan answer: no more replans are asked for
(a tracker that waits for the answer goes silent in turn); no command for AV_LC in stage 2:
the car drives itself from that step (vehicle_sim.fallback: finish or abort the lane change,
the onboard safety layer bounding it) and is given back to its car-following model once
settled. Each is an event (`events`, logged and published); a run whose inputs all come in
time is the same with or without it.

A scene with further lane changers (`lane_change.more_lane_changers`, SUMO) runs each one's
side of the protocol as AV_LC's, plan once (`LaneChanger`): its own requests from t0, its
plan, its commands from its t_start, its bicycle plant; at its t_end it arrives (SUMO's IDM
drives it again, published as an AV: the tracker stops); the run ends when the last one's does.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial

import numpy as np
from lc_ros.config_io import ConfigError
from lc_ros.rejections import Rejections

from lc_ros import messages, validation
from vehicle_sim import bicycle, faults
from vehicle_sim.engines import close_simulator, scene_simulator, sumo_scene_simulator
from vehicle_sim.fallback import FallbackSettings, fallback_command, fallback_lane, target_lane_clear
from vehicle_sim.parameters import AV
from vehicle_sim.replan_events import RETURNED, apply_decision, settle_lane_change
from vehicle_sim.road import lane_y, settled_in_lane
from vehicle_sim.scenario import ORIGIN_LANE, ROLE_AV, ROLE_HV, TARGET_LANE, TargetLaneWarmup, build_scene

REQUEST_PREFIX_BITS, REQUEST_COUNTER_BITS = 47, 16  # request id = random run prefix, then a counter
MAX_COMMANDS_WAITING = 1000  # commands kept for steps not yet reached; more are rejected


class MissingInputError(RuntimeError):
    """A step's input (the plan, a command) did not come within the step timeout."""


@dataclass
class Request:
    """A lane-change request to publish (lc_msgs/LaneChangeRequest's fields)."""

    request_id: int
    vehicle_id: int
    target_lane: int
    t_ns: int  # its stamp and t0
    replan: bool = False  # a receding-horizon replan of the active lane change
    latency: float = 0.0  # s: a replan's answer applies at t0 + latency

    def message(self):
        """As the lc_msgs/LaneChangeRequest the node publishes."""
        from std_msgs.msg import Header

        from lc_msgs.msg import LaneChangeRequest

        return LaneChangeRequest(
            header=Header(stamp=messages.stamp(self.t_ns)), request_id=self.request_id, vehicle_id=self.vehicle_id,
            target_lane=self.target_lane, t0=messages.seconds_from_ns(self.t_ns), replan=self.replan,
            latency=self.latency,
        )  # fmt: skip


@dataclass
class Outbox:
    """What one step publishes: the TrafficState's columns at t_ns, and the requests due (AV_LC's first)."""

    t_ns: int
    columns: dict[str, np.ndarray]
    requests: list[Request] = field(default_factory=list)
    drivers: tuple | None = None  # (ids, names, values (n, k), engine) once, when the scene is built


@dataclass
class LaneChanger:
    """A further lane changer's side of the lockstep (plan once): what AV_LC's attributes of
    `Lockstep` are for AV_LC."""

    index: int  # its column in the scene
    vehicle_id: int
    next_request_ns: int
    stop_ns: int  # the run may end here as far as this vehicle is concerned
    request_id: int | None = None  # the outstanding request
    plan: object = None  # its answer, once it came
    commands: dict[int, object] = field(default_factory=dict)  # by stamp
    vehicle: np.ndarray | None = None  # its bicycle state in stage 2
    arrived: bool = False  # past its t_end: on its own model in the target lane


@dataclass
class Timing:
    """The node parameters the protocol needs (vehicle_sim_node.yaml)."""

    publish_lead: float  # s before t0 from which the target lane is published
    tail: float  # s simulated after t_end
    infeasible_hold: float  # s simulated after t0 while no plan is feasible
    replan_interval: float  # s between requests while no plan is feasible
    step_timeout: float  # s to wait for a step's input
    wheelbase: float  # m, AV_LC's bicycle plant
    receding_interval: float = 0.0  # s between replan requests while a lane change is active (0: plan once)
    receding_latency: float = 0.1  # s from a replan's state to the step its answer applies at
    watchdog: float = 0.0  # s of wall clock an input is waited for before the vehicle goes on without it (0: off)

    @classmethod
    def of(cls, parameters: dict) -> Timing:
        """From the node's parameters (vehicle_sim_node.yaml's keys)."""
        return cls(**{name: parameters[name] for name in cls.__dataclass_fields__})


class Lockstep:
    """One simulator run, from the end of the unpublished warm-up to the last step."""

    def __init__(
        self,
        config: dict,
        drivers: dict,
        timing: Timing,
        request_prefix: int,
        info: Callable[[str], None],
        warn: Callable[[str], None],
        sumo_folder: str | None = None,
        fallback: FallbackSettings | None = None,
    ):
        if timing.watchdog > 0 and fallback is None:
            raise ConfigError(f"watchdog: {timing.watchdog:g} s needs the fallback's settings (or 0: off)")
        if 0 < timing.receding_interval < timing.receding_latency:
            raise ConfigError(
                f"receding_interval: {timing.receding_interval:g} s is shorter than receding_latency "
                f"{timing.receding_latency:g} s; allowed >= it (or 0)"
            )
        if timing.receding_interval > 0 and config["lane_change"]["more_lane_changers"]:
            raise ConfigError(
                f"receding_interval: {timing.receding_interval:g} s with lane_change.more_lane_changers; "
                "the lockstep replans one lane changer (allowed: 0, plan once)"
            )
        self.config, self.drivers, self.timing = config, drivers, timing
        self.sumo_folder = sumo_folder  # the SUMO backend's network and routes ('' / None: temporary)
        self.info, self.rejections = info, Rejections(warn)
        self.warn = warn
        self.dt_ns = messages.ns_from_seconds(config["dt"])
        self.lane_width = config["lane_change"]["lane_width"]
        self.scene = self.sim = None  # built at t0, when AV_LC and the stopped vehicles enter
        self.sumo_scene = config["backend"] == "sumo" and config["sumo"]["scene"] == "sumo"
        if self.sumo_scene:  # SUMO's own traffic up to t0 (unpublished), then the scene it makes
            if timing.publish_lead > 0:
                raise ConfigError(f"publish_lead: {timing.publish_lead:g} s; a scene SUMO makes is published from t0")
            self.warm = None
            self.t0_ns = messages.ns_from_seconds(config["lane_change"]["t0"])
            self.sim = sumo_scene_simulator(config, drivers, sumo_folder or None)
            self.scene = self.sim.scene
        else:
            self.warm = TargetLaneWarmup(config, drivers)  # WarmupError / ConfigError: the node's exit 2
            lead_steps = min(round(timing.publish_lead / config["dt"]), self.warm.steps)
            while self.warm.k < self.warm.steps - lead_steps:  # the warm-up at full speed, unpublished
                self.warm.advance()
            self.t0_ns = messages.ns_from_seconds(self.warm.steps * config["dt"])
            n = self.warm.state.x.shape[0]
            self._target_lane = (
                np.arange(1, n + 1),
                np.full(n, TARGET_LANE),
                np.where(np.array(self.warm.classes) == AV, ROLE_AV, ROLE_HV),
            )
        self.request_prefix, self.requests_made = request_prefix, 0
        self.request_id: int | None = None  # the outstanding request
        self.plan = None  # its answer, once it came
        self.commands: dict[int, object] = {}  # by stamp, from the current step on
        self.vehicle = None  # AV_LC's bicycle state (front bumper x, y, heading, speed) in stage 2
        self.next_request_ns = self.t0_ns
        self.stop_ns = self.t0_ns + messages.ns_from_seconds(timing.infeasible_hold)
        self.steps = 0  # steps taken since the first one published
        self.t_ns = self.t0_ns if self.warm is None else self.t0_ns - (self.warm.steps - self.warm.k) * self.dt_ns
        self._waiting_since: tuple[str, float] | None = None
        self._drivers_published = False
        self.replan_ns: int | None = None  # the next replan request's time, once a lane change is active
        self.replan: tuple[int, int] | None = None  # (request id, stamp its answer applies at)
        self.replan_answer = None
        self.revision = 0  # of the plan in use
        self.abort_end_ns: int | None = None
        self.others: list[LaneChanger] = []  # the further lane changers, once the scene is there
        self.fallback = fallback
        self.rsu_silent = False  # the watchdog saw no answer: no more requests or replans this run
        self.tracker_silent = False  # the watchdog saw no command: AV_LC asks for no further lane change
        self.fallback_lane: float | None = None  # the lane centre AV_LC drives itself to (the watchdog took it)
        self.events: list[str] = []  # what the watchdog did, in order (the node logs and publishes each)
        self._enter_at_t0()  # nothing of the warm-up published (publish_lead 0): the scene starts now

    def _enter_at_t0(self) -> None:
        """At t0 AV_LC, the stopped vehicles and any further lane changers enter, where the scenario
        places them."""
        if self.sim is None and self.warm.done:
            self.scene = build_scene(self.config, self.drivers, self.warm.finish())
            self.info(self.scene.warmup.summary())
            self.sim = scene_simulator(self.scene, self.config, self.sumo_folder or None)
            others = self.scene.lane_changers[1:]
            self.others = [LaneChanger(j, int(self.scene.ids[j]), self.t0_ns, self.stop_ns) for j in others]

    # ------------------------------------------------------------------ what to publish

    def outbox(self) -> Outbox:
        """This step's state; at t0 and every replan_interval without a plan, a request too."""
        if self.sim is None:
            return Outbox(self.t_ns, self._target_lane_columns())
        self._arrivals()
        requests = []
        av_lc_id = int(self.scene.ids[self.scene.av_lc])
        if (
            self.replan_ns is not None
            and self.t_ns >= self.replan_ns
            and not self.sim.finished
            and not self._on_its_own
        ):
            self.requests_made += 1
            request_id = self.request_prefix + self.requests_made
            latency_ns = messages.ns_from_seconds(self.timing.receding_latency)
            self.replan, self.replan_answer = (request_id, self.t_ns + latency_ns), None
            self.replan_ns += messages.ns_from_seconds(self.timing.receding_interval)
            requests.append(Request(request_id, av_lc_id, TARGET_LANE, self.t_ns, True, self.timing.receding_latency))
        elif (
            self.replan_ns is None
            and self.sim.t_start is None
            and self.t_ns >= self.next_request_ns
            and not self._on_its_own
        ):
            self.requests_made += 1
            self.request_id, self.plan = self.request_prefix + self.requests_made, None
            requests.append(Request(self.request_id, av_lc_id, TARGET_LANE, self.t_ns))
        for other in () if self.rsu_silent else self.others:  # a silent RSU: nobody asks again
            if (other.plan is None and other.request_id is None) or (
                other.plan is not None and other.plan.status != validation.PLAN_STATUS_OK
                and self.t_ns >= other.next_request_ns
            ):  # fmt: skip
                self.requests_made += 1
                other.request_id, other.plan = self.request_prefix + self.requests_made, None
                requests.append(Request(other.request_id, other.vehicle_id, TARGET_LANE, self.t_ns))
        drivers = None
        if not self._drivers_published:  # the true drivers, for the recording (drawn ones too)
            self._drivers_published = True
            drivers = (self.scene.ids.copy(), *self.scene.params.table(), self.config["backend"])
        return Outbox(self.t_ns, self._scene_columns(), requests, drivers)

    def _target_lane_columns(self) -> dict[str, np.ndarray]:
        w, n = self.warm.state, self.warm.state.x.shape[0]
        y, heading = np.full(n, self.lane_width), np.zeros(n)
        p = self.warm.params
        return messages.state_columns(*self._target_lane, w.x, y, heading, w.v, w.a, w.jerk, p.length, p.width)

    def _scene_columns(self) -> dict[str, np.ndarray]:
        scene, s, i = self.sim.scene, self.sim.state, self.scene.av_lc  # the sim's: a joiner changes lanes
        tracked = self.vehicle is not None and not self.sim.finished  # arrived: on its lane's centre, IDM
        y_lc, heading_lc = (self.vehicle[1], self.vehicle[2]) if tracked else (self.sim.y_av_lc, 0.0)
        lanes = scene.lanes.copy()
        lanes[i] = TARGET_LANE if abs(y_lc) > self.lane_width / 2 else ORIGIN_LANE
        y = lane_y(scene.lanes, self.lane_width)
        y[i] = y_lc
        heading = np.zeros_like(s.x)
        heading[i] = heading_lc
        roles = scene.roles.copy() if self.others or self.sim.finished else scene.roles
        if self.sim.finished:  # handed back to its model (settled in the target lane): an AV, the tracker stops
            roles[i] = ROLE_AV
        for other in self.others:
            j = other.index
            if other.arrived:  # SUMO drives it: where SUMO has it, an AV of the target lane
                y[j], lanes[j], roles[j] = self.sim.lateral[j], TARGET_LANE, ROLE_AV
            elif other.vehicle is not None:
                y[j], heading[j] = other.vehicle[1], other.vehicle[2]
                lanes[j] = TARGET_LANE if abs(other.vehicle[1]) > self.lane_width / 2 else ORIGIN_LANE
        size = scene.params
        columns = [scene.ids, lanes, roles, s.x, y, heading, s.v, s.a, s.jerk, size.length, size.width]
        background = getattr(self.sim, "background_columns", lambda: None)()  # SUMO's routes file
        if background is not None:
            columns = [np.concatenate([mine, theirs]) for mine, theirs in zip(columns, background, strict=True)]
        return messages.state_columns(*columns)

    # ------------------------------------------------------------------ what to wait for

    def waiting_for(self) -> str | None:
        """The input this step still needs, in words, or None."""
        if self.sim is None:
            return None
        if self.request_id is not None and self.plan is None:
            t0 = self.t_ns / 1e9
            return f"plan on /rsu/plan for request {self.request_id} at t0 = {t0:.2f} s"
        if (
            self.replan is not None
            and self.t_ns >= self.replan[1]
            and self.replan_answer is None
            and not self.rsu_silent
        ):
            return f"replan answer on /rsu/plan for request {self.replan[0]} at t = {self.t_ns / 1e9:.2f} s"
        for other in self.others:
            if other.request_id is not None and other.plan is None:
                return f"plan on /rsu/plan for request {other.request_id} (vehicle {other.vehicle_id})"
        self._receding_events()  # what applies at this step decides whether it needs a command
        if (
            self.t_ns < self.end_ns
            and self._in_stage2()
            and self.fallback_lane is None
            and self.t_ns not in self.commands
        ):
            return f"control command on /av_lc/control for t = {self.t_ns / 1e9:.2f} s"
        for other in self.others:
            if self.t_ns < self.end_ns and self._other_in_stage2(other) and self.t_ns not in other.commands:
                return (
                    f"control command on /av_lc/control for vehicle {other.vehicle_id} at t = {self.t_ns / 1e9:.2f} s"
                )
        return None

    @property
    def end_ns(self) -> int:
        """When the run ends: AV_LC's end, or a further lane changer's, whichever is last."""
        return max([self.stop_ns, *(other.stop_ns for other in self.others)])

    def _other_in_stage2(self, other: LaneChanger) -> bool:
        return not other.arrived and self.sim.in_stage2(messages.seconds_from_ns(self.t_ns), other.index)

    def _arrivals(self) -> None:
        """A further lane changer at its t_end arrives: SUMO's IDM drives it from this step on."""
        for other in self.others:
            if (
                self._other_in_stage2(other)
                and self.t_ns >= messages.ns_from_seconds(other.plan.t_end)
                and self._settled(other.vehicle, self.lane_width)
            ):
                self.sim.finish_lane_change(self.lane_width, other.index)
                other.arrived, other.vehicle = True, None
                other.commands.clear()

    def timed_out(self, now: float) -> None:
        """Raise MissingInputError when what this step waits for has not come within step_timeout
        of the first call for it; `now` is any monotonic clock in seconds."""
        what = self.waiting_for()
        if what is None:
            self._waiting_since = None
            return
        if self._waiting_since is None or self._waiting_since[0] != what:
            self._waiting_since = (what, now)
        elif self.timing.watchdog > 0 and now - self._waiting_since[1] > self.timing.watchdog and self._watchdog():
            self._waiting_since = None
        elif now - self._waiting_since[1] > self.timing.step_timeout:
            raise MissingInputError(f"no {what} within {self.timing.step_timeout:g} s")

    def _watchdog(self) -> bool:
        """Go on without what this step waits for (module docstring); False where the watchdog does
        not cover it (a further lane changer's command: the step timeout then ends the run)."""
        t, late = self.t_ns / 1e9, f"within the {self.timing.watchdog:g} s watchdog"
        if self.request_id is not None and self.plan is None:
            self.rsu_silent, self.request_id = True, None
            self._event(f"t = {t:.2f} s: no plan {late}: the RSU is silent; AV_LC keeps its lane and asks no more")
        elif self.replan is not None and self.t_ns >= self.replan[1] and self.replan_answer is None:
            self.rsu_silent = True
            self._event(f"t = {t:.2f} s: no replan answer {late}: the RSU is silent; no more replans")
        elif any(o.request_id is not None and o.plan is None for o in self.others):
            self.rsu_silent = True
            for other in self.others:
                if other.request_id is not None and other.plan is None:
                    other.request_id = None
            self._event(f"t = {t:.2f} s: no plan {late} for a further lane changer: the RSU is silent")
        elif self._in_stage2() and self.t_ns not in self.commands:
            self.tracker_silent = True
            traffic, ego = self._as_seen()
            clear = target_lane_clear(ego, traffic, self.lane_width, self.fallback.guard)
            y = self.vehicle[1] if self.vehicle is not None else 0.0
            self.fallback_lane = fallback_lane(y, self.lane_width, clear)
            where = "completes the lane change" if self.fallback_lane else "returns to its lane"
            self._event(f"t = {t:.2f} s: no command {late}: AV_LC drives itself and {where}")
        else:
            return False
        return True

    @property
    def _on_its_own(self) -> bool:
        """The watchdog has seen the RSU or the tracker silent: AV_LC asks for nothing more."""
        return self.rsu_silent or self.tracker_silent

    def _event(self, text: str) -> None:
        self.events.append(text)
        self.warn(f"watchdog: {text}")

    def _in_stage2(self) -> bool:
        return self.sim.in_stage2(messages.seconds_from_ns(self.t_ns))

    # ------------------------------------------------------------------ what arrives

    def on_plan(self, msg) -> None:
        problem = validation.plan_problem(msg)
        if problem is not None:
            self.rejections.reject(f"plan: {problem[0]}", problem[1])
        elif self.replan is not None and msg.request_id == self.replan[0]:
            if msg.vehicle_id != self.scene.ids[self.scene.av_lc]:
                self.rejections.reject("plan for another vehicle", f"vehicle {msg.vehicle_id}")
            elif self.replan_answer is None:
                self.replan_answer = msg
        elif (other := self._other_for(msg.request_id)) is not None:
            if msg.vehicle_id != other.vehicle_id:
                self.rejections.reject("plan for another vehicle", f"vehicle {msg.vehicle_id}")
            elif other.plan is None:
                other.plan = msg
                self._take_other(other, msg)
        elif self.request_id is None or msg.request_id != self.request_id:
            self.rejections.reject("plan for another request", f"request {msg.request_id}")
        elif msg.vehicle_id != self.scene.ids[self.scene.av_lc]:
            self.rejections.reject("plan for another vehicle", f"vehicle {msg.vehicle_id}")
        elif self.plan is None:
            self.plan = msg
            self._take(msg)

    def _take(self, plan) -> None:
        if plan.status == validation.PLAN_STATUS_OK:
            self.sim.schedule_lane_change(plan.t_start)
            self.stop_ns = messages.ns_from_seconds(plan.t_end + self.timing.tail)
            self.revision = plan.revision
            faults.arm(self.sim, self.config["fault"], plan.t_start)
            if self.timing.receding_interval > 0:  # replans from now on, every interval
                self.replan_ns = self.t_ns + messages.ns_from_seconds(self.timing.receding_interval)
            self.info(f"plan: t_start {plan.t_start:.1f} s, t_end {plan.t_end:.1f} s, v_end {plan.v_end:.1f} m/s")
        else:
            self.next_request_ns = self.t_ns + messages.ns_from_seconds(self.timing.replan_interval)
            self.warn(f"no feasible plan at t = {self.t_ns / 1e9:.1f} s: {plan.reason}; AV_LC keeps its lane")

    def _other_for(self, request_id: int) -> LaneChanger | None:
        return next((o for o in self.others if o.request_id is not None and o.request_id == request_id), None)

    def _take_other(self, other: LaneChanger, plan) -> None:
        if plan.status == validation.PLAN_STATUS_OK:
            self.sim.schedule_lane_change(plan.t_start, other.index)
            other.stop_ns = messages.ns_from_seconds(plan.t_end + self.timing.tail)
            self.info(
                f"vehicle {other.vehicle_id}'s plan: t_start {plan.t_start:.1f} s, t_end {plan.t_end:.1f} s, "
                f"v_end {plan.v_end:.1f} m/s"
            )
        else:
            other.next_request_ns = self.t_ns + messages.ns_from_seconds(self.timing.replan_interval)
            self.warn(f"no feasible plan for vehicle {other.vehicle_id} at t = {self.t_ns / 1e9:.1f} s: {plan.reason}")

    def on_command(self, msg) -> None:
        problem = validation.command_problem(msg)
        t_ns = messages.ns_from_stamp(msg.header.stamp)
        if problem is not None:
            self.rejections.reject(f"command: {problem[0]}", problem[1])
        elif self.scene is None or (commands := self._commands_of(msg.vehicle_id)) is None:
            self.rejections.reject("command for another vehicle", f"vehicle {msg.vehicle_id}")
        elif t_ns < self.t_ns or len(commands) >= MAX_COMMANDS_WAITING:
            self.rejections.reject("command for a past or far step", f"stamp {t_ns} ns")
        else:
            commands[t_ns] = msg

    def _commands_of(self, vehicle_id: int) -> dict | None:
        """The commands waiting for the lane changer `vehicle_id`; None: not a lane changer."""
        if vehicle_id == self.scene.ids[self.scene.av_lc]:
            return self.commands
        return next((o.commands for o in self.others if o.vehicle_id == vehicle_id), None)

    # ------------------------------------------------------------------ stepping

    def advance(self) -> bool:
        """Take this step (its inputs are there); False when the run is over instead."""
        if self.waiting_for() is not None:
            raise RuntimeError(f"advance() while waiting for the {self.waiting_for()}")
        if self.sim is None:
            self.warm.advance()
            self._enter_at_t0()
        else:
            self._receding_events()
            self._fallback_settles()
            if self.t_ns >= self.end_ns:
                return False
            if self.others:
                self.sim.advance(self._av_lc_motion(), {o.index: self._other_motion(o) for o in self.others})
            else:
                self.sim.advance(self._av_lc_motion())
        self.steps += 1
        self.t_ns += self.dt_ns
        return True

    def _receding_events(self) -> None:
        """Before this step, in vehicle_sim.replan_events' order (the offline loop's too): a replan's
        answer that applies now, then AV_LC's arrival (car following from t_end) or the end of a return."""
        if (
            self.replan is not None
            and self.t_ns >= self.replan[1]
            and (self.replan_answer is not None or self.rsu_silent)
        ):
            answer, self.replan, self.replan_answer = self.replan_answer, None, None
            t = messages.seconds_from_ns(self.t_ns)
            if answer is None:  # the RSU went silent (the watchdog): the active plan is driven on
                pass
            elif answer.status == validation.PLAN_STATUS_CANCELLED:
                if self.plan is not None and apply_decision(self.sim, t, None):
                    self.info(f"t = {t:.1f} s: lane change cancelled ({answer.reason})")
                self.plan = None
                self.stop_ns = max(self.stop_ns, self.t_ns + messages.ns_from_seconds(self.timing.infeasible_hold))
            elif answer.revision != self.revision:
                self.plan, self.revision = answer, answer.revision
                apply_decision(self.sim, t, answer.t_start)
                self.abort_end_ns = (
                    messages.ns_from_seconds(answer.t_end) if answer.status == validation.PLAN_STATUS_ABORTED else None
                )
                self.stop_ns = messages.ns_from_seconds(answer.t_end + self.timing.tail)
                self.info(f"t = {t:.1f} s: revision {answer.revision} ({answer.action}), t_end {answer.t_end:.1f} s")
        if self.replan_ns is None or self.plan is None or self.fallback_lane is not None:  # the fallback ends it
            return
        end_reached = self.t_ns >= messages.ns_from_seconds(self.plan.t_end)
        aborting, t = self.abort_end_ns is not None, messages.seconds_from_ns(self.t_ns)
        settled = partial(self._settled, self.vehicle)
        if settle_lane_change(self.sim, t, end_reached, aborting, settled, self.lane_width) == RETURNED:
            self.vehicle, self.abort_end_ns, self.plan = None, None, None

    def _settled(self, vehicle: np.ndarray | None, centre: float) -> bool:
        """A tracked plant has reached the lane centred at `centre` (vehicle_sim.road.settled_in_lane)."""
        return vehicle is not None and settled_in_lane(vehicle[1], vehicle[2], centre, self.config["lane_change"])

    def _av_lc_motion(self):
        """AV_LC's (x, y, v, a) at the end of this step from the command (or its own fallback's),
        in stage 2; else None."""
        if not self._in_stage2():
            return None
        if self.vehicle is None:
            self.vehicle = self._plant_at(self.scene.av_lc)
        if self.fallback_lane is not None:
            self.vehicle, motion = self._drive_itself(self.vehicle)
        else:
            self.vehicle, motion = self._drive(self.vehicle, self.commands)
        return motion

    def _drive_itself(self, vehicle: np.ndarray):
        """The plant one step on by the car's own fallback (vehicle_sim.fallback) on this step's state."""
        traffic, ego = self._as_seen()
        accel, steer = fallback_command(ego, traffic, self.fallback_lane, self.lane_width, self.timing.wheelbase,
                                        self.fallback)  # fmt: skip
        self.commands.clear()  # a late command from a tracker that comes back is not taken any more
        return self._step_plant(vehicle, accel, steer)

    def _as_seen(self):
        """(lc_ros.messages.Vehicles, AV_LC's index): this step's state as the published TrafficState
        shows it, what the tracker sees (front bumpers from centres, to the bit)."""
        traffic = messages.vehicles_from_cdr(messages.traffic_state_cdr(self.t_ns, self._scene_columns()))
        return traffic, traffic.index_of(int(self.scene.ids[self.scene.av_lc]))

    def _fallback_settles(self) -> None:
        """AV_LC driving itself has settled in the lane it went to: its car-following model takes it
        there (the target lane: arrived; its own: the lane change aborted)."""
        if self.fallback_lane is None or not self._in_stage2() or not self._settled(self.vehicle, self.fallback_lane):
            return
        t = messages.seconds_from_ns(self.t_ns)
        if self.fallback_lane > 0:
            self.sim.finish_lane_change(self.lane_width)
            self._event(f"t = {t:.2f} s: AV_LC settled in the target lane; car following there")
        else:
            self.sim.end_lane_change()
            self._event(f"t = {t:.2f} s: AV_LC settled back in its lane; car following there")
        self.vehicle, self.fallback_lane, self.replan_ns = None, None, None

    def _other_motion(self, other: LaneChanger):
        """A further lane changer's (x, y, v, a) at the end of this step, in its stage 2; else None."""
        if not self._other_in_stage2(other):
            return None
        if other.vehicle is None:
            other.vehicle = self._plant_at(other.index)
        other.vehicle, motion = self._drive(other.vehicle, other.commands)
        return motion

    def _plant_at(self, index: int) -> np.ndarray:
        """The bicycle plant where the engine has the vehicle (in its lane, straight) at t_start."""
        return np.array([self.sim.state.x[index], 0.0, 0.0, self.sim.state.v[index]])

    def _drive(self, vehicle: np.ndarray, commands: dict):
        """The plant one step on by this step's command: its new state and (x, y, v, a)."""
        command = commands.pop(self.t_ns)
        for stale in [stamp for stamp in commands if stamp < self.t_ns]:
            del commands[stale]
        return self._step_plant(vehicle, command.acceleration, command.steering_angle)

    def _step_plant(self, vehicle: np.ndarray, accel: float, steer: float):
        """The bicycle plant one step on: its new state and the engine's (x, y, v, a)."""
        vehicle = bicycle.step(vehicle, accel, steer, self.timing.wheelbase, self.config["dt"])
        return vehicle, (vehicle[0], vehicle[1], vehicle[3] * math.cos(vehicle[2]), accel)

    def close(self) -> None:
        if self.sim is not None:
            close_simulator(self.sim)

    @property
    def collisions(self) -> list:
        return self.sim.collisions if self.sim is not None else []  # none: stopped before t0

    @property
    def braking(self) -> list:
        return self.sim.braking.events if self.sim is not None else []

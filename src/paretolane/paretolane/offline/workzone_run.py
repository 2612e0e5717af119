"""One run of the work-zone bottleneck on SUMO (libsumo, in this process), one arm, no ROS.

Arms: `sumo` (AVs merge by SUMO's lane-change model, strategic changes only, as the HVs' model
leaves an ending lane), `sumo-zipper` (the same, with lane 0 ending at SUMO's zipper junction
at the taper: the field's late merge, the zone one lane narrower), `human` (the same arrivals,
every vehicle an HV: the reference without automation), `leftmost` and `pareto` (AVs on the
closing lane merge on the RSU's plan: the plan-once RSU service,
`rsu_planner.service.PlannerService`, with the baseline's leftmost or the paper's
tangent-circle selection). In the RSU arms an AV on lane 0 keeps its lane (SUMO's lane changes
off for it) and asks the RSU from `coordination.distance` before the closure, again every
`retry_interval` without a plan; the RSU sees the closure as a stopped vehicle at its start. An
OK plan is driven as planned: SUMO's IDM until t_start, then the quintics set every step
(moveToXY, SUMO's speed logic off), the longitudinal one re-anchored at t_start to where SUMO's
IDM brought the vehicle (same duration, distance and v_end); SUMO's IDM again from t_end. A
plan given up (stopped in its lane without room to cross) is reported to the RSU (a cancel
request), which drops its commitment. An AV still without a plan `fallback_distance` before the
closure merges by SUMO's model (counted; the cooperative arms: `cooperative.fallback_distance`).
`capacity` is no arm but the reference C1: the capacity road (the zone's open lanes, no
closure) at saturated demand, SUMO driving everyone. Measured: the discharge rate at the
detector, travel time and delay per vehicle (its delay counts its wait to enter the road, as
SUMO's tripinfo departDelay; both of the vehicles that arrived in the measured window and left
the road), stops, CO2 and fuel per vehicle (SUMO's emission model, its default class), every
vehicle's minimum time to collision, SUMO's collisions, and the RSU's requests, answers and
latencies.
"""

from __future__ import annotations

import math
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from mpc_tracker.path_follower import PathFollower, guarded_accel, heading_angle, poly
from mpc_tracker.settings import load_mpc_settings
from vehicle_sim.car_following import IdmParams
from vehicle_sim.onboard_guard import GuardSettings
from vehicle_sim.road import ORIGIN_LANE, RAMP_LANE, ROLE_AV, ROLE_AV_LC, ROLE_HV, ROLE_OBSTACLE, TARGET_LANE
from vehicle_sim.sumo_backend import (
    ACCELERATION,
    ANGLE,
    CO2_EMISSION,
    DEFAULT_SPEED_MODE,
    FUEL_CONSUMPTION,
    LANE_CHANGE_OFF,
    LANE_CHANGE_ON_REQUEST,
    LANE_CHANGE_STRATEGIC,
    LANE_INDEX,
    POSITION,
    ROAD_ID,
    SPEED,
    SPEED_MODE_OFF,
    braking_bound,
    sumo_running,
)
from vehicle_sim.workzone_scenario import ZONE_EDGE

from paretolane.config.workzone_rsu import MERGE_ORDERS, RULES, rsu_settings
from vehicle_sim import workzone_scenario

ARMS = ("sumo", "sumo-zipper", "human", "leftmost", "pareto", "cooperative", "cooperative-fifo")
CAPACITY = "capacity"  # the reference run: saturated demand on the capacity road
LAYOUTS = {"sumo-zipper": workzone_scenario.ZIPPER, CAPACITY: workzone_scenario.CAPACITY}
LANE_OF_SUMO = {0: ORIGIN_LANE, 1: TARGET_LANE, 2: RAMP_LANE}  # SUMO lane -> this project's (2: not planned on)
OBSTACLE_ID = 999_999  # the closure as the planner sees it
STOPPED = 0.1  # m/s: below it a vehicle is stopped
TTC_CRITICAL = 1.5  # s: a TTC below it counts as critical (a common threshold)


def braking_against_prediction(pairs: list[tuple[float, float]]) -> dict:
    """How much harder the followers braked than the RSU predicted for them, over (predicted, realised)
    hardest-acceleration pairs (m/s^2): their number, the mean and p95 excess (realised below
    predicted: positive) and the share more than 1 m/s^2 harder than predicted."""
    if not pairs:
        return {"braking_pairs": 0, "braking_excess_mean_ms2": math.nan, "braking_excess_p95_ms2": math.nan,
                "braking_beyond_1ms2_share": math.nan}  # fmt: skip
    excess = np.array([predicted - realised for predicted, realised in pairs])
    return {
        "braking_pairs": len(pairs),
        "braking_excess_mean_ms2": float(excess.mean()),
        "braking_excess_p95_ms2": float(np.percentile(excess, 95)),
        "braking_beyond_1ms2_share": float(np.mean(excess > 1.0)),
    }


def blocking_cause(state: int) -> str:
    """What SUMO's lane-change state (its LCA_* bits, toward the left) says keeps a vehicle from changing."""
    import traci.constants as tc

    causes = [name for bit, name in ((tc.LCA_BLOCKED_BY_LEFT_LEADER, "leader"), (tc.LCA_BLOCKED_BY_LEFT_FOLLOWER,
              "follower"), (tc.LCA_OVERLAPPING, "overlapping"), (tc.LCA_INSUFFICIENT_SPACE, "space"),
              (tc.LCA_INSUFFICIENT_SPEED, "speed")) if state & bit]  # fmt: skip
    return "+".join(causes) or "none"


@dataclass
class RsuLog:
    requests: int = 0
    answers: dict[str, int] = field(default_factory=dict)
    merged: int = 0  # plans driven to their end
    cancelled: int = 0  # plans given up: stopped in its own lane without room to cross
    cancels_confirmed: int = 0  # given-up plans the RSU confirmed dropping (its CANCELLED answers)
    fallbacks: int = 0
    plan_times: list[float] = field(default_factory=list)
    queue_delays: list[float] = field(default_factory=list)
    reasons: dict[str, int] = field(default_factory=dict)
    advice: dict[str, int] = field(default_factory=dict)  # cooperative: gap advice by status (merge_advice)
    held: int = 0  # cooperative, zipper order: pending requests held for a later batch (merge_order)
    blocked: dict[str, int] = field(default_factory=dict)  # cooperative: given-up plans by what SUMO said blocked them
    # per OK plan and listed follower: (predicted, realised) hardest acceleration (m/s^2) from t0 to t_end + grace
    follower_braking: list[tuple[float, float]] = field(default_factory=list)


def run_workzone(
    config: dict,
    drivers: dict,
    arm: str,
    seed: int,
    folder: Path | None = None,
    samples=True,
    planner_overrides=(),
    rsu=None,
) -> dict:
    """The arm's run of the work zone `config` (workzone_scenario.load_workzone) with SUMO seed `seed`:
    its figures, and (with `samples`) the heatmap's samples; `planner_overrides` after the work zone's.
    `rsu`: how the RSU arms reach the RSU (rsu_planner.in_process.InProcessRsu's three calls; None: one here)."""
    if arm not in (*ARMS, CAPACITY):
        raise ConfigError(f"arm {arm!r}: allowed {', '.join((*ARMS, CAPACITY))}")
    import libsumo as traci

    if sumo_running():
        raise ConfigError("a SUMO run is already open in this process (libsumo runs one)")
    own = folder is None
    folder = Path(tempfile.mkdtemp(prefix="paretolane-workzone-")) if own else Path(folder)
    try:
        capacity = arm == CAPACITY
        network = workzone_scenario.build_network(config, folder, LAYOUTS.get(arm, workzone_scenario.CLOSED))
        sumo_types = arm not in RULES or arm in MERGE_ORDERS  # the AVs' vType as SUMO's arm has it
        routes = workzone_scenario.write_routes(
            config, drivers, folder, sumo_types, seed, humans_only=arm == "human", capacity=capacity
        )
        sim = config["simulation"]
        command = [
            "sumo", "-n", str(network), "-r", str(routes), "--step-length", f"{sim['dt']:g}", "--seed", str(seed),
            "--step-method.ballistic", "true", "--collision.action", "warn", "--collision.mingap-factor", "0",
            "--no-step-log", "true", "--time-to-teleport", "-1", "--no-warnings", "true",
            "--default.action-step-length", f"{sim['dt']:g}",
        ]  # fmt: skip
        if sim["lateral_resolution"] > 0:
            command += ["--lateral-resolution", f"{sim['lateral_resolution']:g}"]
        elif sim["lane_change_duration"] > 0:
            command += ["--lanechange.duration", f"{sim['lane_change_duration']:g}"]
        traci.start(command)
        try:
            return _Run(traci, config, drivers, arm, samples, list(planner_overrides), rsu).run()
        finally:
            traci.close()
    finally:
        if own:
            import shutil

            shutil.rmtree(folder, ignore_errors=True)


class _Run:
    def __init__(self, traci, config, drivers, arm, samples, planner_overrides, rsu=None):
        self.traci, self.config, self.arm, self.keep_samples = traci, config, arm, samples
        self.cooperative = arm in MERGE_ORDERS
        self.av_speed = drivers["av"]["desired_speed"]
        av = drivers["av"]
        self.idm = IdmParams(av["max_accel"], av["desired_speed"], av["comfort_decel"], av["time_headway"],
                             av["jam_distance"], av["s1"], av["delta"])  # fmt: skip
        self.emergency_decel = av["emergency_decel"]
        self.sim, self.coord = config["simulation"], config["coordination"]
        self.guard = replace(GuardSettings.of(load_mpc_settings()), step=self.sim["dt"])  # the onboard layer
        self.start, self.end = config["closure"]["start"], config["closure"]["start"] + config["closure"]["length"]
        self.detector = self.end + config["detector_offset"]
        self.width = config["road"]["lane_width"]
        self.edges = workzone_scenario.edges(config)
        self.number: dict[str, int] = {}
        self.vehicle_of: dict[int, str] = {}  # number -> SUMO id (the inverse of `number`)
        self.kind: dict[str, str] = {}
        self.size: dict[str, tuple[float, float]] = {}  # length, width (m)
        self.depart: dict[str, float] = {}
        self.entry_wait: dict[str, float] = {}  # s between its arrival and its insertion (SUMO's departDelay)
        self.travel: dict[str, float] = {}
        self.stops: dict[str, int] = {}
        self.moving: dict[str, bool] = {}
        self.min_ttc: dict[str, float] = {}
        self.hardest_braking = 0.0  # m/s^2, the most negative acceleration of any vehicle in any step
        self.co2: dict[str, float] = {}  # mg emitted so far
        self.fuel: dict[str, float] = {}  # mg burnt so far
        self.last_x: dict[str, float] = {}
        self.crossings: list[float] = []
        self.collisions: set[tuple[str, str]] = set()
        self.samples: list[tuple[float, int, float, float, int]] = []
        self.log = RsuLog()
        self.rsu = self._rsu(drivers, planner_overrides, rsu) if arm in RULES else None
        self.clock_t = -math.inf  # the stamp of the last state the RSU was given (s)
        self.planned: dict[str, object] = {}  # OK plans before their t_start (LaneChangePlan)
        self.executing: dict[str, PathFollower] = {}
        self.changing: dict[str, object] = {}  # cooperative: plans whose lane change SUMO drives (LaneChangePlan)
        self.zone_entered: set[str] = set()  # cooperative: AVs whose lane changes the RSU now decides
        self.av_decel = av["comfort_decel"]  # m/s^2: the AVs' SUMO decel (their vType's)
        self.assertive = config["cooperative"]["assertive"]  # SUMO's lcAssertive for a changer on a plan
        self.decel_set: dict[str, float] = {}  # cooperative: a changer's decel as last set (braking_bound)
        self.results: dict = {}
        # a planned changer -> (until when, each follower -> [predicted, realised hardest acceleration])
        self.watched: dict[str, tuple[float, dict[str, list[float]]]] = {}
        self.next_request: dict[str, float] = {}
        self.fallen_back: set[str] = set()
        self.y0 = None
        self.request_counter = 0

    def _rsu(self, drivers, planner_overrides, rsu):
        """The RSU link (`rsu`, or one in this process); the planner settings the vehicles drive by."""
        from rsu_planner.in_process import InProcessRsu

        scenario, self.settings = rsu_settings(self.config, drivers, self.arm, planner_overrides)
        return rsu if rsu is not None else InProcessRsu(scenario, self.settings)

    # ------------------------------------------------------------------ the loop

    def run(self) -> dict:
        traci, dt = self.traci, self.sim["dt"]
        steps = round(self.sim["duration"] / dt)
        every = max(round(self.sim["sample_interval"] / dt), 1)
        for k in range(steps):
            t_next = (k + 1) * dt
            if self.rsu is not None:
                self._drive_plans(t_next)
            traci.simulationStep()
            t = traci.simulation.getTime()
            for vid in traci.simulation.getDepartedIDList():
                self._departed(vid, t)
            for vid in traci.simulation.getArrivedIDList():
                self.travel[vid] = t - self.depart.get(vid, t)
            results = self.results = traci.vehicle.getAllSubscriptionResults()
            if self.y0 is None and results:
                self.y0 = self._lane_zero_y()
            self._measure(t, results, sample=(k + 1) % every == 0)
            self._watch_followers(t, results)
            for collision in traci.simulation.getCollisions():
                self.collisions.add((collision.collider, collision.victim))
            if self.rsu is not None:
                self._coordinate(t, results)
        return self._figures()

    def _lane_zero_y(self) -> float:
        shape = self.traci.lane.getShape(f"{self.edges[0][0]}_0")
        return float(shape[0][1])

    def _departed(self, vid: str, t: float) -> None:
        traci = self.traci
        self.number[vid] = len(self.number) + 1
        self.vehicle_of[self.number[vid]] = vid
        self.kind[vid] = "av" if traci.vehicle.getTypeID(vid) == "av" else "hv"
        self.depart[vid] = t
        self.entry_wait[vid] = traci.vehicle.getDepartDelay(vid)  # queued at the entry: part of its delay
        self.size[vid] = (traci.vehicle.getLength(vid), traci.vehicle.getWidth(vid))
        self.stops[vid], self.moving[vid], self.min_ttc[vid] = 0, True, math.inf
        self.co2[vid] = self.fuel[vid] = 0.0
        variables = (POSITION, SPEED, ACCELERATION, ANGLE, LANE_INDEX, CO2_EMISSION, FUEL_CONSUMPTION, ROAD_ID)
        traci.vehicle.subscribe(vid, variables)
        if self.rsu is not None and self.kind[vid] == "av" and not self.cooperative:
            traci.vehicle.setLaneChangeMode(vid, LANE_CHANGE_OFF)  # (cooperative: no lock before the zone)

    def _measure(self, t: float, results: dict, sample: bool) -> None:
        ids = list(results)
        if not ids:
            return
        x = np.array([results[v][POSITION][0] for v in ids])
        speed = np.array([results[v][SPEED] for v in ids])
        self.hardest_braking = min(self.hardest_braking, min(results[v][ACCELERATION] for v in ids))
        # the lanes as on the closed road: the zipper road's zone has no lane 0, its lane j is lane j + 1
        narrowed = self.arm == "sumo-zipper"
        lane = np.array([results[v][LANE_INDEX] + (narrowed and results[v][ROAD_ID] == ZONE_EDGE) for v in ids])
        length = np.array([self.size[v][0] for v in ids])
        measuring = t >= self.sim["warmup"]
        dt = self.sim["dt"]
        for j, vid in enumerate(ids):
            self.co2[vid] += results[vid][CO2_EMISSION] * dt
            self.fuel[vid] += results[vid][FUEL_CONSUMPTION] * dt
            before = self.last_x.get(vid)
            if measuring and before is not None and before < self.detector <= x[j]:
                self.crossings.append(t)
            self.last_x[vid] = x[j]
            if self.moving[vid] and speed[j] < STOPPED:
                self.stops[vid] += 1
            self.moving[vid] = speed[j] >= STOPPED
        for value in np.unique(lane):  # time to collision with the vehicle ahead in the same lane
            on = np.flatnonzero(lane == value)
            order = on[np.argsort(x[on])]
            follower, leader = order[:-1], order[1:]
            gap = x[leader] - length[leader] - x[follower]
            closing = speed[follower] - speed[leader]
            ttc = np.where((closing > 0) & (gap > 0), gap / np.where(closing > 0, closing, 1.0), np.inf)
            for j, value_ttc in zip(follower, ttc, strict=True):
                if value_ttc < self.min_ttc[ids[j]]:
                    self.min_ttc[ids[j]] = float(value_ttc)
        if sample and self.keep_samples:
            self.samples += [(t, self.number[v], x[j], speed[j], int(lane[j])) for j, v in enumerate(ids)]

    # ------------------------------------------------------------------ the RSU

    def _coordinate(self, t: float, results: dict) -> None:
        """AVs on lane 0 in the coordination zone ask; answers start plans; late ones fall back."""
        traci, coord = self.traci, self.coord
        asking = []
        distance = self.config["cooperative"]["distance"] if self.cooperative else coord["distance"]
        for vid, values in results.items():
            busy = vid in self.executing or vid in self.planned or vid in self.changing or vid in self.fallen_back
            if self.kind[vid] != "av" or values[LANE_INDEX] != 0 or busy:
                continue
            x = values[POSITION][0]
            if not (self.start - distance <= x <= self.start):
                continue
            if self.cooperative and vid not in self.zone_entered:  # from here the RSU decides its change
                self.zone_entered.add(vid)
                traci.vehicle.setLaneChangeMode(vid, LANE_CHANGE_ON_REQUEST)
            if x >= self.start - (self.config["cooperative"] if self.cooperative else coord)["fallback_distance"]:
                self.fallen_back.add(vid)
                self.log.fallbacks += 1
                traci.vehicle.setLaneChangeMode(vid, LANE_CHANGE_STRATEGIC)
                continue
            if t >= self.next_request.get(vid, -math.inf) - 1e-9:
                asking.append(vid)
        if self.cooperative and self._between_batches(t):
            asking = []
        from rsu_planner.plan_message import status_names

        from lc_msgs.msg import LaneChangePlan, LaneChangeRequest
        from lc_ros import messages

        t_ns = messages.ns_from_seconds(t)
        if not asking:
            # the RSU's clock kept current, as a node's is by every state: a request is refused
            # when its t0 is more than requests.horizon past the newest state the RSU has seen
            if self.rsu.wants_every_state or t - self.clock_t >= 0.5 * self.settings["requests"]["horizon"]:
                self.rsu.state(self._state_bytes(t_ns, results, set()))
                self.clock_t = t
            return
        requests = []
        for vid in asking:
            self.request_counter += 1
            self.log.requests += 1
            requests.append(LaneChangeRequest(
                request_id=self.request_counter, vehicle_id=self.number[vid], target_lane=TARGET_LANE, t0=t
            ))  # fmt: skip
            requests[-1].header.stamp = messages.stamp(t_ns)
        answers, advice = self.rsu.exchange(requests, self._state_bytes(t_ns, results, set(asking)))
        self.clock_t = t
        names = status_names()
        by_number = {self.number[v]: v for v in asking}
        for answer in answers:
            plan = answer.plan
            status = names.get(plan.status, str(plan.status))
            self.log.answers[status] = self.log.answers.get(status, 0) + 1
            vid = by_number.get(plan.vehicle_id)
            if vid is None:  # an answer to no request of this batch: counted, never acted on (issue #34's note)
                key = "answer to a vehicle not asking in this batch"
                self.log.reasons[key] = self.log.reasons.get(key, 0) + 1
                continue
            if plan.status == LaneChangePlan.STATUS_HELD:  # merge order: its slot is further back, asks next batch
                self.log.held += 1
                continue
            self.log.plan_times.append(answer.plan_time)
            self.log.queue_delays.append(answer.queue_delay)
            if plan.status == LaneChangePlan.STATUS_OK:
                self.planned[vid] = plan
                self._watch(vid, answer)
            else:
                key = plan.reason.split(";")[0][:80]
                self.log.reasons[key] = self.log.reasons.get(key, 0) + 1
                self.next_request[vid] = t + coord["retry_interval"]
        for one in advice:
            self._advise(one, t)

    def _between_batches(self, t: float) -> bool:
        """Cooperative: the AVs ask every `batch_interval`, the RSU sequencing each batch together."""
        dt = self.sim["dt"]
        return bool(round(t / dt) % max(round(self.config["cooperative"]["batch_interval"] / dt), 1))

    def _watch(self, vid: str, answer) -> None:
        """From the plan's t0 to t_end + grace, each listed follower's hardest acceleration, beside the one
        the RSU predicted for it (a vehicle that is not in SUMO, e.g. an empty lane's stand-in, is not)."""
        from rsu_planner.evaluation import predicted_braking

        if answer.state is None:  # (an answer over the graph: the RSU's prediction is not sent)
            return
        predicted = predicted_braking(answer.state, answer.result.selected.decisions)
        followers = {self.vehicle_of[n]: [a, math.inf] for n, a in predicted.items() if n in self.vehicle_of}
        self.watched[vid] = (answer.plan.t_end + self.config["cooperative"]["grace"], followers)

    def _watch_followers(self, t: float, results: dict) -> None:
        for vid in list(self.watched):
            until, followers = self.watched[vid]
            for other, pair in followers.items():
                if other in results:
                    pair[1] = min(pair[1], results[other][ACCELERATION])
            if t >= until - 1e-9:
                del self.watched[vid]
                self.log.follower_braking += [(p, r) for p, r in followers.values() if math.isfinite(r)]

    def _advise(self, one, t: float) -> None:
        """Cooperative: the RSU's gap advice (rsu_planner.merge_coordinator) to the AV that becomes an OK
        plan's follower, applied as SUMO's openGap toward the changer until the advice's end."""
        from rsu_planner.merge_advice import INVITE

        advice = one.advice
        self.log.advice[advice.status] = self.log.advice.get(advice.status, 0) + 1
        vehicle, changer = self.vehicle_of.get(advice.vehicle), self.vehicle_of.get(advice.changer)
        if advice.status == INVITE and vehicle in self.results and changer in self.results:
            rate = self.config["cooperative"]["change_rate"]
            self.traci.vehicle.openGap(vehicle, advice.time_headway, advice.space_headway, advice.until - t, rate,
                                       advice.max_decel, changer)  # fmt: skip

    def _drive_by_sumo(self, t_next: float) -> None:
        """Cooperative: from t_start SUMO's own lane change moves the AV over (its followers see it in both
        lanes), at the plan's speed bounded by the onboard safety layer (vehicle_sim.onboard_guard: the safe speed
        toward every vehicle ahead in a lane its body occupies and the closure, to 9 m/s^2) and SUMO's safe
        speed, every step's braking bounded at the layer's emergency deceleration (braking_bound); done
        once in lane 1; given up (reported) when still in lane 0 `grace` after t_end."""
        traci, grace = self.traci, self.config["cooperative"]["grace"]
        for vid in [v for v, plan in self.planned.items() if t_next > plan.t_start + 1e-9]:
            plan = self.planned.pop(vid)
            if vid in self.results:
                self.changing[vid] = plan
                traci.vehicle.setSpeedMode(vid, DEFAULT_SPEED_MODE)
                self._set_assertive(vid, self.assertive)
                traci.vehicle.changeLane(vid, 1, plan.t_end - plan.t_start + grace)
        for vid in list(self.changing):
            plan = self.changing[vid]
            if vid not in self.results:  # (left the network)
                del self.changing[vid]
                continue
            if self.results[vid][LANE_INDEX] == 1:  # over: SUMO drives it on, strategic changes only
                traci.vehicle.setLaneChangeMode(vid, LANE_CHANGE_STRATEGIC)
                self._hand_back(vid, self.changing, t_next, merged=True)
            elif t_next > plan.t_end + grace:
                cause = blocking_cause(traci.vehicle.getLaneChangeState(vid, 1)[1])
                self.log.blocked[cause] = self.log.blocked.get(cause, 0) + 1
                self._hand_back(vid, self.changing, t_next, merged=False)
            else:
                tau = min(t_next, plan.t_end) - plan.t_start
                speed = self._guarded_speed(vid, max(poly(plan.x_coeffs, tau, 1), 0.0))
                bound = braking_bound(self.results[vid][SPEED], speed, self.sim["dt"], self.av_decel,
                                      self.guard.emergency_decel)  # fmt: skip
                if bound != self.decel_set.get(vid, self.av_decel):  # (set on a change only)
                    traci.vehicle.setDecel(vid, bound)
                    self.decel_set[vid] = bound
                traci.vehicle.setSpeed(vid, speed)

    def _set_assertive(self, vid: str, value: float) -> None:
        """SUMO's lcAssertive for `vid` (LC2013 divides the gaps it requires by it; 1: its type's default)."""
        if self.assertive != 1.0:  # (at SUMO's default nothing is set, nothing restored)
            self.traci.vehicle.setParameter(vid, "laneChangeModel.lcAssertive", f"{value:g}")

    def _guarded_speed(self, vid: str, wanted: float) -> float:
        """The speed `wanted` for the next step through the onboard safety layer (path_follower.guarded_accel),
        toward everyone ahead in a lane the vehicle's body occupies and the closure."""
        dt, results = self.sim["dt"], self.results
        order = [vid, *(other for other in results if other != vid)]
        rows = [(results[v][POSITION][0], results[v][POSITION][1] - self.y0, results[v][SPEED], *self.size[v])
                for v in order]  # fmt: skip
        headings = [math.radians(90.0 - results[v][ANGLE]) for v in order]
        v0 = results[vid][SPEED]
        closure = (self.start, self.coord["obstacle_length"])
        accel = guarded_accel((wanted - v0) / dt, rows, headings, closure, self.width, self.guard)
        return max(float(v0) + accel * dt, 0.0)

    def _report_cancel(self, vid: str, t: float) -> None:
        """A given-up plan is reported: the RSU drops its commitment (no later plan keeps clear of it)."""
        from rsu_planner.plan_message import status_names

        from lc_msgs.msg import LaneChangeRequest
        from lc_ros import messages

        self.request_counter += 1
        cancel = LaneChangeRequest(
            request_id=self.request_counter, vehicle_id=self.number[vid], target_lane=TARGET_LANE, t0=t, cancel=True
        )
        cancel.header.stamp = messages.stamp(messages.ns_from_seconds(t))
        for answer in self.rsu.cancel(cancel):
            self.log.cancels_confirmed += status_names().get(answer.plan.status) == "CANCELLED"

    def _state_bytes(self, t_ns: int, results: dict, asking: set[str]) -> bytes:
        """The TrafficState the RSU plans from: lanes 0 and 1 (and 2) as this project numbers them,
        the asking and executing AVs as lane changers, the closure as a stopped vehicle."""
        from lc_ros import messages

        rows = []
        for vid, values in results.items():
            x, y = values[POSITION]
            sumo_lane = values[LANE_INDEX]
            if sumo_lane == 0 and x > self.start:
                continue  # beyond the taper: not on the lane the AVs leave
            changer = vid in asking or vid in self.executing or vid in self.planned or vid in self.changing
            role = ROLE_AV_LC if changer else (ROLE_AV if self.kind[vid] == "av" else ROLE_HV)
            heading = math.radians(90.0 - values[ANGLE])
            rows.append((self.number[vid], LANE_OF_SUMO.get(sumo_lane, RAMP_LANE), role, x, y - self.y0, heading,
                         values[SPEED], values[ACCELERATION], *self.size[vid]))  # fmt: skip
        length = self.coord["obstacle_length"]
        rows.append((OBSTACLE_ID, ORIGIN_LANE, ROLE_OBSTACLE, self.start + length, 0.0, 0.0, 0.0, 0.0, length, 1.8))
        ids, lanes, roles, x, y, heading, v, a, lengths, widths = (np.array(col) for col in zip(*rows, strict=True))
        columns = messages.state_columns(ids, lanes, roles, x, y, heading, v, a, np.zeros(ids.size), lengths, widths)
        return messages.traffic_state_cdr(t_ns, columns)

    def _drive_plans(self, t_next: float) -> None:
        """Each AV past its plan's t_start, driven to the end of the coming step (PathFollower)."""
        if self.cooperative:
            return self._drive_by_sumo(t_next)
        traci, dt = self.traci, self.sim["dt"]
        for vid in [v for v, plan in self.planned.items() if t_next > plan.t_start + 1e-9]:
            plan = self.planned.pop(vid)
            if vid not in self.results:  # (left the network)
                continue
            values = self.results[vid]
            self.executing[vid] = PathFollower.from_plan(
                plan, values[POSITION][0], values[SPEED], values[ACCELERATION], self.idm,
                self.settings["constraints"]["a_max"], self.emergency_decel, self.guard,
            )  # fmt: skip
            traci.vehicle.setSpeedMode(vid, SPEED_MODE_OFF)
        if not self.executing:
            return
        everyone = {
            vid: (values[POSITION][0], values[POSITION][1] - self.y0, values[SPEED], *self.size[vid])
            for vid, values in self.results.items()
        }
        closure = (self.start, self.coord["obstacle_length"])
        for vid in list(self.executing):
            follower = self.executing[vid]
            others = [row for other, row in everyone.items() if other != vid]
            length, width = self.size[vid]
            follower.step(t_next, dt, others, width, length, self.width, closure)
            y, heading = follower.lateral()
            everyone[vid] = (follower.x, y, follower.v, length, width)  # where it is now, for those after it
            edge = next((name for name, a, b in self.edges if a <= follower.x < b), self.edges[-1][0])
            lane = 1 if y > 0.5 * self.width else 0  # (a hint: SUMO places it by its position)
            traci.vehicle.moveToXY(vid, edge, lane, follower.x, y + self.y0, heading_angle(heading), keepRoute=2)
            traci.vehicle.setSpeed(vid, follower.v)
            if follower.holding and follower.v < STOPPED and y + 0.5 * width <= 0.5 * self.width:
                # stopped in its own lane with no room to cross: the plan is given up (a cancel)
                self._hand_back(vid, self.executing, t_next, merged=False)
            elif follower.done:  # arrived: SUMO's IDM on its new lane
                self._hand_back(vid, self.executing, t_next, merged=True)

    def _hand_back(self, vid: str, driven: dict, t: float, merged: bool) -> None:
        """A plan's end: SUMO's own speed logic drives the vehicle again; merged, or given up (counted,
        reported to the RSU, asked again after retry_interval)."""
        if self.decel_set.pop(vid, self.av_decel) != self.av_decel:
            self.traci.vehicle.setDecel(vid, self.av_decel)
        if self.cooperative:
            self._set_assertive(vid, 1.0)  # (set at its t_start: every changer handed back here had it)
        self.traci.vehicle.setSpeedMode(vid, DEFAULT_SPEED_MODE)
        self.traci.vehicle.setSpeed(vid, -1)
        del driven[vid]
        if merged:
            self.log.merged += 1
            return
        self.log.cancelled += 1
        self._report_cancel(vid, t)
        self.next_request[vid] = t + self.coord["retry_interval"]

    # ------------------------------------------------------------------ figures

    def _figures(self) -> dict:
        sim, road = self.sim, self.config["road"]
        window = (sim["duration"] - sim["warmup"]) / 3600.0
        measured = [v for v in self.travel if self.depart[v] - self.entry_wait[v] >= sim["warmup"]]
        free = {kind: road["length"] / min(road["speed_limit"], speed) for kind, speed in
                (("hv", self.config["hv"]["max_speed"]), ("av", self.av_speed))}  # fmt: skip
        travel = np.array([self.travel[v] for v in measured]) if measured else np.array([np.nan])
        delays = [self.travel[v] + self.entry_wait[v] - free[self.kind[v]] for v in measured]
        delay = np.array(delays) if measured else np.array([np.nan])
        ttc = np.array([value for value in self.min_ttc.values() if math.isfinite(value)])
        log = self.log
        plan_ms = np.array(log.plan_times) * 1e3 if log.plan_times else np.array([np.nan])
        return {
            "arm": self.arm,
            "vehicles": len(self.number),
            "completed": len(measured),
            "discharge_veh_h": len(self.crossings) / window,
            "entered_veh_h": sum(sim["warmup"] <= t < sim["duration"] for t in self.depart.values()) / window,
            "travel_time_s": float(np.mean(travel)),
            "delay_s": float(np.mean(delay)),
            "stops_per_vehicle": float(np.mean([self.stops[v] for v in self.number])) if self.number else 0.0,
            "co2_g_per_vehicle": float(np.mean([self.co2[v] for v in measured])) * 1e-3 if measured else math.nan,
            "fuel_g_per_vehicle": float(np.mean([self.fuel[v] for v in measured])) * 1e-3 if measured else math.nan,
            "hardest_braking_ms2": self.hardest_braking,
            "min_ttc_p5_s": float(np.percentile(ttc, 5)) if ttc.size else math.inf,
            "min_ttc_p50_s": float(np.percentile(ttc, 50)) if ttc.size else math.inf,
            "ttc_critical_share": float(np.sum(ttc < TTC_CRITICAL) / max(len(self.min_ttc), 1)),
            "collisions": len(self.collisions),
            "rsu_requests": log.requests,
            "rsu_ok": log.answers.get("OK", 0),
            "rsu_infeasible": log.answers.get("INFEASIBLE", 0),
            "rsu_invalid": log.answers.get("INVALID_INPUT", 0),
            "rsu_merged": log.merged,
            "rsu_cancelled": log.cancelled,
            "rsu_cancels_confirmed": log.cancels_confirmed,
            "advice": dict(sorted(log.advice.items())),
            "rsu_held": log.held,
            "blocked": dict(sorted(log.blocked.items())),
            "rsu_fallbacks": log.fallbacks,
            "plan_p50_ms": float(np.percentile(plan_ms, 50)),
            "plan_p90_ms": float(np.percentile(plan_ms, 90)),
            **braking_against_prediction(log.follower_braking),
            "queue_delay_max_ms": float(max(log.queue_delays) * 1e3) if log.queue_delays else 0.0,
            "reasons": dict(sorted(log.reasons.items(), key=lambda item: -item[1])[:3]),
            "samples": self.samples,
        }

"""The node graph's lockstep in one process: what the graph must equal, message for message.

vehicle_sim's `Lockstep`, rsu_planner's `PlannerService` and mpc_tracker's `TrackerService`
(each node's decisions, without ROS) exchange the very messages the nodes exchange over DDS:
each step's TrafficState as its CDR bytes, the requests, the plans, the commands. Any scenario
the graph runs runs here, several lane changers on SUMO included; the tests hold the graph's
recording to it byte for byte.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from lc_ros.config_io import node_file_values
from mpc_tracker.node_parameters import NODE_PARAMETERS as TRACKER_PARAMETERS
from mpc_tracker.service import TrackerService
from rsu_planner.service import PlannerService
from vehicle_sim.fallback import FallbackSettings
from vehicle_sim.lockstep import REQUEST_COUNTER_BITS, Lockstep, MissingInputError, Timing
from vehicle_sim.node_parameters import NODE_PARAMETERS as SIMULATOR_PARAMETERS

from lc_ros import messages

REQUEST_PREFIX = 1 << REQUEST_COUNTER_BITS  # the nodes draw a random one; here it is fixed
WATCHDOG_MARGIN = 0.01  # s past the watchdog at which a silent node's input is given up
WATCHDOG_ROUNDS = 3  # inputs one step may give up in turn (a replan answer, then the command waiting for it)


@dataclass
class ServicesRun:
    """Every published TrafficState's CDR bytes by stamp, every plan and command, the events."""

    states: dict[int, bytes] = field(default_factory=dict)
    plans: list = field(default_factory=list)
    commands: list = field(default_factory=list)
    collisions: list = field(default_factory=list)
    braking: list = field(default_factory=list)
    events: list = field(default_factory=list)  # what the simulator's watchdog did (Lockstep.events)


def services_run(
    config: dict,
    drivers: dict,
    planner_settings: dict,
    mpc_settings: dict,
    timing_overrides: dict | None = None,
    silent: dict[str, float] | None = None,
) -> ServicesRun:
    """One run of the lockstep with the planner's and tracker's services, at the nodes' default
    parameters (`timing_overrides`: the simulator node's, e.g. receding_interval). `silent`: from
    which sim time (s) the "rsu" or the "tracker" says nothing more (a node gone): the simulator's
    watchdog then runs out, as it would on the graph after `watchdog` s of wall time."""
    values = {
        **node_file_values(SIMULATOR_PARAMETERS, "vehicle_sim", "vehicle_sim_node.yaml"),
        **(timing_overrides or {}),
    }
    timing = Timing.of(values)
    hold_after = node_file_values(TRACKER_PARAMETERS, "mpc_tracker", "mpc_tracker_node.yaml")["hold_after"]
    notes: list[str] = []
    fallback = FallbackSettings.of(values, config["dt"])
    lockstep = Lockstep(config, drivers, timing, REQUEST_PREFIX, notes.append, notes.append, None, fallback)
    gone = {name: messages.ns_from_seconds(t) for name, t in (silent or {}).items()}
    planner = PlannerService(config, planner_settings, None, notes.append)
    tracker = TrackerService(mpc_settings, hold_after, notes.append, notes.append, config["lane_change"]["lane_width"])
    out = ServicesRun()
    try:
        while True:
            box = lockstep.outbox()
            data = messages.traffic_state_cdr(box.t_ns, box.columns)
            out.states[box.t_ns] = data
            tracking, planning = box.t_ns < gone.get("tracker", math.inf), box.t_ns < gone.get("rsu", math.inf)
            commands = tracker.on_state(data) if tracking else []
            answers = planner.on_state(data) if planning else []
            for request in box.requests:
                msg = request.message()
                commands += tracker.on_request(msg) if tracking else []
                answers += planner.on_request(msg) if planning else []
            for answer in answers:
                out.plans.append(answer.plan)
                lockstep.on_plan(answer.plan)
                commands += tracker.on_plan(answer.plan) if tracking else []
            for command in commands:
                out.commands.append(command)
                lockstep.on_command(command)
            for _ in range(WATCHDOG_ROUNDS if gone else 0):  # the watchdog's waits, on a clock of its own
                if lockstep.waiting_for() is None:
                    break
                lockstep.timed_out(0.0)
                lockstep.timed_out(timing.watchdog + WATCHDOG_MARGIN)
            if lockstep.waiting_for() is not None:  # everything was delivered: nothing more will come
                raise MissingInputError(f"no {lockstep.waiting_for()}")
            if not lockstep.advance():
                break
        out.collisions, out.braking = list(lockstep.collisions), list(lockstep.braking)
        out.events = list(lockstep.events)
    finally:
        lockstep.close()
    return out

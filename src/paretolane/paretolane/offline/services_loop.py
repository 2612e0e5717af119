"""The node graph's lockstep in one process: what the graph must equal, message for message.

vehicle_sim's `Lockstep`, rsu_planner's `PlannerService` and mpc_tracker's `TrackerService`
(each node's decisions, without ROS) exchange the very messages the nodes exchange over DDS:
each step's TrafficState as its CDR bytes, the requests, the plans, the commands. Any scenario
the graph runs runs here, several lane changers on SUMO included; the tests hold the graph's
recording to it byte for byte.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lc_ros.config_io import node_file_values
from mpc_tracker.node_parameters import NODE_PARAMETERS as TRACKER_PARAMETERS
from mpc_tracker.service import TrackerService
from rsu_planner.service import PlannerService
from vehicle_sim.lockstep import REQUEST_COUNTER_BITS, Lockstep, MissingInputError, Timing
from vehicle_sim.node_parameters import NODE_PARAMETERS as SIMULATOR_PARAMETERS

from lc_ros import messages

REQUEST_PREFIX = 1 << REQUEST_COUNTER_BITS  # the nodes draw a random one; here it is fixed


@dataclass
class ServicesRun:
    """Every published TrafficState's CDR bytes by stamp, every plan and command, the events."""

    states: dict[int, bytes] = field(default_factory=dict)
    plans: list = field(default_factory=list)
    commands: list = field(default_factory=list)
    collisions: list = field(default_factory=list)
    braking: list = field(default_factory=list)


def services_run(
    config: dict, drivers: dict, planner_settings: dict, mpc_settings: dict, timing_overrides: dict | None = None
) -> ServicesRun:
    """One run of the lockstep with the planner's and tracker's services, at the nodes' default
    parameters (`timing_overrides`: the simulator node's, e.g. receding_interval)."""
    values = node_file_values(SIMULATOR_PARAMETERS, "vehicle_sim", "vehicle_sim_node.yaml")
    timing = Timing.of({**values, **(timing_overrides or {})})
    hold_after = node_file_values(TRACKER_PARAMETERS, "mpc_tracker", "mpc_tracker_node.yaml")["hold_after"]
    notes: list[str] = []
    lockstep = Lockstep(config, drivers, timing, REQUEST_PREFIX, notes.append, notes.append)
    planner = PlannerService(config, planner_settings, None, notes.append)
    tracker = TrackerService(mpc_settings, hold_after, notes.append, notes.append, config["lane_change"]["lane_width"])
    out = ServicesRun()
    try:
        while True:
            box = lockstep.outbox()
            data = messages.traffic_state_cdr(box.t_ns, box.columns)
            out.states[box.t_ns] = data
            commands, answers = tracker.on_state(data), planner.on_state(data)
            for request in box.requests:
                msg = request.message()
                commands += tracker.on_request(msg)
                answers += planner.on_request(msg)
            for answer in answers:
                out.plans.append(answer.plan)
                lockstep.on_plan(answer.plan)
                commands += tracker.on_plan(answer.plan)
            for command in commands:
                out.commands.append(command)
                lockstep.on_command(command)
            if lockstep.waiting_for() is not None:  # everything was delivered: nothing more will come
                raise MissingInputError(f"no {lockstep.waiting_for()}")
            if not lockstep.advance():
                break
        out.collisions, out.braking = list(lockstep.collisions), list(lockstep.braking)
    finally:
        lockstep.close()
    return out

"""vehicle_sim node: owns time, steps the traffic in lockstep with the planner and tracker.

Each step publishes /traffic/state (as CDR bytes), /clock and the markers; at t0 the
lane-change request; then it waits for /rsu/plan and, from t_start, for the /av_lc/control
command answering each step's state. A missing input ends the run after `step_timeout`
with an error naming it (exit status 3). What to publish, what to wait for and when to
step is vehicle_sim.lockstep.Lockstep's (ROS-free, unit-tested); this node moves messages,
waits and keeps the time.
"""

from __future__ import annotations

import json
import secrets
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
from lc_ros.config_io import EXIT_BAD_INPUT, EXIT_INTERRUPTED, ConfigError
from lc_ros.lean_executor import LeanExecutor
from lc_ros.ros_shell import declare_parameters, start_node
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from lc_msgs.msg import ControlCommand, DriverTable, LaneChangePlan, LaneChangeRequest, TrafficState, VehicleEvent
from lc_ros import discovery, messages, qos, signed_messages
from vehicle_sim.fallback import FallbackSettings
from vehicle_sim.lockstep import REQUEST_COUNTER_BITS, REQUEST_PREFIX_BITS, Lockstep, MissingInputError, Outbox, Timing
from vehicle_sim.node_inputs import scenario_and_drivers
from vehicle_sim.node_parameters import NODE_PARAMETERS
from vehicle_sim.scenario import WarmupError, validate_scenario
from vehicle_sim.wall_clock import PUBLISHING, STEPPING, WAITING_FOR_COMMAND, WAITING_FOR_PLAN, PhaseTimer

EXIT_MISSING_INPUT = 3
SPIN_WAIT = 0.01  # s each spin waits for an input the step needs
ACK_TIMEOUT = 5.0  # s to wait at exit for subscribers to acknowledge the last messages


class VehicleSimNode(Node):
    """The simulator: a Lockstep run behind the state, clock, request, plan and command topics."""

    def __init__(self):
        super().__init__("vehicle_sim")
        self.p = declare_parameters(self, NODE_PARAMETERS, "vehicle_sim", "vehicle_sim_node.yaml")
        # with keys: states and requests signed, plans and commands checked (lc_ros.signed_messages)
        self.signer, self.verifier = signed_messages.node_signer(self.p), signed_messages.node_verifier(self.p)
        self.config, drivers = scenario_and_drivers(self)  # ConfigError, WarmupError: main reports them
        if self.p["backend"]:
            self.config["backend"] = self.p["backend"]
            validate_scenario(self.config)
        timing = Timing.of(self.p)
        prefix = secrets.randbits(REQUEST_PREFIX_BITS) << REQUEST_COUNTER_BITS  # request ids unique across runs
        log = self.get_logger()
        fallback = FallbackSettings.of(self.p, self.config["dt"])  # the car's own driving, if the tracker goes silent
        self.lockstep = Lockstep(
            self.config, drivers, timing, prefix, log.info, log.warning, self.p["sumo_folder"], fallback
        )
        self.events_pub = self.create_publisher(VehicleEvent, qos.TOPIC_EVENTS, qos.queue_qos())
        self.events_published = 0
        self.clock_pub = self.create_publisher(Clock, qos.TOPIC_CLOCK, qos.lockstep_qos())
        self.state_pub = self.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
        self.request_pub = self.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.queue_qos())
        self.markers_pub = self.create_publisher(MarkerArray, qos.TOPIC_MARKERS, qos.lockstep_qos())
        self.drivers_pub = self.create_publisher(DriverTable, qos.TOPIC_DRIVERS, qos.latched_qos())
        self.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, self.on_plan, qos.queue_qos())
        self.create_subscription(ControlCommand, qos.TOPIC_CONTROL, self.on_command, qos.lockstep_qos())
        self.vehicle_markers = messages.VehicleMarkers()
        self.phases = PhaseTimer()  # where the wall time goes; restarted once the subscribers are there
        self.executor_ = LeanExecutor(context=self.context)  # one for the run, its wait set reused
        self.executor_.add_node(self)

    def on_plan(self, msg) -> None:
        """The plan to the lockstep, once its signature holds at the simulation's time (with keys)."""
        if not signed_messages.rejected(msg, self.verifier, self.lockstep.t_ns, self.lockstep.rejections):
            self.lockstep.on_plan(msg)

    def on_command(self, msg) -> None:
        """The command to the lockstep, once its signature holds (with keys: AV_LC's own)."""
        if not signed_messages.rejected(msg, self.verifier, self.lockstep.t_ns, self.lockstep.rejections):
            self.lockstep.on_command(msg)

    def publish(self, out: Outbox) -> None:
        """The state first, as numpy-written CDR bytes (the tracker answers it while the rest goes out)."""
        state = messages.traffic_state_cdr(out.t_ns, out.columns)
        if self.signer is not None:
            state = signed_messages.sign_state(state, self.signer, out.t_ns)
        self.state_pub.publish(state)
        self.clock_pub.publish(Clock(clock=messages.stamp(out.t_ns)))
        self.markers_pub.publish(self.vehicle_markers(out.t_ns, out.columns))
        if out.drivers is not None:
            ids, names, values, engine = out.drivers
            table = DriverTable(header=Header(stamp=messages.stamp(out.t_ns)), names=names, engine=engine)
            table.ids, table.values = ids.astype(np.uint32).tolist(), values.ravel().tolist()
            self.drivers_pub.publish(table)
        self.publish_events(out.t_ns)
        for request in out.requests:
            message = request.message()
            if self.signer is not None:
                signed_messages.sign(message, self.signer, out.t_ns)
            self.request_pub.publish(message)

    def publish_events(self, t_ns: int) -> None:
        """The watchdog's events since the last call (lc_msgs/VehicleEvent)."""
        lockstep = self.lockstep
        for text in lockstep.events[self.events_published :]:
            event = VehicleEvent(header=Header(stamp=messages.stamp(t_ns)), text=text)
            event.vehicle_id = int(lockstep.scene.ids[lockstep.scene.av_lc]) if lockstep.scene is not None else 0
            self.events_pub.publish(event)
        self.events_published = len(lockstep.events)

    def wait_for_subscribers(self) -> None:
        """Until `expected_subscribers` read the state, the `expected_readers` among them, all matched."""
        expected, deadline = self.p["expected_subscribers"], time.monotonic() + self.p["startup_timeout"]
        names = discovery.node_names(self.p["expected_readers"])
        while not (
            discovery.publisher_ready(self, self.state_pub, expected, names)
            and (expected == 0 or self.request_pub.get_subscription_count() >= 1)
        ):
            if time.monotonic() > deadline:
                named = f" ({', '.join(names)})" if names else ""
                raise MissingInputError(
                    f"no {expected} subscriber(s){named} on {qos.TOPIC_STATE} within {self.p['startup_timeout']:g} s"
                )
            self.executor_.spin_once(timeout_sec=SPIN_WAIT)

    def run(self) -> None:
        """Publish, wait for what the step needs (or time out), step; until the run is over."""
        lockstep, phases = self.lockstep, self.phases
        self.wait_for_subscribers()
        phases.restart()  # the real-time factor counts from publishing start
        while True:
            self.publish(lockstep.outbox())
            phases.lap(PUBLISHING)
            waited = False
            while (what := lockstep.waiting_for()) is not None:
                lockstep.timed_out(time.monotonic())
                self.executor_.spin_once(timeout_sec=SPIN_WAIT)
                if lockstep.waiting_for() != what:
                    phases.lap(WAITING_FOR_PLAN if what.startswith(("plan", "replan")) else WAITING_FOR_COMMAND)
                    waited = True
            if not lockstep.advance():
                return
            if not waited:  # a step that waited has spun while it waited
                self.executor_.spin_once(timeout_sec=0.0)
            phases.lap(STEPPING)

    def report(self, status: int) -> None:
        """Deliver the last messages, then log the run's figures and write the timing file."""
        wall, log, lockstep = self.phases.elapsed(), self.get_logger(), self.lockstep
        if self.context.ok():  # reliable delivery of the last messages: recorders must not miss them
            self.publish_events(lockstep.t_ns)
            for publisher in (self.state_pub, self.clock_pub, self.request_pub, self.drivers_pub, self.events_pub):
                publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT))
        simulated = lockstep.steps * self.config["dt"]
        factor = simulated / max(wall, 1e-9)
        log.info(
            f"simulated {simulated:.1f} s in {wall:.2f} s wall: real-time factor {factor:.1f}; "
            f"collisions: {len(lockstep.collisions)}; braking events: {len(lockstep.braking)}"
        )
        log.info(f"wall time by phase: {self.phases.summary()}")
        if self.p["timing_file"]:
            timing = {"status": status, "simulated_s": simulated, "wall_s": wall, "real_time_factor": factor}
            if hasattr(lockstep.sim, "step_seconds"):  # the SUMO backend: its own steps' share of stepping
                timing["engine_step_s"] = lockstep.sim.step_seconds
            Path(self.p["timing_file"]).write_text(json.dumps(timing | self.phases.as_dict(), indent=2))
        for event in lockstep.collisions:
            log.error(f"collision at t = {event.t:.1f} s: vehicle {event.follower_id} into {event.leader_id}")
        for event in lockstep.braking:
            log.warning(event.describe())
        if lockstep.rejections.total:
            log.warning(f"rejected messages: {lockstep.rejections.summary()}")


def run_status(node: VehicleSimNode) -> int:
    """Run the node's lockstep; its exit status (0, 2 bad input, 3 missing input, 130 interrupted)."""
    try:
        node.run()
    except MissingInputError as error:
        node.get_logger().error(f"lockstep stopped: {error}")
        return EXIT_MISSING_INPUT
    except (WarmupError, ConfigError) as error:  # ConfigError: the SUMO backend refusing mid-run
        node.get_logger().error(str(error))
        return EXIT_BAD_INPUT
    except (KeyboardInterrupt, ExternalShutdownException):  # SIGINT from whoever started us
        node.get_logger().info("interrupted")
        return EXIT_INTERRUPTED
    return 0


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv)
    node = start_node(VehicleSimNode, "vehicle_sim", (ConfigError, WarmupError))
    if node is None:
        return EXIT_BAD_INPUT
    try:
        status = run_status(node)
        node.report(status)
    finally:
        node.lockstep.close()  # a SUMO run ends here, also on an error
    node.destroy_node()
    rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    sys.exit(main())

"""rsu_planner node: plans when asked, from the traffic state at the request's t0.

Subscribes /traffic/state and /rsu/lane_change_request; publishes /rsu/plan and
/rsu/pareto_front (transient-local: late joiners get the last ones) and a nav_msgs/Path
of the plan for visualisation. The decisions are rsu_planner.service.PlannerService's
(ROS-free, unit-tested); this node moves messages. With a merge order (planner.yaml
`merge.order`: a lane drop) the service sits behind rsu_planner.merge_coordinator: each state's
requests are sequenced together (the waiting ones are taken before the state is read), some
answered HELD, and each OK plan's gap advice goes out on /rsu/merge_advice. A bad request or an unplannable state
is answered INVALID_INPUT or INFEASIBLE with the reason; the node never goes down over a
message.
"""

from __future__ import annotations

import sys

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped
from lc_ros.config_io import EXIT_BAD_INPUT, ConfigError
from lc_ros.ros_shell import declare_parameters, overrides, spin_until_stopped, start_node, take_waiting
from nav_msgs.msg import Path
from rclpy.node import Node
from vehicle_sim.node_inputs import scenario
from vehicle_sim.scenario import SceneInputError

from lc_msgs.msg import LaneChangePlan, LaneChangeRequest, MergeAdvice, ParetoFront, TrafficState
from lc_ros import qos, signed_messages
from rsu_planner.merge_coordinator import Advice, MergeCoordinator, MergeSettings
from rsu_planner.node_parameters import NODE_PARAMETERS
from rsu_planner.outbox import AnswerOutbox
from rsu_planner.parallel import SplitEvaluator
from rsu_planner.planner import STATUS_OK, plan
from rsu_planner.quintic import evaluate as polyval
from rsu_planner.service import Answer, PlannerService
from rsu_planner.settings import load_planner_settings, prediction_drivers
from rsu_planner.state import planning_state
from vehicle_sim import kernels

PATH_POSES = 31  # poses of the nav_msgs/Path drawn along a plan


def warm_up_plan(config: dict, settings: dict, evaluator: SplitEvaluator, log) -> None:
    """One plan on the node's own scenario at start, published nowhere.

    A process's first plan pays for lazy imports, first calls into compiled code and fresh
    memory (here 0.32-0.38 s against 0.22-0.29 s for the next ones, 2026-12-12); after this
    the first request is planned at the speed of every later one. A scenario this cannot
    build is only logged: requests carry their own state.
    """
    from vehicle_sim.scenario import WarmupError, build_scene

    try:
        scene = build_scene(config, prediction_drivers(settings))  # the RSU's own driver model
        result = plan(planning_state(scene, config, settings), settings, evaluator=evaluator)
    except (ConfigError, WarmupError, SceneInputError, ValueError) as error:
        log.warning(f"warm-up plan skipped: {error}")
        return
    log.info(f"warm-up plan: {result.wall_time:.2f} s, {result.evaluations} evaluations")


class RsuPlannerNode(Node):
    """The RSU: a PlannerService behind the request, state and plan topics."""

    def __init__(self):
        super().__init__("rsu_planner")
        config = scenario(self)  # ConfigError: main reports it; the RSU reads no driver file
        p = declare_parameters(self, NODE_PARAMETERS, "rsu_planner", "rsu_planner_node.yaml")
        # with keys: plans and fronts signed, states and requests checked (lc_ros.signed_messages)
        self.signer, self.verifier = signed_messages.node_signer(p), signed_messages.node_verifier(p)
        planner_overrides = overrides(self, "planner_overrides", "planner overrides key=value")
        rule = p["selection_rule"]
        settings = load_planner_settings(
            p["planner_file"] or None, planner_overrides + ([f"selection.rule={rule}"] if rule else [])
        )
        # started now, so that its workers are warm (imported, compiled) when the first request comes
        self.evaluator = SplitEvaluator(p["evaluation_processes"])
        kernels.warm_up()
        if p["warm_up_plan"]:
            warm_up_plan(config, settings, self.evaluator, self.get_logger())
        log = self.get_logger()
        on_wall_time = not self.get_parameter("use_sim_time").value  # the lockstep runs on /clock
        self.service = PlannerService(config, settings, self.evaluator, log.warning, log.error, on_wall_time)
        ordered = settings["merge"]["order"] != "none"  # a lane drop: the requests sequenced, gap advice sent
        self.intake = MergeCoordinator(self.service, MergeSettings.of(settings)) if ordered else self.service
        self.intake_batch = p["intake_batch"]
        self.outbox = AnswerOutbox(p["refusal_backlog"], p["refusals_per_turn"], self.service.rejections)
        self.refusals_waiting = self.create_guard_condition(self.publish_refusals)
        self.plan_pub = self.create_publisher(LaneChangePlan, qos.TOPIC_PLAN, qos.queue_qos())
        self.front_pub = self.create_publisher(ParetoFront, qos.TOPIC_FRONT, qos.latched_qos())
        self.path_pub = self.create_publisher(Path, qos.TOPIC_PLAN_PATH, qos.latched_qos())
        self.advice_pub = self.create_publisher(MergeAdvice, qos.TOPIC_ADVICE, qos.queue_qos()) if ordered else None
        # states stay serialized: each step costs the planner no more than its stamp
        self.create_subscription(TrafficState, qos.TOPIC_STATE, self.on_state, qos.lockstep_qos(), raw=True)
        # requests stay serialized until the service reads them (lc_ros.request_cdr): under a
        # flood, rclpy's typed take was most of each request's cost
        self.request_sub = self.create_subscription(
            LaneChangeRequest, qos.TOPIC_REQUEST, self.on_request, qos.intake_qos(), raw=True
        )

    def on_state(self, data: bytes) -> None:
        """Checked before it is kept (with keys): a forged state must not take a real one's stamp."""
        now = signed_messages.node_now(self)
        if signed_messages.state_rejected(data, self.verifier, now, self.service.rejections):
            return
        if self.advice_pub is None:
            self.publish(self.service.on_state(data))
            return
        self.take_requests([])  # the state's batch: every request already delivered is in it
        answers, advice = self.intake.on_state(data)
        self.publish(answers)
        self.publish_advice(advice)

    def on_request(self, data: bytes) -> None:
        """This request and every other already waiting, admitted together (rsu_planner.outbox)."""
        self.take_requests([data])

    def take_requests(self, first: list[bytes]) -> None:
        batch = [*first, *take_waiting(self.request_sub, self.intake_batch - len(first))]
        if batch:
            self.publish(self.intake.on_serialized_requests(batch, self.signature_holds))

    def publish_advice(self, advice: list[Advice]) -> None:
        for one in advice:
            msg = one.message()
            if self.signer is not None:
                signed_messages.sign(msg, self.signer, self.get_clock().now().nanoseconds)
            self.advice_pub.publish(msg)

    def signature_holds(self, msg) -> bool:
        now = signed_messages.node_now(self)
        return not signed_messages.rejected(msg, self.verifier, now, self.service.rejections)

    def publish_refusals(self) -> None:
        """One turn of the refusal backlog; the guard condition calls again while any wait, after
        the executor has looked at the readers (a new request is admitted and planned first)."""
        self._send(self.outbox.turn())

    def publish(self, answers: list[Answer]) -> None:
        self._send(self.outbox.sort(answers))

    def _send(self, answers: list[Answer]) -> None:
        """Publish `answers`; while refusals wait, the guard condition brings the next turn."""
        for answer in answers:
            if not self.context.ok():  # SIGINT arrived while planning: nothing left to publish on
                self.get_logger().info(f"stopped while planning for t0 = {answer.plan.t0:.2f} s; no plan published")
                return
            if self.signer is not None:
                now = self.get_clock().now().nanoseconds
                signed_messages.sign(answer.plan, self.signer, now)
                if answer.front is not None:
                    signed_messages.sign(answer.front, self.signer, now)
            self.plan_pub.publish(answer.plan)
            if answer.front is not None:
                self.front_pub.publish(answer.front)
            if answer.result is not None:
                self.describe(answer)
        if len(self.outbox):
            self.refusals_waiting.trigger()

    def describe(self, answer: Answer) -> None:
        """The plan's path for visualisation, and one log line."""
        msg, result = answer.plan, answer.result
        if result.status != STATUS_OK:
            self.get_logger().warning(f"INFEASIBLE at t0 = {msg.t0:.1f} s: {result.reason}")
            return
        path = Path()
        path.header.stamp, path.header.frame_id = msg.header.stamp, "road"
        tau = np.linspace(0.0, msg.duration, PATH_POSES)
        xs, ys = polyval(np.array(msg.x_coeffs), tau), polyval(np.array(msg.y_coeffs), tau)
        for x, y in zip(xs, ys, strict=True):
            pose = PoseStamped()
            pose.header = path.header
            pose.pose.position.x, pose.pose.position.y = float(x), float(y)
            path.poses.append(pose)
        self.path_pub.publish(path)
        self.get_logger().info(
            f"plan for t0 = {msg.t0:.1f} s: t_start {msg.t_start:.1f} s, duration {msg.duration:.1f} s, "
            f"v_end {msg.v_end:.1f} m/s, J = ({msg.j_lc:.3f}, {msg.j_tf:.3f}), {result.wall_time:.2f} s"
        )


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv)
    node = start_node(RsuPlannerNode, "rsu_planner")
    if node is None:
        return EXIT_BAD_INPUT
    try:
        spin_until_stopped(node)
    finally:
        node.evaluator.close()
        print(f"rsu_planner: rejected messages: {node.service.rejections.summary()}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())

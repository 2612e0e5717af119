"""workzone_sim node: the work zone on SUMO (paretolane.offline.workzone_run), its RSU reached over DDS.

The same run as `experiment workzone`'s, one arm and seed, with the rsu_planner node as its RSU:
every step it publishes /clock and the TrafficState the RSU plans from; at a batch the AVs'
requests go out first, delivered (every reader acknowledged them) before the state, and the run
waits for the answer to each (a plan, HELD, a refusal) and for each OK plan's gap advice before
it steps on; a given-up plan's cancel waits for its answer too. So the run is the offline one,
whatever the planner's speed (lockstep). No tracker: in the cooperative arm SUMO's own lane change
moves an AV over, at its plan's speed bounded by the onboard safety layer (the vehicle's side).
At the end it writes the run's figures (JSON, `figures_file`) and exits 0; an answer that does
not come within `answer_timeout` ends the run with exit 1 naming it; bad parameters exit 2.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import rclpy
from lc_ros.config_io import EXIT_BAD_INPUT, Field
from lc_ros.ros_shell import declare_parameters, overrides, start_node
from lc_ros.signed_messages import auth_parameters
from lc_ros.v2x_auth import SIMULATOR
from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from lc_msgs.msg import LaneChangePlan, LaneChangeRequest, MergeAdvice, TrafficState
from lc_ros import discovery, messages, qos, signed_messages, state_cdr
from paretolane.config.workzone_rsu import COOPERATIVE, RULES

DISCOVERY_TIMEOUT = 60.0  # s for the RSU and the recorder to match this node's topics
ACKNOWLEDGED_EVERY = qos.LOCKSTEP_DEPTH // 2  # states between two waits for every reader to have them
# the node's own parameters (defaults: config/workzone_sim_node.yaml); the work zone's: `overrides`
NODE_PARAMETERS = {
    "workzone_file": Field(str, "", "", "work-zone YAML ('' = the shipped workzone.yaml)"),
    "arm": Field(str, COOPERATIVE, "", "the RSU arm", choices=tuple(RULES)),
    "seed": Field(int, 1, "", "SUMO's seed: the arrivals and the drivers' imperfection", 0, 2**31 - 1),
    "figures_file": Field(str, "", "", "where the run's figures go (JSON; '' = nowhere)"),
    "sumo_folder": Field(str, "", "", "SUMO's network and route files ('' = a temporary folder)"),
    "answer_timeout": Field(float, 120.0, "s", "longest wait for an answer, an advice or a delivery", 0.1, 3600.0),
    "expected_subscribers": Field(
        int, 2, "", "readers of the state to wait for before the run (RSU, recorder)", 1, 100
    ),
    "expected_readers": Field(str, "", "", "nodes among them that must read state and requests, comma-separated"),
    **auth_parameters(SIMULATOR),
}


class AnswerTimeoutError(RuntimeError):
    """An answer or an advice the run waits for did not come in time."""


class DdsRsu:
    """The RSU link of paretolane.offline.workzone_run over DDS: the rsu_planner node's topics. With
    keys, states and requests are signed and plans and advice taken only when their signature holds
    at the simulation's time (lc_ros.signed_messages; the rejected ones counted and logged)."""

    wants_every_state = True  # every step's state is published (and recorded)

    def __init__(self, node: WorkzoneSimNode, timeout: float, advice: bool):
        from lc_ros.rejections import Rejections

        self.node, self.timeout, self.expect_advice = node, timeout, advice
        self.rejections = Rejections(node.get_logger().warning)
        self.now_ns = 0  # the newest state's stamp: the simulation's time
        self.published = 0  # states so far

    def _sign(self, msg, t_ns: int):
        if self.node.signer is not None:
            signed_messages.sign(msg, self.node.signer, t_ns)
        return msg

    def _holds(self, msg) -> bool:
        return not signed_messages.rejected(msg, self.node.verifier, self.now_ns, self.rejections)

    def exchange(self, requests: list, state: bytes) -> tuple[list, list]:
        from rsu_planner.service import Answer

        self.node.take_answers()  # (anything stray before this batch: not its answers)
        for request in requests:
            self.node.request_pub.publish(self._sign(request, messages.ns_from_stamp(request.header.stamp)))
        if requests and not self.node.request_pub.wait_for_all_acked(Duration(seconds=self.timeout)):
            raise AnswerTimeoutError(f"requests at t = {requests[0].t0:.1f} s not delivered within {self.timeout:g} s")
        self.state(state)
        wanted = {request.request_id for request in requests}
        plans, advice = self._wait(wanted, requests[0].t0 if requests else 0.0)
        return [Answer(plan, plan_time=plan.planner_wall_time) for plan in plans], advice

    def state(self, state: bytes) -> None:
        t_ns = self.now_ns = state_cdr.header_stamp_ns(state)
        self.node.clock_pub.publish(Clock(clock=messages.stamp(t_ns)))
        signer = self.node.signer
        self.node.state_pub.publish(state if signer is None else signed_messages.sign_state(state, signer, t_ns))
        self.published += 1
        if self.published % ACKNOWLEDGED_EVERY == 0:
            self.delivered()

    def delivered(self) -> None:
        """Until every reader (the recorder) has acknowledged every state, clock and request so far: a
        writer keeps only its history's depth, and a free-running simulator would outrun a busy reader."""
        for publisher in (self.node.state_pub, self.node.clock_pub, self.node.request_pub):
            if not publisher.wait_for_all_acked(Duration(seconds=self.timeout)):
                raise AnswerTimeoutError(f"{publisher.topic_name}: not acknowledged within {self.timeout:g} s")

    def cancel(self, request) -> list:
        from rsu_planner.service import Answer

        self.node.request_pub.publish(self._sign(request, messages.ns_from_stamp(request.header.stamp)))
        plans, _ = self._wait({request.request_id}, request.t0, advice=False)
        return [Answer(plan) for plan in plans]

    def _wait(self, wanted: set[int], t: float, advice: bool = True):
        """The plans answering `wanted` (in their arrival order) and the advice of the OK ones."""
        from rsu_planner.merge_coordinator import advice_from_message

        plans, advised = {}, {}
        deadline = time.monotonic() + self.timeout
        while True:
            for msg in self.node.take_answers():
                if msg.request_id in wanted and msg.request_id not in plans and self._holds(msg):
                    plans[msg.request_id] = msg
            for msg in self.node.take_advice():
                if self._holds(msg):
                    advised[msg.request_id] = msg
            ok = [rid for rid, plan in plans.items() if plan.status == LaneChangePlan.STATUS_OK]
            missing = wanted - plans.keys()
            unadvised = [rid for rid in ok if rid not in advised] if advice and self.expect_advice else []
            if not missing and not unadvised:
                break
            if time.monotonic() > deadline:
                what = f"answers to requests {sorted(missing)}" if missing else f"advice for plans {unadvised}"
                raise AnswerTimeoutError(f"at t = {t:.1f} s: no {what} from the RSU within {self.timeout:g} s")
            rclpy.spin_once(self.node, timeout_sec=0.05)
        return list(plans.values()), [advice_from_message(advised[rid]) for rid in ok if rid in advised]


class WorkzoneSimNode(Node):
    """SUMO's work zone, its AVs asking the RSU over the graph."""

    def __init__(self):
        super().__init__("workzone_sim")
        from vehicle_sim.parameters import load_drivers
        from vehicle_sim.workzone_scenario import load_workzone

        p = declare_parameters(self, NODE_PARAMETERS, "paretolane", "workzone_sim_node.yaml")
        zone_overrides = overrides(self, "overrides", "work-zone overrides key=value")
        self.config = load_workzone(p["workzone_file"] or None, zone_overrides)
        self.drivers = load_drivers(overrides=overrides(self, "driver_overrides", "driver overrides key=value"))
        self.arm, self.seed, self.figures_file = p["arm"], p["seed"], p["figures_file"]
        self.sumo_folder, self.timeout, self.expected = p["sumo_folder"], p["answer_timeout"], p["expected_subscribers"]
        self.expected_readers = discovery.node_names(p["expected_readers"])
        # with keys: states and requests signed, plans and advice checked (KeyFolderError: a one-line error)
        self.signer, self.verifier = signed_messages.node_signer(p), signed_messages.node_verifier(p)
        self.state_pub = self.create_publisher(TrafficState, qos.TOPIC_STATE, qos.lockstep_qos())
        self.clock_pub = self.create_publisher(Clock, qos.TOPIC_CLOCK, qos.lockstep_qos())
        self.request_pub = self.create_publisher(LaneChangeRequest, qos.TOPIC_REQUEST, qos.queue_qos())
        self.answers, self.advice = [], []
        self.create_subscription(LaneChangePlan, qos.TOPIC_PLAN, self.answers.append, qos.queue_qos())
        self.create_subscription(MergeAdvice, qos.TOPIC_ADVICE, self.advice.append, qos.queue_qos())

    def take_answers(self) -> list:
        taken, self.answers[:] = list(self.answers), []
        return taken

    def take_advice(self) -> list:
        taken, self.advice[:] = list(self.advice), []
        return taken

    def wait_for_peers(self) -> None:
        """Until the RSU and the recorder read the state and the requests (the `expected_readers` among
        the readers, every reader matched: lc_ros.discovery) and the RSU's plans are matched."""
        deadline, names = time.monotonic() + DISCOVERY_TIMEOUT, self.expected_readers
        while not (discovery.publisher_ready(self, self.state_pub, self.expected, names)
                   and discovery.publisher_ready(self, self.request_pub, self.expected, names)
                   and self.count_publishers(qos.TOPIC_PLAN) >= 1):  # fmt: skip
            if time.monotonic() > deadline:
                raise AnswerTimeoutError(f"the RSU and the recorder were not seen within {DISCOVERY_TIMEOUT:g} s")
            rclpy.spin_once(self, timeout_sec=0.05)

    def run(self) -> dict:
        from paretolane.config.workzone_rsu import MERGE_ORDERS
        from paretolane.offline.workzone_run import run_workzone

        self.wait_for_peers()
        rsu = DdsRsu(self, self.timeout, advice=self.arm in MERGE_ORDERS)
        folder = Path(self.sumo_folder) if self.sumo_folder else None
        if folder is not None:
            folder.mkdir(parents=True, exist_ok=True)
        figures = run_workzone(self.config, self.drivers, self.arm, self.seed, folder, samples=False, rsu=rsu)
        rsu.delivered()  # (the last ones too, before this process ends)
        figures.pop("samples", None)
        if self.figures_file:
            Path(self.figures_file).write_text(json.dumps(figures, indent=1, sort_keys=True, default=str))
        return figures


def main(argv: list[str] | None = None) -> int:
    rclpy.init(args=argv)
    node = start_node(WorkzoneSimNode, "workzone_sim")
    if node is None:
        return EXIT_BAD_INPUT
    try:
        figures = node.run()
    except AnswerTimeoutError as error:
        print(f"workzone_sim: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    print(
        f"workzone_sim: {figures['arm']}, seed {node.seed}: discharge {figures['discharge_veh_h']:.0f} veh/h, "
        f"{figures['rsu_requests']} requests, {figures['rsu_ok']} OK, {figures['collisions']} collisions"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

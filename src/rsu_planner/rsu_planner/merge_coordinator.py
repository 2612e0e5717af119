"""The RSU at a lane drop: merge sequencing and gap advice around the Pareto planner.

Every traffic state is a batch: the first requests made for it (t0 at its stamp) get slots from
that state in the planner's `merge.order` (rsu_planner.merge_order: `zipper` or `fifo`). Those
whose slot is the gap beside them go to the planner (PlannerService: the paper's plan, the
commitments), the others are answered HELD (they ask again next batch). A changer already on a
plan is a lane changer in the state (role AV_LC, origin lane) that asks nothing in the batch: it
holds the gap beside it. Each OK plan's gap follower gets advice (rsu_planner.merge_advice):
an AV is invited to open the gap, anyone else is a status saying why not. Cancels, replans,
malformed requests and requests whose state has passed go to the planner as they come (it
answers or refuses them). The requests of a batch must come before its state: the node takes
the waiting requests before it reads a state, the simulator publishes them first and waits for
their delivery. ROS-free: the work zone's offline run and the rsu_planner node each hold one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV, ROLE_AV_LC, TARGET_LANE

from lc_ros import messages, state_cdr, validation
from rsu_planner.merge_advice import (
    CHANGER_GONE,
    CHANGER_NOT_IN_ORIGIN,
    INVITE,
    NO_FOLLOWER,
    NOT_AV,
    GapAdvice,
    gap_advice,
)
from rsu_planner.merge_order import HELD, merge_slots
from rsu_planner.service import Answer, parse_requests

# merge_advice's statuses -> lc_msgs/MergeAdvice.STATUS_*
ADVICE_STATUS = {INVITE: 0, NO_FOLLOWER: 1, NOT_AV: 2, CHANGER_GONE: 3, CHANGER_NOT_IN_ORIGIN: 4}


@dataclass(frozen=True)
class MergeSettings:
    """planner.yaml's `merge` section, and the follower braking the advice may cost (m/s^2)."""

    order: str
    time_headway: float  # s
    jam_distance: float  # m
    space_headway: float  # m
    grace: float  # s
    max_decel: float  # m/s^2

    @classmethod
    def of(cls, settings: dict) -> MergeSettings:
        m = settings["merge"]
        return cls(m["order"], m["time_headway"], m["jam_distance"], m["advice_space_headway"], m["advice_grace"],
                   settings["constraints"]["follower_decel_max"])  # fmt: skip


@dataclass(frozen=True)
class Advice:
    """The gap advice that goes with the OK plan answering `request_id`, decided from the state at `t_ns`."""

    request_id: int
    t_ns: int
    advice: GapAdvice

    def message(self):
        """As the lc_msgs/MergeAdvice the node publishes."""
        from lc_msgs.msg import MergeAdvice

        a = self.advice
        msg = MergeAdvice(
            request_id=self.request_id, changer_id=int(a.changer), status=ADVICE_STATUS[a.status],
            vehicle_id=0 if a.vehicle is None else int(a.vehicle), time_headway=float(a.time_headway),
            space_headway=float(a.space_headway), until=float(a.until), max_decel=float(a.max_decel),
        )  # fmt: skip
        msg.header.stamp = messages.stamp(self.t_ns)
        return msg


def advice_from_message(msg) -> Advice:
    """The Advice an lc_msgs/MergeAdvice carries (ValueError on a status it does not name)."""
    status = {code: name for name, code in ADVICE_STATUS.items()}.get(msg.status)
    if status is None:
        raise ValueError(f"merge advice status {msg.status}: allowed {sorted(ADVICE_STATUS.values())}")
    vehicle = msg.vehicle_id if status in (INVITE, NOT_AV) else None
    advice = GapAdvice(status, msg.changer_id, vehicle, msg.time_headway, msg.space_headway, msg.until, msg.max_decel)
    return Advice(msg.request_id, messages.ns_from_stamp(msg.header.stamp), advice)


class MergeCoordinator:
    """A PlannerService behind merge sequencing: requests wait for their state, are sequenced as
    one batch there, and each OK plan comes with its gap advice."""

    def __init__(self, service, merge: MergeSettings):
        self.service, self.merge = service, merge
        self.rejections = service.rejections
        self.waiting: list = []  # first requests for a state still to come, in arrival order
        self.newest_ns: int | None = None  # the newest state's stamp

    def on_serialized_requests(self, batch: list[bytes], admit=None) -> list[Answer]:
        return self.on_requests(parse_requests(batch, self.rejections, admit))

    def on_requests(self, requests: list) -> list[Answer]:
        """First requests for a state to come wait for it (bounded as the planner's queue is); the
        rest go to the planner now."""
        passed = []
        limit = self.service.settings["requests"]["queue_entries"]
        for msg in requests:
            late = self.newest_ns is not None and messages.ns_from_seconds(msg.t0) <= self.newest_ns
            if msg.cancel or msg.replan or late or len(self.waiting) >= limit or validation.request_problem(msg):
                passed.append(msg)
            else:
                self.waiting.append(msg)
        return self.service.on_requests(passed) if passed else []

    def on_state(self, data: bytes) -> tuple[list[Answer], list[Advice]]:
        """The batch of this state: its plans (each OK one with its advice, decided from this state) and
        its HELD answers."""
        from lc_msgs.msg import LaneChangePlan

        OK = LaneChangePlan.STATUS_OK
        stamp = state_cdr.header_stamp_ns(data)
        if stamp is None:
            return self.service.on_state(data), []  # (it counts and logs the short state)
        due = [m for m in self.waiting if messages.ns_from_seconds(m.t0) <= stamp]
        self.waiting = [m for m in self.waiting if messages.ns_from_seconds(m.t0) > stamp]
        self.newest_ns = stamp if self.newest_ns is None else max(self.newest_ns, stamp)
        try:
            vehicles = messages.vehicles_from_cdr(data)
        except ValueError:  # the planner refuses the state and answers every request
            return self.service.on_requests(due) + self.service.on_state(data), []
        batch = [m for m in due if messages.ns_from_seconds(m.t0) == stamp]
        passed = [m for m in due if messages.ns_from_seconds(m.t0) != stamp]  # their own state never came
        held = []
        for msg, slot in zip(batch, self._slots(batch, vehicles), strict=True):
            if slot.status == HELD:
                held.append(self._held(msg, slot))
            else:  # planned, or refused by the planner (gone, not in its origin lane)
                passed.append(msg)
        answers = self.service.on_requests(passed) + self.service.on_state(data)
        is_av = np.isin(vehicles.roles, (ROLE_AV, ROLE_AV_LC))  # (once per state, not per plan)
        advice = [self._advice(answer.plan, vehicles, is_av) for answer in answers if answer.plan.status == OK]
        return answers + held, advice

    def _slots(self, batch: list, vehicles):
        asking = [m.vehicle_id for m in batch]
        # (merge_slots counts only those in the origin lane)
        active = [vid for vid in vehicles.ids[vehicles.roles == ROLE_AV_LC].tolist() if vid not in asking]
        m = self.merge
        return merge_slots(asking, active, vehicles.ids, vehicles.lanes, vehicles.x_front, vehicles.length, vehicles.v,
                           ORIGIN_LANE, TARGET_LANE, order=m.order, time_headway=m.time_headway,
                           jam_distance=m.jam_distance)  # fmt: skip

    def _held(self, msg, slot) -> Answer:
        from lc_msgs.msg import LaneChangePlan

        reason = (f"merge order {self.merge.order}: its slot is gap {slot.slot}, behind the gap beside it "
                  f"({slot.beside}); ask again next batch")  # fmt: skip
        plan = LaneChangePlan(status=LaneChangePlan.STATUS_HELD, reason=reason, vehicle_id=msg.vehicle_id, t0=msg.t0,
                              request_id=msg.request_id)  # fmt: skip
        plan.header.stamp = msg.header.stamp
        return Answer(plan)

    def _advice(self, plan, vehicles, is_av) -> Advice:
        m = self.merge
        advice = gap_advice(plan.vehicle_id, vehicles.ids, vehicles.lanes, vehicles.x_front, is_av, ORIGIN_LANE,
                            TARGET_LANE, time_headway=m.time_headway, space_headway=m.space_headway,
                            until=plan.t_end + m.grace, max_decel=m.max_decel)  # fmt: skip
        return Advice(plan.request_id, vehicles.t_ns, advice)

"""The order the RSU's answers leave in, without ROS: a plan at once, refusals as time allows.

Every refusal is a LaneChangePlan to publish (about 0.4 ms of the node's time each on the
2-core machine). Published in arrival order, the 20 000 refusals of a request flood (issue 35)
held a real request's plan behind them for 30 s and more. So an answer from planning (OK,
INFEASIBLE, ERROR) or to a cancel leaves at once, and a refusal (INVALID_INPUT, REJECTED,
EXPIRED) waits in a bounded backlog that the node empties a turn at a time between its intakes;
when the backlog is full, the oldest refusal is dropped unsent and counted: what a flood can
cost is answers to refusals, never a plan's delay.
"""

from __future__ import annotations

from collections import deque

from lc_ros.rejections import Rejections

from lc_msgs.msg import LaneChangePlan

REFUSALS = frozenset(
    {LaneChangePlan.STATUS_INVALID_INPUT, LaneChangePlan.STATUS_REJECTED, LaneChangePlan.STATUS_EXPIRED}
)


class AnswerOutbox:
    """Answers to publish: planned ones at once, refusals from a backlog of at most `backlog`,
    `per_turn` at a time."""

    def __init__(self, backlog: int, per_turn: int, rejections: Rejections):
        if backlog < 1 or per_turn < 1:
            raise ValueError(f"backlog {backlog} and per_turn {per_turn} must be at least 1")
        self.backlog, self.per_turn, self.rejections = backlog, per_turn, rejections
        self.refusals: deque = deque()

    def __len__(self) -> int:
        return len(self.refusals)

    def sort(self, answers: list) -> list:
        """The answers to publish now (in their order); the refusals among them join the backlog."""
        now = []
        for answer in answers:
            if answer.plan.status not in REFUSALS:
                now.append(answer)
                continue
            if len(self.refusals) == self.backlog:
                dropped = self.refusals.popleft().plan
                self.rejections.reject("answer: refusal dropped unsent (backlog full)", f"request {dropped.request_id}")
            self.refusals.append(answer)
        return now

    def turn(self) -> list:
        """The next refusals to publish, oldest first: at most `per_turn`."""
        return [self.refusals.popleft() for _ in range(min(self.per_turn, len(self.refusals)))]

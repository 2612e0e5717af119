"""The RSU's answer order (rsu_planner.outbox): plans at once, refusals from a bounded backlog."""

from __future__ import annotations

import pytest
from lc_ros.rejections import Rejections
from rsu_planner.outbox import AnswerOutbox
from rsu_planner.service import Answer

from lc_msgs.msg import LaneChangePlan

P = LaneChangePlan
NOW = (P.STATUS_OK, P.STATUS_INFEASIBLE, P.STATUS_ERROR, P.STATUS_CANCELLED, P.STATUS_ABORTED)
LATER = (P.STATUS_INVALID_INPUT, P.STATUS_REJECTED, P.STATUS_EXPIRED)


def answer(request_id: int, status: int) -> Answer:
    return Answer(LaneChangePlan(request_id=request_id, status=status))


@pytest.mark.parametrize("status", NOW)
def test_an_answer_from_planning_or_a_cancel_leaves_at_once_behind_any_backlog(status):
    outbox = AnswerOutbox(10, 3, Rejections(lambda _: None))
    outbox.sort([answer(k, P.STATUS_REJECTED) for k in range(5)])
    assert [a.plan.request_id for a in outbox.sort([answer(99, status)])] == [99] and len(outbox) == 5


@pytest.mark.parametrize("backlog", [1, 2, 7, 50])
@pytest.mark.parametrize("per_turn", [1, 3, 100])
@pytest.mark.parametrize("refusals", [0, 1, 6, 60])
def test_refusals_leave_oldest_first_a_turn_at_a_time_and_overflow_drops_the_oldest(backlog, per_turn, refusals):
    warnings = []
    outbox = AnswerOutbox(backlog, per_turn, Rejections(warnings.append))
    statuses = [LATER[k % len(LATER)] for k in range(refusals)]
    assert outbox.sort([answer(k, s) for k, s in enumerate(statuses)]) == []
    kept = list(range(max(0, refusals - backlog), refusals))  # the newest `backlog`
    sent = []
    while len(outbox):
        turn = outbox.turn()
        assert 1 <= len(turn) <= per_turn
        sent += [a.plan.request_id for a in turn]
    assert sent == kept and outbox.turn() == []
    dropped = refusals - len(kept)
    assert outbox.rejections.counts.get("answer: refusal dropped unsent (backlog full)", 0) == dropped
    assert bool(warnings) == bool(dropped)


def test_a_backlog_or_turn_below_one_is_refused():
    for backlog, per_turn in ((0, 1), (1, 0)):
        with pytest.raises(ValueError, match="must be at least 1"):
            AnswerOutbox(backlog, per_turn, Rejections(lambda _: None))

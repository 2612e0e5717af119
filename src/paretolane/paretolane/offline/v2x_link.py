"""The RSU-vehicle link of the offline loops, in steps: requests up, answers down, each late or lost.

`StepLink` carries the receding-horizon protocol of the node graph (vehicle_sim's requests,
the RSU's answers, each answer naming the RSU's active plan by its revision) over the two
directions of an `lc_ros.v2x_channel` link. Without a channel it is the ideal link every loop
had: a request is taken the step it is sent, its answer acts `compute` later, no request is
asked again. What the vehicle does with what arrives is the node graph's rule: the first plan
only while its execution point is no more than `late_start` past (the lane change then starts at
once, tracked from where the plan is now; further past it asks again at once: the plan is stale),
an answer older than one already taken never, and no answer within `retry`, it asks again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from lc_ros.v2x_channel import DOWNLINK, UPLINK, ChannelSettings, V2xChannel

REQUEST, REPLAN = "request", "replan"  # the first plan's request; a receding replan's


@dataclass
class LinkCounts:
    """What happened on the link in one run."""

    requests: int = 0  # first-plan requests sent (1 on an ideal link)
    replans: int = 0  # replan requests sent
    lost_up: int = 0  # requests lost
    lost_down: int = 0  # answers lost
    stale: int = 0  # first plans that came more than late_start after their execution point (asked again)
    started_late: float = 0.0  # s the first plan taken came after its execution point
    late: int = 0  # answers older than one already taken (ignored)
    repaired: int = 0  # an answer of no change that carried a plan the vehicle had missed
    first_plan_at: float | None = None  # s, when the vehicle took its first plan


@dataclass
class StepLink:
    """The link in steps of `dt`: `compute` s from a request's arrival to its answer leaving the
    RSU (replans; the first plan is made at once, as the lockstep does); `retry` s without an
    answer before the vehicle asks for a first plan again (None: never); `late_start` s a first
    plan's execution point may have passed when it arrives."""

    dt: float
    compute: float
    channel: ChannelSettings = field(default_factory=ChannelSettings)
    seed: int = 1
    retry: float | None = None
    late_start: float = 0.0
    counts: LinkCounts = field(default_factory=LinkCounts)

    def __post_init__(self):
        self.up = V2xChannel(self.channel, self.seed, UPLINK)
        self.down = V2xChannel(self.channel, self.seed, DOWNLINK)
        self.compute_steps = round(self.compute / self.dt)
        self.retry_steps = None if self.retry is None else max(1, round(self.retry / self.dt))

    def step_of(self, t: float) -> int:
        """The first step at or after `t` (s from t0): when a loop acts on what arrived at t."""
        return math.ceil(t / self.dt - 1e-9)

    def send_request(self, k: int, kind: str) -> float | None:
        """When (s from t0) a request sent at step k reaches the RSU, or None: lost."""
        if kind == REQUEST:
            self.counts.requests += 1
        else:
            self.counts.replans += 1
        arrival = self.up.arrival(k * self.dt)
        if arrival is None:
            self.counts.lost_up += 1
        return arrival

    def send_answer(self, t: float, kind: str) -> int | None:
        """The step the answer to a request that reached the RSU at `t` reaches the vehicle (a replan's
        after its compute time), or None: lost."""
        arrival = self.down.arrival(t + (0.0 if kind == REQUEST else self.compute_steps * self.dt))
        if arrival is None:
            self.counts.lost_down += 1
            return None
        return self.step_of(arrival)

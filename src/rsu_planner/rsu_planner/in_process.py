"""The RSU in the caller's process: the planner service behind merge sequencing when the settings name
a merge order, reached by three calls (a batch of requests and the state they were made in, a
state alone, a cancel). The work zone's offline run and `replay --check` of a work-zone recording
hold one; the node graph's run reaches the rsu_planner node instead through the same three calls."""

from __future__ import annotations

from rsu_planner.merge_coordinator import MergeCoordinator, MergeSettings
from rsu_planner.service import PlannerService


class InProcessRsu:
    """The planner service (rsu_planner.service), behind merge sequencing (rsu_planner.merge_coordinator)
    when the settings name a merge order."""

    wants_every_state = False  # states without requests only to keep its clock current (a graph run sends each)

    def __init__(self, config: dict, settings: dict):
        self.service = PlannerService(config, settings, None, lambda _: None)
        ordered = settings["merge"]["order"] != "none"
        self.coordinator = MergeCoordinator(self.service, MergeSettings.of(settings)) if ordered else None

    def exchange(self, requests: list, state: bytes) -> tuple[list, list]:
        """`requests` (lc_msgs/LaneChangeRequest), then the state they were made in: the answers
        (rsu_planner.service.Answer) and the gap advice (rsu_planner.merge_coordinator.Advice)."""
        if self.coordinator is not None:
            answers = self.coordinator.on_requests(requests)
            more, advice = self.coordinator.on_state(state)
            return answers + more, advice
        answers = [answer for request in requests for answer in self.service.on_request(request)]
        return answers + self.service.on_state(state), []

    def state(self, state: bytes) -> None:
        """A state without requests: the RSU's clock kept current."""
        self.exchange([], state)

    def cancel(self, request) -> list:
        """A given-up plan's cancel request: its answers."""
        return self.service.on_request(request)

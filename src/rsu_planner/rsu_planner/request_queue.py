"""The RSU's queue of lane-change requests, without ROS: what waits, for how long, how much of
it one vehicle may hold, and in which order it is served.

Requests for the same vehicle, target lane and t0 form one entry (one plan answers them all,
each with its own request id); a request id sent again is held as a repeat of its entry (it
takes no place in the queue: a flood of duplicates cannot push other requests out). Served
order, once an entry's state has come: first come, first served by t0; at the same t0 the
vehicle furthest along the road first (the one nearest a closure has the least room left),
then arrival. The entries are planned one at a time in that order, each in the world that
the plans before it committed (rsu_planner.commitments).

What can never be planned is answered at once, never kept (docs/ROBUSTNESS.md):

- EXPIRED: its state is gone for good, or will never come: t0 before the newest state and
  not among the states kept (older than the oldest, or off the states' time grid), or more
  than `horizon` past the newest state after the clock went back (a new run).
- REJECTED: t0 more than `horizon` past the newest state; or its vehicle already holds
  `vehicle_share` entries; or the queue is full and its vehicle holds no fewer entries than
  any other. A full queue takes a request of a vehicle that holds fewer by evicting the
  latest entry of the vehicle holding the most (REJECTED too): no sender holds the queue.

The vehicle a request is for is its sender as far as the queue can tell (until the link is
signed, any process may claim any vehicle; a claimed vehicle that is not in the state is
answered INVALID_INPUT when its state comes, at most `horizon` later).
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

EXPIRED, REJECTED = "EXPIRED", "REJECTED"
MAX_IDS_PER_ENTRY = 100  # distinct request ids for one (vehicle, lane, t0); one more is refused


@dataclass
class Entry:
    """One (t0 ns, vehicle, target lane) and the requests that asked for it."""

    key: tuple[int, int, int]
    arrival: int
    requests: list = field(default_factory=list)  # distinct request ids, in arrival order
    repeats: dict[int, int] = field(default_factory=dict)  # request id -> copies sent again

    @property
    def t_ns(self) -> int:
        return self.key[0]

    @property
    def vehicle_id(self) -> int:
        return self.key[1]

    def answered_requests(self) -> Iterator:
        """Every request to answer, a repeated one as often as it came."""
        for request in self.requests:
            for _ in range(1 + self.repeats.get(request.request_id, 0)):
                yield request


@dataclass
class Refusal:
    """Requests the queue answers without a plan: EXPIRED or REJECTED, with the reason."""

    requests: list
    status: str
    reason: str


@dataclass
class StateClock:
    """The traffic states the planner keeps: the oldest and newest stamps (ns) and whether one
    is kept; `newest` None before the first state."""

    oldest: int | None
    newest: int | None
    kept: Callable[[int], bool]


class RequestQueue:
    def __init__(self, max_entries: int, vehicle_share: int, horizon_ns: int):
        self.max_entries, self.vehicle_share, self.horizon_ns = max_entries, vehicle_share, horizon_ns
        self.max_ids_per_entry = MAX_IDS_PER_ENTRY
        self.entries: dict[tuple[int, int, int], Entry] = {}
        self._arrivals = 0

    def __len__(self) -> int:
        return len(self.entries)

    def requests(self) -> list:
        """Every waiting request (each distinct id once)."""
        return [r for entry in self.entries.values() for r in entry.requests]

    def add(self, request, t_ns: int, clock: StateClock) -> list[Refusal]:
        """Queue `request` (its t0 as `t_ns`); what is refused: it, or the entry it evicts."""
        key = (t_ns, int(request.vehicle_id), int(request.target_lane))
        entry = self.entries.get(key)
        if entry is None:
            never = self._never_planned(t_ns, clock)
            if never is not None:
                return [Refusal([request], *never)]
            refused = self._make_room(key[1])
            if refused is not None and refused.requests == []:
                return [Refusal([request], REJECTED, refused.reason)]
            entry = self.entries[key] = Entry(key, self._arrivals)
            self._arrivals += 1
            if refused is not None:
                return [refused]
        if any(r.request_id == request.request_id for r in entry.requests):
            entry.repeats[request.request_id] = entry.repeats.get(request.request_id, 0) + 1
            return []
        if len(entry.requests) >= self.max_ids_per_entry:
            reason = f"{self.max_ids_per_entry} request ids already wait for vehicle {key[1]} at this t0"
            return [Refusal([request], REJECTED, reason)]
        entry.requests.append(request)
        return []

    def _never_planned(self, t_ns: int, clock: StateClock) -> tuple[str, str] | None:
        """(status, reason) for a t0 whose state is gone, will never come or is too far ahead."""
        if clock.newest is None:
            return None
        t0, newest = t_ns / 1e9, clock.newest / 1e9
        if t_ns > clock.newest + self.horizon_ns:
            return REJECTED, (
                f"t0 = {t0:.6g} s is more than {self.horizon_ns / 1e9:g} s (requests.horizon) "
                f"past the newest traffic state ({newest:.2f} s)"
            )
        if t_ns <= clock.newest and not clock.kept(t_ns):
            if t_ns < clock.oldest:
                why = f"is no longer kept (the oldest is {clock.oldest / 1e9:.2f} s)"
            else:
                why = f"never came (states are kept from {clock.oldest / 1e9:.2f} s, none at this t0)"
            return EXPIRED, f"the traffic state at t0 = {t0:.6g} s {why}; ask again"
        return None

    def _make_room(self, vehicle_id: int) -> Refusal | None:
        """None if a new entry of `vehicle_id` fits; else the entry evicted for it, or (no
        requests) the reason it does not fit."""
        held = Counter(entry.vehicle_id for entry in self.entries.values())
        if held[vehicle_id] >= self.vehicle_share:
            return Refusal([], REJECTED, f"vehicle {vehicle_id} already has {held[vehicle_id]} requests waiting "
                           f"(requests.vehicle_share)")  # fmt: skip
        if len(self.entries) < self.max_entries:
            return None
        most = max(held.values())
        if most <= held[vehicle_id]:  # taking another's place would be no fairer
            return Refusal([], REJECTED, f"{self.max_entries} requests already wait for their state (queue full)")
        candidates = (e for e in self.entries.values() if held[e.vehicle_id] == most)
        latest = max(candidates, key=lambda e: (e.t_ns, e.arrival))  # the least urgent of the largest holders
        del self.entries[latest.key]
        reason = f"evicted from the full queue: vehicle {latest.vehicle_id} held the most entries ({most})"
        return Refusal(list(latest.answered_requests()), REJECTED, reason)

    def expire(self, clock: StateClock) -> list[Refusal]:
        """Remove and return the entries that can no longer be planned now that `clock.newest`
        came (their state gone or never to come; too far ahead after the clock went back)."""
        refusals = []
        for entry in sorted(self.entries.values(), key=lambda e: (e.t_ns, e.arrival)):
            never = self._never_planned(entry.t_ns, clock)
            if never is not None:
                del self.entries[entry.key]
                status = EXPIRED if never[0] == REJECTED else never[0]  # accepted once, its time has passed
                refusals.append(Refusal(list(entry.answered_requests()), status, never[1]))
        return refusals

    def take_ready(self, has_state: Callable[[int], bool], position: Callable[[Entry], float]) -> list[Entry]:
        """Remove and return the entries whose state has come, in service order (see the module)."""
        ready = [entry for entry in self.entries.values() if has_state(entry.t_ns)]
        ready.sort(key=lambda entry: (entry.t_ns, -position(entry), entry.arrival))
        for entry in ready:
            del self.entries[entry.key]
        return ready

    def clear(self) -> None:
        self.entries.clear()

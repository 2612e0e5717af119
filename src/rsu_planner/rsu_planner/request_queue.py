"""The RSU's queue of lane-change requests, without ROS: what waits, and in which order it is served.

Requests for the same vehicle, target lane and t0 form one entry (one plan answers them all,
each with its own request id); a request id sent again is held as a repeat of its entry (it
takes no place in the queue: a flood of duplicates cannot push other requests out). Served
order, once an entry's state has come: first come, first served by t0; at the same t0 the
vehicle furthest along the road first (the one nearest a closure has the least room left),
then arrival. The entries are planned one at a time in that order, each in the world that
the plans before it committed (rsu_planner.commitments).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

MAX_ENTRIES = 100  # distinct (vehicle, lane, t0) waiting for their state; one more is refused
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


class RequestQueue:
    def __init__(self, max_entries: int = MAX_ENTRIES, max_ids_per_entry: int = MAX_IDS_PER_ENTRY):
        self.max_entries, self.max_ids_per_entry = max_entries, max_ids_per_entry
        self.entries: dict[tuple[int, int, int], Entry] = {}
        self._arrivals = 0

    def __len__(self) -> int:
        return len(self.entries)

    def requests(self) -> list:
        """Every waiting request (each distinct id once)."""
        return [r for entry in self.entries.values() for r in entry.requests]

    def add(self, request, t_ns: int) -> str | None:
        """Queue `request` (its t0 as `t_ns`); the reason it is refused, or None."""
        key = (t_ns, int(request.vehicle_id), int(request.target_lane))
        entry = self.entries.get(key)
        if entry is None:
            if len(self.entries) >= self.max_entries:
                return f"{self.max_entries} requests already wait for their state"
            entry = self.entries[key] = Entry(key, self._arrivals)
            self._arrivals += 1
        if any(r.request_id == request.request_id for r in entry.requests):
            entry.repeats[request.request_id] = entry.repeats.get(request.request_id, 0) + 1
            return None
        if len(entry.requests) >= self.max_ids_per_entry:
            return f"{self.max_ids_per_entry} request ids already wait for vehicle {key[1]} at this t0"
        entry.requests.append(request)
        return None

    def take_older_than(self, t_ns: int) -> list[Entry]:
        """Remove and return the entries for a t0 before `t_ns` (their state will not come), oldest first."""
        old = sorted((e for e in self.entries.values() if e.t_ns < t_ns), key=lambda e: (e.t_ns, e.arrival))
        for entry in old:
            del self.entries[entry.key]
        return old

    def take_ready(self, has_state: Callable[[int], bool], position: Callable[[Entry], float]) -> list[Entry]:
        """Remove and return the entries whose state has come, in service order (see the module)."""
        ready = [entry for entry in self.entries.values() if has_state(entry.t_ns)]
        ready.sort(key=lambda entry: (entry.t_ns, -position(entry), entry.arrival))
        for entry in ready:
            del self.entries[entry.key]
        return ready

    def clear(self) -> None:
        self.entries.clear()

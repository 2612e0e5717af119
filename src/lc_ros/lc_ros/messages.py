"""Conversions between lc_msgs and the core's arrays (imports the ROS types lazily).

Time: simulation times travel as integer nanoseconds (t0 + k dt rounded once), so stamps
match exactly between nodes. Positions: messages carry vehicle centres (x, y); the core
uses front bumpers (x_front = x + length/2 cos(heading)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from lc_ros import state_cdr
from lc_ros.state_cdr import NANOSECONDS

ROLE_AV_LC = 2  # lc_msgs/VehicleState.ROLE_AV_LC

MAX_VEHICLES = 10_000  # a TrafficState with more vehicles is rejected as oversized


def ns_from_seconds(t: float) -> int:
    return round(t * NANOSECONDS)


def seconds_from_ns(ns: int) -> float:
    return ns / NANOSECONDS


def stamp(ns: int):
    from builtin_interfaces.msg import Time

    return Time(sec=ns // NANOSECONDS, nanosec=ns % NANOSECONDS)


def ns_from_stamp(time_msg) -> int:
    return int(time_msg.sec) * NANOSECONDS + int(time_msg.nanosec)


def front_bumper(x, y, heading, length) -> tuple[np.ndarray, np.ndarray]:
    """The front bumper of vehicles whose centre is (x, y): half a length along the heading."""
    return x + 0.5 * length * np.cos(heading), y + 0.5 * length * np.sin(heading)


@dataclass
class Vehicles:
    """Per-vehicle arrays decoded from a TrafficState."""

    t_ns: int
    ids: np.ndarray
    lanes: np.ndarray
    roles: np.ndarray
    x: np.ndarray  # centre (m)
    y: np.ndarray
    heading: np.ndarray
    v: np.ndarray
    a: np.ndarray
    jerk: np.ndarray
    length: np.ndarray
    width: np.ndarray

    def index_of(self, vehicle_id: int) -> int:
        """The column of `vehicle_id`; ValueError naming it unless exactly one vehicle has that id."""
        where = np.flatnonzero(self.ids == vehicle_id)
        if where.size != 1:
            raise ValueError(f"vehicle {vehicle_id} not in the traffic state")
        return int(where[0])

    def one(self, index: int) -> Vehicles:
        """The arrays of one vehicle (length 1): what is derived from them (its front bumper) is
        computed as for that vehicle alone, to the bit (numpy's vectorised trigonometry may round
        otherwise with the array's length)."""
        pick = slice(index, index + 1)
        return Vehicles(self.t_ns, *(getattr(self, f.name)[pick] for f in fields(self)[1:]))

    @property
    def x_front(self) -> np.ndarray:
        return front_bumper(self.x, self.y, self.heading, self.length)[0]

    @property
    def y_front(self) -> np.ndarray:
        return front_bumper(self.x, self.y, self.heading, self.length)[1]


FIELDS = state_cdr.FIELDS  # a VehicleState's fields, in message order
FLOATS = state_cdr.FLOAT_FIELDS
INTEGERS = state_cdr.INTEGERS


def vehicles_from_msg(msg) -> Vehicles:
    """Decode a TrafficState message object; ValueError naming the problem if it is malformed."""
    if len(msg.vehicles) > MAX_VEHICLES:
        raise ValueError(f"oversized TrafficState: {len(msg.vehicles)} vehicles > {MAX_VEHICLES}")
    columns = {name: np.array([getattr(vehicle, name) for vehicle in msg.vehicles]) for name in FIELDS}
    return _checked(ns_from_stamp(msg.header.stamp), columns)


def vehicles_from_cdr(data: bytes) -> Vehicles:
    """Decode a TrafficState's serialized (CDR) bytes; ValueError naming the problem if malformed."""
    t_ns, _, columns = state_cdr.decode(data, MAX_VEHICLES)
    return _checked(t_ns, columns)


def vehicle_from_cdr(data: bytes, vehicle_id: int) -> Vehicles:
    """One vehicle of a TrafficState's CDR bytes, checked as `vehicles_from_cdr` checks every one
    (its own fields only: another vehicle's bad value does not hide it)."""
    t_ns, _, columns = state_cdr.decode(data, MAX_VEHICLES)
    where = np.flatnonzero(columns["id"] == vehicle_id)
    if where.size != 1:
        raise ValueError(f"vehicle {vehicle_id} not in the traffic state")
    return _checked(t_ns, {name: values[where] for name, values in columns.items()})


def _checked(t_ns: int, columns: dict[str, np.ndarray]) -> Vehicles:
    floats = np.array([columns[name] for name in FLOATS], float).reshape(len(FLOATS), -1)  # (8, n)
    bad = ~np.isfinite(floats)
    if bad.any():
        field = np.flatnonzero(bad.any(axis=1))[0]  # the first field in message order, its first vehicle
        vehicle = np.flatnonzero(bad[field])[0]
        raise ValueError(f"non-finite {FLOATS[field]} for vehicle {int(columns['id'][vehicle])}")
    return Vehicles(
        t_ns,
        np.asarray(columns["id"], np.int64),
        np.asarray(columns["lane"], np.int64),
        np.asarray(columns["role"], np.int64),
        *floats,
    )


def state_columns(ids, lanes, roles, x_front, y, heading, v, a, jerk, length, width) -> dict[str, np.ndarray]:
    """A TrafficState's per-vehicle columns (FIELDS) from the core's arrays: the front bumper
    (x_front, y) is converted to the centre."""
    heading = np.asarray(heading, float)
    length = np.asarray(length, float)
    return {
        "id": np.asarray(ids),
        "lane": np.asarray(lanes),
        "role": np.asarray(roles),
        "x": np.asarray(x_front, float) - 0.5 * length * np.cos(heading),
        "y": np.asarray(y, float) - 0.5 * length * np.sin(heading),
        "heading": heading,
        "v": np.asarray(v, float),
        "a": np.asarray(a, float),
        "jerk": np.asarray(jerk, float),
        "length": length,
        "width": np.asarray(width, float),
    }


STATE_FRAME = "road"  # frame_id of every TrafficState and marker


def traffic_state_cdr(t_ns: int, columns: dict[str, np.ndarray]) -> bytes:
    """The serialized TrafficState (what the simulator publishes) of `state_columns`."""
    return state_cdr.encode(t_ns, STATE_FRAME, columns)


def traffic_state_msg(t_ns: int, columns: dict[str, np.ndarray]):
    """The same TrafficState as a message object (the reference `traffic_state_cdr` is tested against)."""
    from lc_msgs.msg import TrafficState, VehicleState

    msg = TrafficState()
    msg.header.stamp = stamp(t_ns)
    msg.header.frame_id = STATE_FRAME
    msg.vehicles = [
        VehicleState(**{name: (int if name in INTEGERS else float)(columns[name][k]) for name in FIELDS})
        for k in range(len(columns["id"]))
    ]
    return msg


BOX_HEIGHT, BOX_CENTRE_HEIGHT = 1.5, 0.75  # m: the vehicles' boxes in the markers
ROLE_COLOURS = {
    0: (0.1, 0.1, 0.1),
    1: (0.12, 0.47, 0.71),
    2: (0.84, 0.15, 0.16),
    3: (0.6, 0.6, 0.6),
}  # HV, AV, AV_LC, stopped


class VehicleMarkers:
    """visualization_msgs/MarkerArray of the vehicles as boxes coloured by role (HV, AV, AV_LC, stopped).

    AV_LC is a CUBE with its heading; every other vehicle drives straight along its lane, so
    the vehicles of one role and size are one CUBE_LIST (a point per vehicle). One Marker
    per vehicle made the markers the largest cost of the simulator's publishing (about
    0.25 ms a step to serialise ~20 of them); these are a few. Markers and points are kept
    and refilled each step (publish() serialises at once, so reuse is safe).
    """

    def __init__(self) -> None:
        self._lists: dict[tuple[int, float, float], object] = {}  # (role, length, width) -> CUBE_LIST
        self._points: dict[tuple[int, float, float], list] = {}  # the Points each list has used
        self._av_lc = None

    def __call__(self, t_ns: int, columns: dict[str, np.ndarray]):
        """The MarkerArray of one step's `state_columns`, stamped t_ns in the road frame."""
        from geometry_msgs.msg import Point
        from std_msgs.msg import Header
        from visualization_msgs.msg import Marker, MarkerArray

        for marker in self._lists.values():
            marker.points = []
        header = Header(stamp=stamp(t_ns), frame_id=STATE_FRAME)
        av_lc = None
        rows = zip(*(columns[name].tolist() for name in ("role", "x", "y", "heading", "length", "width")), strict=True)
        for role, x, y, heading, length, width in rows:
            if role == ROLE_AV_LC:
                av_lc = self._av_lc = self._av_lc or _box(Marker(), Marker.CUBE, "av_lc", 0, role)
                av_lc.pose.position.x, av_lc.pose.position.y = x, y
                av_lc.pose.orientation.z = math.sin(heading / 2)
                av_lc.pose.orientation.w = math.cos(heading / 2)
                av_lc.scale.x, av_lc.scale.y = length, width
                continue
            key = (role, length, width)
            marker = self._lists.get(key)
            if marker is None:
                marker = self._lists[key] = _box(Marker(), Marker.CUBE_LIST, "vehicles", len(self._lists), role)
                marker.scale.x, marker.scale.y = length, width
                self._points[key] = []
            pool = self._points[key]
            if len(marker.points) == len(pool):
                pool.append(Point(z=BOX_CENTRE_HEIGHT))
            point = pool[len(marker.points)]
            point.x, point.y = x, y
            marker.points.append(point)
        markers = MarkerArray()
        for marker in (*self._lists.values(), *([av_lc] if av_lc is not None else [])):
            marker.header = header
            markers.markers.append(marker)
        return markers


def _box(marker, kind: int, namespace: str, marker_id: int, role: int):
    """A box marker's fixed fields: type, namespace and id, height, the role's opaque colour."""
    marker.ns, marker.id, marker.type, marker.action = namespace, marker_id, kind, marker.ADD
    marker.scale.z, marker.color.a = BOX_HEIGHT, 1.0
    marker.color.r, marker.color.g, marker.color.b = ROLE_COLOURS.get(role, (1.0, 0.0, 1.0))
    if kind == marker.CUBE:
        marker.pose.position.z = BOX_CENTRE_HEIGHT
    else:  # a list's points carry the positions; its pose is the identity
        marker.pose.orientation.w = 1.0
    return marker

"""Conversions between lc_msgs and the core's arrays (imports the ROS types lazily).

Time: simulation times travel as integer nanoseconds (t0 + k dt rounded once), so stamps
match exactly between nodes. Positions: messages carry vehicle centres (x, y); the core
uses front bumpers (x_front = x + length/2 cos(heading)).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np

NANOSECONDS = 1_000_000_000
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


# where the sim-time stamp is in a message's CDR bytes (after the 4-byte encapsulation header)
STAMP_FIRST = 4  # the first field is a builtin_interfaces/Time (a Header's stamp, or /clock's)
STAMP_OF_FIRST_ELEMENT = 8  # a sequence of stamped messages (MarkerArray): after its uint32 length


def header_stamp_ns(data: bytes, offset: int = STAMP_FIRST) -> int | None:
    """The builtin_interfaces/Time at `offset` of serialized (CDR) bytes, little or big endian.

    None if the bytes are too short, or for STAMP_OF_FIRST_ELEMENT an empty sequence: what a
    node that keeps messages serialized (the recorder, the planner's states) reads unparsed.
    """
    if len(data) < offset + 8:
        return None
    endian = "<" if data[1] == 1 else ">"
    if offset == STAMP_OF_FIRST_ELEMENT and struct.unpack_from(f"{endian}I", data, STAMP_FIRST)[0] == 0:
        return None
    sec, nanosec = struct.unpack_from(f"{endian}iI", data, offset)
    return sec * NANOSECONDS + nanosec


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

    @property
    def x_front(self) -> np.ndarray:
        return front_bumper(self.x, self.y, self.heading, self.length)[0]

    @property
    def y_front(self) -> np.ndarray:
        return front_bumper(self.x, self.y, self.heading, self.length)[1]

    def index(self, vehicle_id: int) -> int:
        where = np.flatnonzero(self.ids == vehicle_id)
        if where.size != 1:
            raise ValueError(f"vehicle {vehicle_id} not in the traffic state")
        return int(where[0])


FIELDS = ("id", "lane", "role", "x", "y", "heading", "v", "a", "jerk", "length", "width")


def vehicles_from_msg(msg) -> Vehicles:
    """Decode a TrafficState; ValueError naming the problem if it is malformed."""
    if len(msg.vehicles) > MAX_VEHICLES:
        raise ValueError(f"oversized TrafficState: {len(msg.vehicles)} vehicles > {MAX_VEHICLES}")
    return _decoded(msg.header.stamp, msg.vehicles)


def vehicle_from_msg(msg, vehicle_id: int) -> Vehicles:
    """One vehicle of a TrafficState, checked as `vehicles_from_msg` checks every one (what
    the tracker needs each step; decoding the whole state cost it about 70 us a step)."""
    if len(msg.vehicles) > MAX_VEHICLES:
        raise ValueError(f"oversized TrafficState: {len(msg.vehicles)} vehicles > {MAX_VEHICLES}")
    found = [vehicle for vehicle in msg.vehicles if vehicle.id == vehicle_id]
    if len(found) != 1:
        raise ValueError(f"vehicle {vehicle_id} not in the traffic state")
    return _decoded(msg.header.stamp, found)


def _decoded(stamp, vehicle_list) -> Vehicles:
    columns = {name: np.array([getattr(vehicle, name) for vehicle in vehicle_list]) for name in FIELDS}
    for name in ("x", "y", "heading", "v", "a", "jerk", "length", "width"):
        values = columns[name].astype(float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise ValueError(f"non-finite {name} for vehicle {int(columns['id'][bad[0]])}")
    return Vehicles(
        ns_from_stamp(stamp),
        columns["id"].astype(np.int64),
        columns["lane"].astype(np.int64),
        columns["role"].astype(np.int64),
        *(columns[name].astype(float) for name in ("x", "y", "heading", "v", "a", "jerk", "length", "width")),
    )


def scene_from_message(msg, av_lc_id: int, target_lane: int, drivers: dict, stage1_leader: str = "obstacle"):
    """A vehicle_sim Scene from a TrafficState (validated; ValueError or SceneInputError naming the problem)."""
    from vehicle_sim.scenario import scene_from_vehicles

    v = vehicles_from_msg(msg)
    return scene_from_vehicles(
        seconds_from_ns(v.t_ns),
        v.ids,
        v.lanes,
        v.roles,
        v.x_front,
        v.v,
        v.a,
        v.jerk,
        v.length,
        v.width,
        av_lc_id,
        target_lane,
        drivers,
        stage1_leader,
    )


PLAN_STATUS_OK = 0  # lc_msgs/LaneChangePlan.STATUS_OK
PLAN_TIME_TOLERANCE = 1e-9  # s: a plan may not start before its t0 by more than rounding


def plan_problem(msg) -> str | None:
    """What is wrong with a LaneChangePlan a node would act on, or None when it is usable.

    Every plan needs a finite t0; a feasible one (STATUS_OK) also finite, ordered times
    t0 <= t_start < t_end and finite quintic coefficients.
    """
    if not math.isfinite(msg.t0):
        return f"non-finite t0 {msg.t0}"
    if msg.status != PLAN_STATUS_OK:
        return None
    if not (math.isfinite(msg.t_start) and math.isfinite(msg.t_end)):
        return f"non-finite t_start {msg.t_start} or t_end {msg.t_end}"
    if not msg.t0 - PLAN_TIME_TOLERANCE <= msg.t_start < msg.t_end:
        return f"times out of order: t0 {msg.t0}, t_start {msg.t_start}, t_end {msg.t_end}"
    if not all(math.isfinite(c) for c in (*msg.x_coeffs, *msg.y_coeffs)):
        return "non-finite quintic coefficients"
    return None


def traffic_state_msg(t_ns: int, ids, lanes, roles, x_front, y, heading, v, a, jerk, length, width):
    """A TrafficState from per-vehicle arrays (x_front is converted to the centre)."""
    from lc_msgs.msg import TrafficState, VehicleState

    msg = TrafficState()
    msg.header.stamp = stamp(t_ns)
    msg.header.frame_id = "road"
    vehicles = []
    for k in range(len(ids)):
        vehicles.append(
            VehicleState(
                id=int(ids[k]),
                lane=int(lanes[k]),
                role=int(roles[k]),
                x=float(x_front[k] - 0.5 * length[k] * math.cos(heading[k])),
                y=float(y[k] - 0.5 * length[k] * math.sin(heading[k])),
                heading=float(heading[k]),
                v=float(v[k]),
                a=float(a[k]),
                jerk=float(jerk[k]),
                length=float(length[k]),
                width=float(width[k]),
            )
        )
    msg.vehicles = vehicles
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

    def __call__(self, state_msg):
        from geometry_msgs.msg import Point
        from visualization_msgs.msg import Marker, MarkerArray

        from lc_msgs.msg import VehicleState

        for marker in self._lists.values():
            marker.points = []
        av_lc = None
        for vehicle in state_msg.vehicles:
            if vehicle.role == VehicleState.ROLE_AV_LC:
                av_lc = self._av_lc = self._av_lc or _box(Marker(), Marker.CUBE, "av_lc", 0, vehicle.role)
                av_lc.pose.position.x, av_lc.pose.position.y = vehicle.x, vehicle.y
                av_lc.pose.orientation.z = math.sin(vehicle.heading / 2)
                av_lc.pose.orientation.w = math.cos(vehicle.heading / 2)
                av_lc.scale.x, av_lc.scale.y = vehicle.length, vehicle.width
                continue
            key = (int(vehicle.role), vehicle.length, vehicle.width)
            marker = self._lists.get(key)
            if marker is None:
                marker = self._lists[key] = _box(Marker(), Marker.CUBE_LIST, "vehicles", len(self._lists), key[0])
                marker.scale.x, marker.scale.y = vehicle.length, vehicle.width
                self._points[key] = []
            pool = self._points[key]
            if len(marker.points) == len(pool):
                pool.append(Point(z=BOX_CENTRE_HEIGHT))
            point = pool[len(marker.points)]
            point.x, point.y = vehicle.x, vehicle.y
            marker.points.append(point)
        markers = MarkerArray()
        for marker in (*self._lists.values(), *([av_lc] if av_lc is not None else [])):
            marker.header = state_msg.header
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

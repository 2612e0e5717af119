"""A scene as a SUMO scenario: the network, the vTypes and the vehicles' departures (no libsumo).

The road frame of this project (x along the road, front bumper; y lateral, 0 = origin-lane
centre, + towards the target lane) maps onto a route of straight SUMO edges along +x: lane 0
of each is the origin lane, lane 1 the target lane, SUMO x = road x (the network is built
without SUMO's offset normalisation) and y = road y + the y of lane 0's centre. A built road
is cut into edges of `segment_length`: SUMO's sublane model slows down with the vehicles on
one edge (1003 vehicles: 150 ms per step on one 70 km edge, 13 ms on 1 km edges). Every vehicle gets a vType of its
own (drivers may differ per vehicle):

- AVs and AV_LC: SUMO's IDM (`carFollowModel="IDM"`) at the vehicle's IDM values (accel = A,
  decel = b, tau = T, minGap = s0, delta, maxSpeed = v0); SUMO's IDM has no s1 term and no
  constant-acceleration heuristic (this project's `acc` model), so both are stated in the log.
- HVs: SUMO's Krauss model (its default, Krauss 1998) with the HV's accel, decel, length,
  width and desired speed, `sigma` from the settings (0: deterministic), the reaction time as
  SUMO's action step (`actionStepLength`: a decision every tau, acceleration held between) and
  its headway `tau` chosen so that Krauss's equilibrium gap (minGap + v tau) is the gap the
  vehicle keeps at t0 (the LCM's equilibrium after the warm-up).
- Vehicle 1 and the stopped vehicles: speeds set from outside (TraCI), like the builtin's
  EXTERNAL vehicles.
"""

from __future__ import annotations

import subprocess
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError

from vehicle_sim.parameters import HV
from vehicle_sim.road import (
    ORIGIN_LANE,
    RAMP_LANE,
    ROLE_AV,
    ROLE_HV,
    TARGET_LANE,
)

BUILT_EDGE = "road"  # the built road's edges: road0, road1, ... along +x
SUMO_LANE = {ORIGIN_LANE: 0, TARGET_LANE: 1}  # this project's lane -> the SUMO lane index on `edge`
LANE_OF_SUMO = {index: lane for lane, index in SUMO_LANE.items()}
HEADWAY_RANGE = (0.5, 5.0)  # s: Krauss tau kept to a plausible driver's


def sumo_id(vehicle_id: int) -> str:
    return str(int(vehicle_id))


def build_network(settings: dict, folder: Path, x_start: float, x_end: float, lane_width: float) -> Path:
    """The network file: the given .net.xml, a .nod/.edg pair built by netconvert, or a straight
    two-lane road from x_start to x_end (m); ConfigError naming a missing file or netconvert's message."""
    network = settings["network"]
    if network.endswith(".net.xml"):
        path = Path(network)
        if not path.is_file():
            raise ConfigError(f"sumo.network: {path}: no such file")
        return path
    folder.mkdir(parents=True, exist_ok=True)
    if network:
        if not network.endswith(".nod.xml"):
            raise ConfigError(f"sumo.network: {network}: allowed a .net.xml, a .nod.xml (with sumo.edges) or ''")
        if not settings["edges"]:
            raise ConfigError(f"sumo.edges: (empty): a .nod.xml network ({network}) needs its .edg.xml")
        nodes, edges = Path(network), Path(settings["edges"])
        for key, path in (("network", nodes), ("edges", edges)):
            if not path.is_file():
                raise ConfigError(f"sumo.{key}: {path}: no such file")
    else:
        nodes, edges = folder / "road.nod.xml", folder / "road.edg.xml"
        cuts = [*np.arange(x_start, x_end, settings["segment_length"]), x_end]
        lanes = 2 + settings["extra_lanes"]
        nodes.write_text(
            "<nodes>\n" + "".join(f'  <node id="n{k}" x="{x:.3f}" y="0"/>\n' for k, x in enumerate(cuts)) + "</nodes>\n"
        )
        edges.write_text(
            "<edges>\n"
            + "".join(
                f'  <edge id="{BUILT_EDGE}{k}" from="n{k}" to="n{k + 1}" numLanes="{lanes}" speed="60" '
                f'width="{lane_width:g}"/>\n'
                for k in range(len(cuts) - 1)
            )
            + "</edges>\n"
        )
    return netconvert(nodes, edges, folder / "road.net.xml", "sumo.network")


def netconvert(nodes: Path, edges: Path, out: Path, key: str, connections: Path | None = None) -> Path:
    """netconvert nodes + edges (+ lane `connections`) into `out` along the road frame's x (no offset
    normalisation, no turnarounds or internal links); ConfigError under `key` with netconvert's message."""
    extra = ["-x", str(connections)] if connections is not None else []
    result = subprocess.run(
        [sumo_binary("netconvert"), "-n", str(nodes), "-e", str(edges), *extra, "-o", str(out),
         "--offset.disable-normalization", "--no-turnarounds", "--no-internal-links", "--no-warnings"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    if result.returncode != 0:
        message = (result.stderr.strip().splitlines() or ["no message"])[-1]
        raise ConfigError(f"{key}: netconvert failed on {nodes}, {edges}: {message}")
    return out


def sumo_binary(name: str) -> str:
    """The eclipse-sumo wheel's binary (the venv's bin), else the one on PATH."""
    import sumo  # the eclipse-sumo wheel

    candidate = Path(sumo.SUMO_HOME) / "bin" / name
    return str(candidate) if candidate.is_file() else name


@dataclass
class RoadLayout:
    """The route's edges along +x: their ids and x where each starts and ends, lane 0's y, the lane width."""

    edges: list[str]
    starts: np.ndarray
    ends: np.ndarray
    y0: float
    lane_width: float

    def edge_at(self, x: float) -> int | None:
        """Index of the edge holding road position x, None off the route."""
        k = int(np.searchsorted(self.starts, x, side="right")) - 1
        return k if k >= 0 and x <= self.ends[k] + 1e-9 else None


def road_layout(network: Path, route: str) -> RoadLayout:
    """The route's layout read from the network file ('' = the built road's edges); ConfigError if
    an edge is missing, not straight along +x, not contiguous with the one before, or has no target
    lane (fewer than 2 lanes)."""
    try:
        root = ET.parse(network).getroot()
    except (ET.ParseError, OSError) as error:
        raise ConfigError(f"sumo.network: {network}: not a SUMO network ({error})") from None
    ids = [e.get("id", "") for e in root.findall("edge")]
    built = [name for name in ids if name.startswith(BUILT_EDGE) and name[len(BUILT_EDGE) :].isdigit()]
    names = route.split() or sorted(built, key=lambda name: int(name[len(BUILT_EDGE) :]))
    if not names:
        raise ConfigError(f"sumo.route: (empty) and {network} is not a built road; name the edges the scene drives on")
    starts, ends, ys = [], [], []
    for name in names:
        found = root.find(f"./edge[@id='{name}']")
        if found is None:
            raise ConfigError(f"sumo.route: {name!r} is not an edge of {network}")
        lanes = sorted(found.findall("lane"), key=lambda lane: int(lane.get("index")))
        if len(lanes) < 2:
            raise ConfigError(
                f"sumo.route: edge {name!r} in {network} has {len(lanes)} lane(s); the target lane needs 2"
            )
        shapes = [
            np.array([[float(c) for c in p.split(",")[:2]] for p in lane.get("shape").split()]) for lane in lanes[:2]
        ]
        if any(np.ptp(q[:, 1]) > 1e-6 or q[-1, 0] <= q[0, 0] for q in shapes):
            raise ConfigError(f"sumo.route: edge {name!r} in {network} is not straight along +x (the road frame's x)")
        starts.append(shapes[0][0, 0])
        ends.append(shapes[0][-1, 0])
        ys.append((shapes[0][0, 1], shapes[1][0, 1]))
    if np.ptp([y[0] for y in ys]) > 1e-6 or np.ptp([y[1] for y in ys]) > 1e-6:
        raise ConfigError(f"sumo.route: the lanes of {names[0]!r} .. {names[-1]!r} are not at one lateral position")
    return RoadLayout(names, np.array(starts), np.array(ends), ys[0][0], ys[0][1] - ys[0][0])


def role_of_type(type_id: str) -> int:
    """A SUMO vehicle's role by its vType id: AV if it starts with 'av' (any case), else HV."""
    return ROLE_AV if type_id.lower().startswith("av") else ROLE_HV


def krauss_headway(gap: float, speed: float, min_gap: float, fallback: float) -> float:
    """Krauss's tau for which its equilibrium gap minGap + v tau is `gap` at `speed` (s)."""
    if speed < 1.0:
        return fallback
    return float(np.clip((gap - min_gap) / speed, *HEADWAY_RANGE))


def write_routes(scene, folder: Path, road: RoadLayout, dt: float, settings: dict, seed: int) -> Path:
    """vTypes (one per vehicle) and the vehicles departing at SUMO time 0 where the scene has them
    at t0 (on the route's edge under them, to its end); the file a user can open with sumo-gui
    beside the network, with `background_density` vehicles per km on each extra lane. ConfigError
    if a vehicle is off the route."""
    p, s, hv_sigma = scene.params, scene.state, settings["hv_sigma"]
    root = ET.Element("routes")
    first_edge = []
    for i, vehicle_id in enumerate(scene.ids):
        k = road.edge_at(s.x[i])
        if k is None or s.x[i] - p.length[i] < road.starts[0]:
            raise ConfigError(
                f"sumo.route: vehicle {int(vehicle_id)} at x = {s.x[i]:.1f} m is off the route "
                f"({road.starts[0]:.1f} .. {road.ends[-1]:.1f} m)"
            )
        first_edge.append(k)
    for k in sorted(set(first_edge)):
        ET.SubElement(root, "route", id=f"from{k}", edges=" ".join(road.edges[k:]))
    ET.SubElement(root, "route", id=BUILT_EDGE, edges=" ".join(road.edges))  # the whole route, for `routes`' flows
    gaps, target = _gaps_ahead(scene), set(scene.target_lane)
    for i, vehicle_id in enumerate(scene.ids):
        vid = sumo_id(vehicle_id)
        common = {
            "id": f"t{vid}", "length": f"{p.length[i]:g}", "width": f"{p.width[i]:g}",
            "emergencyDecel": f"{p.emergency_decel[i]:g}", "speedFactor": "1", "speedDev": "0",
        }  # fmt: skip
        if i in target and scene.classes[i] == HV:
            tau = krauss_headway(gaps[i], s.v[i], p.jam_distance[i], p.reaction_time[i])
            action_step = max(round(p.reaction_time[i] / dt), 1) * dt  # SUMO's: a whole number of steps
            attrs = common | {
                "carFollowModel": "Krauss", "accel": f"{p.max_accel[i]:g}", "decel": f"{p.decel[i]:g}",
                "sigma": f"{hv_sigma:g}", "tau": f"{tau:.6g}", "minGap": f"{p.jam_distance[i]:g}",
                "maxSpeed": f"{p.desired_speed[i]:g}", "actionStepLength": f"{action_step:g}",
            }  # fmt: skip
        else:  # AVs, AV_LC (IDM before and after its lane change), vehicle 1 and the stopped ones (speeds set)
            attrs = common | {
                "carFollowModel": "IDM", "accel": f"{p.max_accel[i]:g}", "decel": f"{p.comfort_decel[i]:g}",
                "tau": f"{p.time_headway[i]:g}", "minGap": f"{p.jam_distance[i]:g}", "delta": f"{p.delta[i]:g}",
                "stepping": f"{dt:g}", "maxSpeed": f"{max(p.desired_speed[i], 0.1):g}",
            }  # fmt: skip
        ET.SubElement(root, "vType", attrs)
    for i, vehicle_id in enumerate(scene.ids):
        lane = int(scene.lanes[i])
        if lane == RAMP_LANE:
            raise ConfigError("fault: a vehicle on the on-ramp; the sumo backend has two lanes")
        ET.SubElement(
            root, "vehicle", id=sumo_id(vehicle_id), type=f"t{sumo_id(vehicle_id)}", route=f"from{first_edge[i]}",
            depart="0", departLane=str(SUMO_LANE[lane]), departPos=f"{s.x[i] - road.starts[first_edge[i]]:.6f}",
            departSpeed=f"{s.v[i]:.6f}",
            insertionChecks="none",
        )  # fmt: skip
    _background_fill(root, road, settings, seed)
    path = folder / "scene.rou.xml"
    ET.indent(root)
    path.write_text(ET.tostring(root, encoding="unicode") + "\n")
    return path


def _background_fill(root, road: RoadLayout, settings: dict, seed: int) -> None:
    """Vehicles spread along each extra lane at t0 (`background_density` per km, spacing jittered
    by a quarter, seeded), on SUMO's default passenger vType with IDM (AVs) or Krauss (HVs,
    sigma 0), at `background_speed`; they keep their lane."""
    density, speed = settings["background_density"], settings["background_speed"]
    if density <= 0 or settings["extra_lanes"] == 0:
        return
    rng = np.random.default_rng(seed)
    for type_id, model in (("av_background", "IDM"), ("hv_background", "Krauss")):
        ET.SubElement(root, "vType", id=type_id, carFollowModel=model, sigma="0", speedDev="0", maxSpeed=f"{speed:g}")
    spacing = 1000.0 / density
    for lane in range(2, 2 + settings["extra_lanes"]):
        xs = np.arange(road.starts[0] + spacing, road.ends[-1] - spacing, spacing)
        xs = xs + rng.uniform(-0.25, 0.25, xs.size) * spacing
        for k, x in enumerate(xs):
            edge = road.edge_at(x)
            kind = "av_background" if rng.random() < settings["background_av_share"] else "hv_background"
            ET.SubElement(
                root, "vehicle", id=f"background.{lane}.{k}", type=kind, route=f"from{edge}", depart="0",
                departLane=str(lane), departPos=f"{x - road.starts[edge]:.3f}", departSpeed=f"{speed:g}",
                insertionChecks="none",
            )  # fmt: skip
            if root.find(f"./route[@id='from{edge}']") is None:
                root.insert(0, ET.Element("route", id=f"from{edge}", edges=" ".join(road.edges[edge:])))


def _gaps_ahead(scene) -> np.ndarray:
    """Net gap (m) of each vehicle to the vehicle ahead in its lane at t0 (inf: none)."""
    s, p = scene.state, scene.params
    gaps = np.full(s.x.shape[0], np.inf)
    for lane in np.unique(scene.lanes):
        members = np.flatnonzero(scene.lanes == lane)
        order = members[np.argsort(-s.x[members])]
        gaps[order[1:]] = s.x[order[:-1]] - p.length[order[:-1]] - s.x[order[1:]]
    return gaps


def road_extent(scene, config: dict, settings: dict) -> tuple[float, float]:
    """(x_start, x_end) of the built road: behind the last vehicle's rear, beyond the farthest any
    vehicle can drive by the scenario's end at its desired speed (or its speed, if higher)."""
    s, p = scene.state, scene.params
    x_start = float(np.min(s.x - p.length)) - settings["road_behind"]
    reach = (config["duration"] - s.t) * float(np.max(np.maximum(p.desired_speed, s.v)))
    return x_start, float(np.max(s.x)) + max(reach, 0.0) + settings["road_ahead_margin"]

"""The work-zone bottleneck as SUMO files (no libsumo): its parameters, network and demand.

A straight motorway along +x whose right lane (SUMO lane 0, the RSU's origin lane) is closed
for `closure.length` from `closure.start`: the road is cut into edges, the closure's edge
disallows lane 0 (netconvert then connects nothing into it: lane 0 ends at the closure, a
vehicle on it must change lanes or stop), and lane 0 opens again after it. Demand: Poisson
arrivals drawn from the run's seed (`arrivals`: time, kind, lane; the same for every arm, so
that arms compare on the same traffic — common random numbers) of HVs (Krauss, SUMO's
lane-change model) and AVs (SUMO's IDM at drivers.yaml's AV values). The capacity road
(`build_network(..., CAPACITY)`) has only the zone's open lanes and no closure: its saturated
discharge is the reference C1; the zipper road (`ZIPPER`) ends lane 0 at SUMO's zipper
junction. Which AVs SUMO or the RSU lets merge is the experiment's
(paretolane.offline.workzone_run).
"""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError, Field, load_config

from vehicle_sim.sumo_scenario import netconvert

CONFIG_FILE = Path(__file__).parent / "config" / "workzone.yaml"
ZONE_EDGE = "zone"

WORKZONE_SCHEMA = {
    "road": {
        "length": Field(float, 3500.0, "m", "from the entry to the exit", 1000.0, 20000.0),
        "lanes": Field(int, 2, "", "lanes (the rightmost, SUMO lane 0, closes)", 2, 3),
        "lane_width": Field(float, 3.5, "m", "lane width (the planner's D0)", 2.5, 5.0),
        "speed_limit": Field(float, 30.0, "m/s", "on every lane", 5.0, 60.0),
        "segment_length": Field(
            float, 500.0, "m", "length of each SUMO edge (the sublane model is per edge)", 100.0, 5000.0
        ),
    },
    "closure": {
        "start": Field(float, 2500.0, "m", "where lane 0 ends", 500.0, 19000.0),
        "length": Field(float, 500.0, "m", "closed length", 50.0, 5000.0),
    },
    "detector_offset": Field(float, 100.0, "m", "discharge detector downstream of the closure's end", 0.0, 2000.0),
    "demand": {
        "flow": Field(float, 1800.0, "veh/h", "vehicles entering, over all lanes", 60.0, 6000.0),
        "av_share": Field(float, 0.5, "", "share of AVs", 0.0, 1.0),
    },
    "capacity": {
        "demand": Field(
            float, 3600.0, "veh/h", "the capacity run's demand, above what the open lanes carry", 600.0, 20000.0
        ),
    },
    "simulation": {
        "duration": Field(float, 1200.0, "s", "simulated time", 60.0, 86400.0),
        "warmup": Field(float, 300.0, "s", "before the measurement window (discharge, travel times)", 0.0, 86400.0),
        "dt": Field(float, 0.1, "s", "SUMO's step", 0.01, 1.0),
        "lateral_resolution": Field(
            float, 0.5, "m", "SUMO's sublane width (its SL2015 lane changes); 0 = no sublanes (LC2013)", 0.0, 3.5
        ),
        "lane_change_duration": Field(
            float,
            3.0,
            "s",
            "without sublanes: SUMO's lane changes take this long, the changer in both lanes "
            "(LC2013's continuous lane change); 0 = instant",
            0.0,
            10.0,
        ),
        "sample_interval": Field(float, 1.0, "s", "between the heatmap's samples", 0.1, 60.0),
    },
    "coordination": {
        "distance": Field(
            float, 400.0, "m", "before the closure from which an AV on lane 0 asks the RSU", 50.0, 5000.0
        ),
        "retry_interval": Field(float, 2.0, "s", "between requests of an AV without a plan", 0.1, 60.0),
        "fallback_distance": Field(
            float,
            40.0,
            "m",
            "before the closure from which an AV still without a plan merges by SUMO's model",
            0.0,
            1000.0,
        ),
        "selection_radius": Field(float, 300.0, "m", "the planner's selection radius", 50.0, 5000.0),
        "obstacle_length": Field(
            float, 5.0, "m", "the closure as the planner sees it: a stopped vehicle this long at its start", 1.0, 50.0
        ),
        "planner_overrides": Field(list, [], "", "planner.yaml overrides for the work zone (key=value strings)"),
    },
    "cooperative": {
        "distance": Field(float, 1000.0, "m", "before the closure from which an AV on lane 0 asks", 50.0, 5000.0),
        "space_headway": Field(float, 2.0, "m", "gap advice: standstill gap to the changer", 0.0, 50.0),
        "change_rate": Field(float, 1.0, "1/s", "gap advice: openGap's rate of adapting the headway", 0.01, 1.0),
        "grace": Field(float, 2.0, "s", "after t_end before an undone lane change is given up", 0.0, 30.0),
        "assertive": Field(
            float, 1.0, "", "SUMO's lcAssertive for an AV on a plan (LC2013 divides its gaps by it)", 1.0, 10.0
        ),
        "batch_interval": Field(float, 0.1, "s", "between the RSU's batches of pending requests", 0.1, 5.0),
        "fallback_distance": Field(
            float, 200.0, "m", "before the closure an AV without its lane change merges by SUMO's model", 0.0, 2000.0
        ),
    },
    "hv": {
        "accel": Field(float, 2.0, "m/s^2", "Krauss accel", 0.1, 10.0),
        "decel": Field(float, 4.0, "m/s^2", "Krauss decel", 0.1, 9.0),
        "emergency_decel": Field(float, 9.0, "m/s^2", "SUMO's emergencyDecel", 1.0, 9.0),
        "tau": Field(float, 1.5, "s", "Krauss headway", 0.1, 5.0),
        "min_gap": Field(float, 3.0, "m", "standstill gap", 0.0, 10.0),
        "sigma": Field(float, 0.5, "", "Krauss driver imperfection", 0.0, 1.0),
        "max_speed": Field(float, 33.0, "m/s", "desired speed", 1.0, 60.0),
        "length": Field(float, 5.0, "m", "length", 2.0, 20.0),
        "width": Field(float, 1.8, "m", "width", 1.0, 3.0),
        "lc_params": Field(list, [], "", "SUMO lane-change model attributes of the HVs' vType (name=value strings)"),
    },
}


def load_workzone(path: Path | str | None = None, overrides=()) -> dict:
    """The work zone's parameters (default: the shipped workzone.yaml), validated; ConfigError."""
    config = load_config(WORKZONE_SCHEMA, CONFIG_FILE if path is None else path, overrides)
    road, closure = config["road"], config["closure"]
    end = closure["start"] + closure["length"]
    if end + config["detector_offset"] >= road["length"]:
        raise ConfigError(
            f"closure.start + closure.length + detector_offset = {end + config['detector_offset']:g} m; "
            f"allowed < road.length {road['length']:g} m"
        )
    c = config["cooperative"]
    if c["fallback_distance"] >= c["distance"]:
        raise ConfigError(
            f"cooperative.fallback_distance: {c['fallback_distance']:g} m; allowed < cooperative.distance "
            f"{c['distance']:g} m (where the AVs start to ask)"
        )
    for section in ("coordination", "cooperative"):
        if closure["start"] - config[section]["distance"] < 0:
            raise ConfigError(
                f"{section}.distance: {config[section]['distance']:g} m reaches before the road's entry "
                f"(closure.start {closure['start']:g} m)"
            )
    if config["simulation"]["warmup"] >= config["simulation"]["duration"]:
        raise ConfigError(
            f"simulation.warmup: {config['simulation']['warmup']:g} s; allowed < simulation.duration "
            f"{config['simulation']['duration']:g} s"
        )
    for text in config["coordination"]["planner_overrides"]:
        if not isinstance(text, str) or "=" not in text:
            raise ConfigError(f"coordination.planner_overrides: {text!r} is not a key=value string")
    return config


def edges(config: dict) -> list[tuple[str, float, float]]:
    """(id, x_start, x_end) of the route's edges, in order: road0.. up to the closure, the zone, road.. after."""
    road, closure = config["road"], config["closure"]
    start, end = closure["start"], closure["start"] + closure["length"]
    step = road["segment_length"]
    cuts_up = [*np.arange(0.0, start, step), start]
    cuts_down = [*np.arange(end, road["length"], step), road["length"]]
    out = [(f"road{k}", a, b) for k, (a, b) in enumerate(itertools.pairwise(cuts_up))]
    out.append((ZONE_EDGE, start, end))
    k0 = len(out)
    out += [(f"road{k0 + k}", a, b) for k, (a, b) in enumerate(itertools.pairwise(cuts_down))]
    return [(name, float(a), float(b)) for name, a, b in out if b - a > 1e-6]


CLOSED, CAPACITY, ZIPPER = "closed", "capacity", "zipper"  # the road's layouts


def build_network(config: dict, folder: Path, layout: str = CLOSED) -> Path:
    """netconvert the work zone's road into folder/workzone.net.xml; ConfigError with netconvert's message.

    Layouts: `closed` (the zone's edge disallows lane 0), `capacity` (the zone's open lanes only, no
    closure: the road of C1) and `zipper` (the zone's edge has one lane fewer, its first node is SUMO's
    zipper junction: lanes 0 and 1 take turns into the zone's lane 0, the field's late merge)."""
    folder.mkdir(parents=True, exist_ok=True)
    lanes = config["road"]["lanes"]
    road, route = config["road"], edges(config)
    xs = [route[0][1]] + [b for _, _, b in route]
    zone = next(k for k, (name, _, _) in enumerate(route) if name == ZONE_EDGE)
    nodes, edge_file, out = folder / "workzone.nod.xml", folder / "workzone.edg.xml", folder / "workzone.net.xml"
    kinds = {zone: ' type="zipper"'} if layout == ZIPPER else {}
    nodes.write_text(
        "<nodes>\n"
        + "".join(f'  <node id="n{k}" x="{x:.3f}" y="0"{kinds.get(k, "")}/>\n' for k, x in enumerate(xs))
        + "</nodes>\n"
    )
    lines, connections = [], None
    for k, (name, _, _) in enumerate(route):
        count = lanes - 1 if layout == CAPACITY or (layout == ZIPPER and name == ZONE_EDGE) else lanes
        attrs = f'id="{name}" from="n{k}" to="n{k + 1}" numLanes="{count}" speed="{road["speed_limit"]:g}" ' \
                f'width="{road["lane_width"]:g}"'  # fmt: skip
        closed = '<lane index="0" disallow="all"/>' if name == ZONE_EDGE and layout == CLOSED else ""
        lines.append(f"  <edge {attrs}>{closed}</edge>\n" if closed else f"  <edge {attrs}/>\n")
    edge_file.write_text("<edges>\n" + "".join(lines) + "</edges>\n")
    if layout == ZIPPER:  # lane 0 and lane 1 into the zone's lane 0 (the others one down), and out one up
        before, after = route[zone - 1][0], route[zone + 1][0]
        pairs = [(before, ZONE_EDGE, 0, 0), *((before, ZONE_EDGE, j, j - 1) for j in range(1, lanes))]
        pairs += [(ZONE_EDGE, after, j, j + 1) for j in range(lanes - 1)]
        connections = folder / "workzone.con.xml"
        connections.write_text("<connections>\n" + "".join(
            f'  <connection from="{a}" to="{b}" fromLane="{i}" toLane="{j}"/>\n' for a, b, i, j in pairs
        ) + "</connections>\n")  # fmt: skip
    return netconvert(nodes, edge_file, out, "workzone", connections)


def arrivals(config: dict, seed: int, capacity: bool = False) -> list[tuple[float, str, int]]:
    """(depart time s, kind "hv"/"av", SUMO lane) of every vehicle, drawn from `seed` alone: Poisson
    arrivals at demand.flow (capacity.demand on the capacity road), each an AV with probability
    demand.av_share, on a lane drawn uniformly. Every arm of one seed drives the same arrivals."""
    rng = np.random.default_rng(seed)
    lanes = config["road"]["lanes"] - (1 if capacity else 0)
    flow = config["capacity"]["demand"] if capacity else config["demand"]["flow"]
    share, duration = config["demand"]["av_share"], config["simulation"]["duration"]
    out, t = [], 0.0
    while True:
        t += rng.exponential(3600.0 / flow)
        if t >= duration:
            return out
        kind = "av" if rng.random() < share else "hv"
        out.append((round(t, 1), kind, int(rng.integers(lanes))))


def write_routes(
    config: dict, drivers: dict, folder: Path, lane_change_av: bool, seed: int, humans_only=False, capacity=False
) -> Path:
    """vTypes and the seed's arrivals (`arrivals`) into folder/workzone.rou.xml.

    `lane_change_av`: whether SUMO's lane-change model moves the AVs (only strategically: to
    leave the closing lane); else they keep their lane unless moved from outside (the RSU).
    `humans_only`: every arrival an HV (the reference without automation, on the same arrivals).
    `capacity`: the capacity road's saturated arrivals, each inserted behind the last vehicle."""
    hv, av = config["hv"], drivers["av"]
    root = ET.Element("routes")
    ET.SubElement(
        root, "vType", id="hv", carFollowModel="Krauss", accel=f"{hv['accel']:g}", decel=f"{hv['decel']:g}",
        emergencyDecel=f"{hv['emergency_decel']:g}", tau=f"{hv['tau']:g}", minGap=f"{hv['min_gap']:g}",
        sigma=f"{hv['sigma']:g}", maxSpeed=f"{hv['max_speed']:g}", length=f"{hv['length']:g}",
        width=f"{hv['width']:g}", speedDev="0", **dict(item.split("=", 1) for item in hv["lc_params"]),
    )  # fmt: skip
    av_attrs = dict(
        id="av", carFollowModel="IDM", accel=f"{av['max_accel']:g}", decel=f"{av['comfort_decel']:g}",
        emergencyDecel=f"{av['emergency_decel']:g}", tau=f"{av['time_headway']:g}", minGap=f"{av['jam_distance']:g}",
        delta=f"{av['delta']:g}", maxSpeed=f"{av['desired_speed']:g}", length=f"{av['length']:g}",
        width=f"{av['width']:g}", speedDev="0",
    )  # fmt: skip
    if lane_change_av:  # strategic changes only: SUMO merges it, as it would leave any ending lane; it
        # cooperates (slows for a vehicle that must merge ahead of it) at SUMO's default, as in the RSU arms
        av_attrs.update(lcSpeedGain="0", lcKeepRight="0")
    ET.SubElement(root, "vType", av_attrs)
    ET.SubElement(root, "route", id="road", edges=" ".join(name for name, _, _ in edges(config)))
    position = "last" if capacity else "base"
    for k, (depart, kind, lane) in enumerate(arrivals(config, seed, capacity)):
        ET.SubElement(
            root, "vehicle", id=f"v{k}", type="hv" if humans_only else kind, route="road", depart=f"{depart:.1f}",
            departLane=str(lane), departSpeed="max", departPos=position,
        )  # fmt: skip
    ET.indent(root)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "workzone.rou.xml"
    ET.ElementTree(root).write(path, encoding="unicode")
    return path

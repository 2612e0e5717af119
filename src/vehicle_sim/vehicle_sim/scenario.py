"""The paper's scenarios (§V.A, §V.C): target-lane platoon, warm-up, and the lane-change scene.

Positions x are front bumpers (so x_leader - x is the front-to-front spacing of eq. 1-2
whatever the lengths); the vehicle centre is x - length / 2.

Vehicles on the target lane are numbered 1..N from the front, as in the paper; AV_LC sits
on the neighbouring lane beside the gap between vehicles `front_number` and
`front_number + 1`, and the collided vehicles stand `obstacle_distance` ahead of it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError, Field, load_config

from vehicle_sim.faults import FAULT_SCHEMA, apply_to_scene
from vehicle_sim.parameters import AV, EXTERNAL, HV, DriverParams, driver_params, load_drivers, nominal_drivers
from vehicle_sim.platoon import NO_LEADER, PlatoonState, start_history, step
from vehicle_sim.road import (
    ORIGIN_LANE,
    ROLE_AV,
    ROLE_AV_LC,
    ROLE_HV,
    ROLE_OBSTACLE,
    TARGET_LANE,
    first_lane_changer_id,
    first_obstacle_id,
)
from vehicle_sim.sumo_settings import BACKENDS, SUMO_SCHEMA, check_supported

INSERTION_RULES = ("t0", "t_start", "lateral_overlap")

SCENARIO_SCHEMA = {
    "name": Field(str, "paper_default", "", "scenario name used in outputs"),
    "seed": Field(int, 1, "", "seed of every random choice", 0, 2**31 - 1),
    "dt": Field(float, 0.1, "s", "simulation step", 0.01, 1.0),
    "target_lane": {
        "vehicles": Field(int, 20, "", "vehicles on the target lane", 2, 5000),
        "penetration": Field(float, 0.5, "", "share of AVs", 0.0, 1.0),
        "order": Field(str, "alternating", "", "AV/HV order", choices=("alternating", "random", "explicit")),
        "explicit_order": Field(list, [], "", "with order=explicit: a list of 'AV'/'HV', front first"),
        "first_class": Field(str, "AV", "", "class of vehicle 1 with order=alternating", choices=("AV", "HV")),
        "lead_speed": Field(float, 25.0, "m/s", "constant speed of vehicle 1", 0.0, 60.0),
        "lead_speed_profile": Field(
            list, [], "", "[[t (s), v (m/s)], ...] for vehicle 1, linear; overrides lead_speed"
        ),
        "initial_speed": Field(float, 25.0, "m/s", "speed of every vehicle at t = 0", 0.0, 60.0),
        "initial_spacing": Field(float, 70.0, "m", "front-to-front spacing at t = 0", 6.0, 500.0),
    },
    "warmup": {
        "window": Field(float, 30.0, "s", "trailing window the convergence check looks at", 1.0, 1000.0),
        "speed_tolerance": Field(float, 0.05, "m/s", "max |v - lead speed| in the window", 0.0, 10.0),
        "spacing_tolerance": Field(float, 0.5, "m", "max spacing change per vehicle in the window", 0.0, 100.0),
    },
    "lane_change": {
        "t0": Field(float, 300.0, "s", "decision time", 0.0, 1e6),
        "front_number": Field(int, 10, "", "AV_LC changes in behind this target-lane vehicle (1-based)", 1, 4999),
        "speed": Field(float, 20.0, "m/s", "AV_LC's speed at t0", 0.0, 60.0),
        "distance_to_follower": Field(float, 20.0, "m", "x_AV_LC - x_follower at t0 (front-to-front)", -1000.0, 1000.0),
        "obstacle_distance": Field(float, 100.0, "m", "x_obstacle - x_AV_LC at t0 (front-to-front)", 6.0, 2000.0),
        "obstacle_count": Field(int, 2, "", "collided vehicles standing in AV_LC's lane", 0, 10),
        "lane_width": Field(float, 3.5, "m", "D0, lateral distance of the lane change", 2.0, 6.0),
        "insertion_rule": Field(
            str, "t_start", "", "when the follower starts to follow AV_LC", choices=INSERTION_RULES
        ),
        "insertion_lateral_offset": Field(
            float, 1.5, "m", "with insertion_rule=lateral_overlap: |y| from which it does", 0.0, 6.0
        ),
        "arrival_offset": Field(
            float,
            0.05,
            "m",
            "lateral distance from the lane centre within which a tracked lane change has arrived",
            0.001,
            1.0,
        ),
        "arrival_heading": Field(float, 0.01, "rad", "|heading| within which it has arrived", 0.0001, 0.5),
        "stage1_leader": Field(
            str, "obstacle", "", "whom AV_LC follows on IDM before t_start", choices=("obstacle", "target_leader")
        ),
        "more_lane_changers": Field(
            list,
            [],
            "m",
            "further AVs asking at t0 too (sumo backend): each one's distance behind AV_LC, front to front",
        ),
    },
    "duration": Field(float, 500.0, "s", "simulation end time", 1.0, 1e6),
    "fault": FAULT_SCHEMA,
    "backend": Field(
        str, "builtin", "", "traffic engine from t0: builtin (vehicle_sim) or sumo (libsumo)", choices=BACKENDS
    ),
    "sumo": SUMO_SCHEMA,
}


class WarmupError(RuntimeError):
    """The target lane did not reach a steady state before t0."""


def scenario_file(name: str) -> Path:
    return Path(str(resources.files("vehicle_sim") / "config" / f"scenario_{name}.yaml"))


def load_scenario(path: Path | str | None = None, overrides=()) -> dict:
    """Scenario dict from `path` (default: the paper's default scenario) and overrides, validated."""
    config = load_config(SCENARIO_SCHEMA, scenario_file("default") if path is None else path, overrides)
    if path is not None:  # a relative SUMO file: from the working directory if there, else beside the scenario
        for key in ("network", "edges", "routes"):
            name = config["sumo"][key]
            if name and not Path(name).is_absolute() and not Path(name).exists():
                config["sumo"][key] = str(Path(path).parent / name)
    validate_scenario(config)
    return config


def validate_scenario(config: dict) -> None:
    """Checks that involve more than one key; raises ConfigError naming them."""
    lane, lc = config["target_lane"], config["lane_change"]
    if lane["order"] == "explicit":
        order = lane["explicit_order"]
        if len(order) != lane["vehicles"] or any(c not in ("AV", "HV") for c in order):
            raise ConfigError(
                f"target_lane.explicit_order: need {lane['vehicles']} entries of 'AV'/'HV', got {order!r}"
            )
    for i, point in enumerate(lane["lead_speed_profile"]):
        if not (isinstance(point, list) and len(point) == 2 and all(isinstance(p, (int, float)) for p in point)):
            raise ConfigError(f"target_lane.lead_speed_profile[{i}]: expected [t, v], got {point!r}")
        if point[1] < 0:
            raise ConfigError(f"target_lane.lead_speed_profile[{i}]: speed {point[1]} < 0 m/s")
    if lc["front_number"] >= lane["vehicles"]:
        raise ConfigError(
            f"lane_change.front_number: {lc['front_number']} needs a follower; allowed [1, {lane['vehicles'] - 1}]"
        )
    _check_more_lane_changers(config)
    if not lc["t0"] < config["duration"]:
        raise ConfigError(f"lane_change.t0: {lc['t0']} must be before duration {config['duration']}")
    if config["backend"] == "sumo":
        check_supported(config)


MAX_LANE_CHANGERS = 10  # further lane changers a scenario may place
MIN_LANE_CHANGER_SPACING = 10.0  # m front to front between lane changers at t0: a car length and a gap


def _check_more_lane_changers(config: dict) -> None:
    """lane_change.more_lane_changers: increasing distances behind AV_LC, a car length apart at
    least, on the sumo backend's scenario-built scene (the builtin engine steps one lane changer)."""
    distances = config["lane_change"]["more_lane_changers"]
    if not distances:
        return
    key = "lane_change.more_lane_changers"
    if len(distances) > MAX_LANE_CHANGERS:
        raise ConfigError(f"{key}: {len(distances)} entries; allowed at most {MAX_LANE_CHANGERS}")
    if any(isinstance(d, bool) or not isinstance(d, (int, float)) or not math.isfinite(d) for d in distances):
        raise ConfigError(f"{key}: {distances!r}; allowed a list of distances (m)")
    if config["backend"] != "sumo" or config["sumo"]["scene"] != "scenario":
        raise ConfigError(f"{key}: {distances!r} needs backend 'sumo' with sumo.scene 'scenario'")
    previous = 0.0
    for k, d in enumerate(distances):
        if not MIN_LANE_CHANGER_SPACING <= d - previous <= 1000.0:
            raise ConfigError(
                f"{key}[{k}]: {d:g} m is {d - previous:g} m behind the lane changer ahead; allowed "
                f"[{MIN_LANE_CHANGER_SPACING:g}, 1000] m"
            )
        previous = d


def vehicle_classes(config: dict) -> list[int]:
    """Model code (HV/AV) of target-lane vehicles 1..N, front first."""
    lane = config["target_lane"]
    n, p = lane["vehicles"], lane["penetration"]
    if lane["order"] == "explicit":
        return [AV if c == "AV" else HV for c in lane["explicit_order"]]
    n_av = round(p * n)
    if lane["order"] == "random":
        classes = np.array([AV] * n_av + [HV] * (n - n_av))
        np.random.default_rng(config["seed"]).shuffle(classes)
        return classes.tolist()
    # alternating: spread the AVs evenly (exactly alternating at p = 0.5)
    first, other = (AV, HV) if lane["first_class"] == "AV" else (HV, AV)
    share = p if first == AV else 1.0 - p

    def count(k: int) -> int:  # vehicles of the first class among the first k
        return math.ceil(k * share - 1e-9)

    return [first if count(i + 1) > count(i) else other for i in range(n)]


def lead_speed(config: dict, t: float) -> float:
    lane = config["target_lane"]
    profile = lane["lead_speed_profile"]
    if not profile:
        return lane["lead_speed"]
    times, speeds = zip(*sorted(profile), strict=True)
    return float(np.interp(t, times, speeds))


@dataclass
class WarmupReport:
    """Steady state at the end of the warm-up."""

    t: float
    converged: bool
    mean_headway_av: float  # s, spacing / speed, front-to-front
    mean_headway_hv: float
    spacing_spread: float  # m, max change of any spacing over the window
    speed_error: float  # m/s, max |v - lead speed| over the window

    def summary(self) -> str:
        return (
            f"warm-up to t={self.t:.1f} s: headway AV {self.mean_headway_av:.2f} s, HV {self.mean_headway_hv:.2f} s; "
            f"spacing spread {self.spacing_spread:.3f} m, speed error {self.speed_error:.3f} m/s"
        )


class TargetLaneWarmup:
    """The target lane alone from t = 0 towards t0, one step at a time (the simulator node
    publishes its last seconds); `finish()` checks the steady state at t0."""

    def __init__(self, config: dict, drivers: dict | None = None):
        self.config = config
        drivers = load_drivers() if drivers is None else drivers
        lane, self.dt = config["target_lane"], config["dt"]
        self.classes = vehicle_classes(config)
        n = len(self.classes)
        models = np.array(self.classes, dtype=np.int8)
        models[0] = EXTERNAL  # vehicle 1 follows the lead speed
        self.params = driver_params(models, drivers, numbers=np.arange(1, n + 1), seed=config["seed"])
        self.params.length[0] = drivers["av" if self.classes[0] == AV else "hv"]["length"]
        self.leader = np.arange(-1, n - 1)
        x = -lane["initial_spacing"] * np.arange(n, dtype=float)
        self.state = PlatoonState(0.0, x, np.full(n, lane["initial_speed"]), np.zeros(n), np.zeros(n))
        self.state.v[0] = lead_speed(config, 0.0)
        self.history = start_history(self.state, self.params, self.leader, self.dt)
        self.steps = round(config["lane_change"]["t0"] / self.dt)
        self.k = 0
        window = min(round(config["warmup"]["window"] / self.dt), self.steps)
        self._spacing_log = np.empty((window + 1, n - 1))
        self._speed_log = np.empty((window + 1, n))
        self._external = np.zeros(n)

    @property
    def done(self) -> bool:
        return self.k >= self.steps

    def advance(self) -> PlatoonState:
        t = self.k * self.dt
        self._external[0] = (lead_speed(self.config, t + self.dt) - self.state.v[0]) / self.dt
        self.state, _ = step(self.state, self.params, self.leader, self.history, self.dt, self._external)
        self.k += 1
        self.state.t = self.k * self.dt
        row = self.k - (self.steps - self._spacing_log.shape[0] + 1)
        if row >= 0:
            self._spacing_log[row] = self.state.x[:-1] - self.state.x[1:]
            self._speed_log[row] = self.state.v
        return self.state

    def finish(self) -> tuple[PlatoonState, DriverParams, WarmupReport]:
        """Step to t0 if needed; the state there, the parameters, and the steady-state report."""
        while not self.done:
            self.advance()
        state, steps, classes = self.state, self.steps, self.classes
        headway = (state.x[:-1] - state.x[1:]) / np.maximum(state.v[1:], 1e-9)
        follower_class = np.array(classes[1:])
        spacing_log, speed_log = self._spacing_log, self._speed_log
        spread = float(np.max(spacing_log.max(axis=0) - spacing_log.min(axis=0))) if steps else 0.0
        speed_error = float(np.max(np.abs(speed_log - lead_speed(self.config, state.t)))) if steps else 0.0
        tolerance = self.config["warmup"]
        report = WarmupReport(
            t=state.t,
            converged=spread <= tolerance["spacing_tolerance"] and speed_error <= tolerance["speed_tolerance"],
            mean_headway_av=float(np.mean(headway[follower_class == AV]))
            if np.any(follower_class == AV)
            else float("nan"),
            mean_headway_hv=float(np.mean(headway[follower_class == HV]))
            if np.any(follower_class == HV)
            else float("nan"),
            spacing_spread=spread,
            speed_error=speed_error,
        )
        if not report.converged:
            raise WarmupError(
                f"target lane not steady at t0={state.t:.1f} s: spacing spread {spread:.3f} m "
                f"(tolerance {tolerance['spacing_tolerance']} m), speed error {speed_error:.3f} m/s "
                f"(tolerance {tolerance['speed_tolerance']} m/s); raise lane_change.t0 or loosen warmup.*"
            )
        return state, self.params, report


def warm_up(config: dict, drivers: dict | None = None) -> tuple[PlatoonState, DriverParams, WarmupReport]:
    """Simulate the target lane alone from t = 0 to t0; raise WarmupError if not steady."""
    return TargetLaneWarmup(config, drivers).finish()


@dataclass
class Scene:
    """Every vehicle at t0: target lane 1..N (indices 0..N-1), AV_LC (index N), obstacles.

    `models` drives the simulation (AV_LC and obstacles are EXTERNAL); `roles` and `lanes`
    are as in lc_msgs/VehicleState; `ids` are the paper's numbers for the target lane,
    0 for AV_LC, 1000+k for the obstacles (from the next power of ten above N for N >= 1000).
    """

    state: PlatoonState
    params: DriverParams
    classes: list[int]  # HV/AV per target-lane vehicle
    ids: np.ndarray
    roles: np.ndarray
    lanes: np.ndarray
    av_lc: int  # index of AV_LC
    follower: int  # index of target-lane vehicle front_number + 1
    leader: np.ndarray  # leaders before the insertion (AV_LC follows the first obstacle)
    warmup: WarmupReport

    @property
    def obstacles(self) -> np.ndarray:
        """The stopped vehicles in AV_LC's lane (a fault's broken-down car elsewhere is not one)."""
        return np.flatnonzero((self.roles == ROLE_OBSTACLE) & (self.lanes == self.lanes[self.av_lc]))

    @property
    def target_lane(self) -> list[int]:
        """Indices of the target-lane vehicles, front to back."""
        return np.flatnonzero(self.lanes == TARGET_LANE).tolist()

    @property
    def lane_changers(self) -> list[int]:
        """Indices of every vehicle asking to change lanes: AV_LC first, then
        `lane_change.more_lane_changers`' (the scene's last columns)."""
        others = np.flatnonzero(self.roles == ROLE_AV_LC)
        return [self.av_lc, *(int(j) for j in others if j != self.av_lc)]

    def leaders_after_insertion(self) -> np.ndarray:
        """The follower follows AV_LC, and AV_LC the target-lane vehicle ahead of it."""
        leader = self.leader.copy()
        leader[self.av_lc] = self.leader[self.follower]
        leader[self.follower] = self.av_lc
        return leader


def scene_leaders(
    n: int, follower: int, obstacles: int, first_obstacle_ahead: int | None, stage1_leader: str
) -> np.ndarray:
    """Leaders before the insertion, in scene order [target lane front to back, AV_LC, obstacles].

    Stage 1: AV_LC follows the first stopped vehicle ahead of it (physical), or, as the
    paper's AV_LC behaves (it accelerates before t_start), the target-lane vehicle ahead of
    the gap (`stage1_leader: target_leader`). The stopped vehicles have no leader.
    """
    if stage1_leader == "target_leader":
        stage1 = follower - 1
    else:
        stage1 = NO_LEADER if first_obstacle_ahead is None else n + 1 + first_obstacle_ahead
    return np.concatenate([np.arange(-1, n - 1), [stage1], np.full(obstacles, NO_LEADER)])


def build_scene(config: dict, drivers: dict | None = None, warmed_up=None) -> Scene:
    """Warm up the target lane (or take `warmed_up`, a finished TargetLaneWarmup's result)
    and place AV_LC and the obstacles at t0 (paper §V.A)."""
    drivers = load_drivers() if drivers is None else drivers
    target, target_params, report = warm_up(config, drivers) if warmed_up is None else warmed_up
    lc = config["lane_change"]
    n = target.x.shape[0]
    follower = lc["front_number"]  # index of vehicle front_number + 1
    x_lc = target.x[follower] + lc["distance_to_follower"]
    gap_front, gap_back = target.x[follower - 1], target.x[follower]
    av_length = drivers["av"]["length"]
    # x is the front bumper: AV_LC's rear must clear the follower's front, and its front
    # the rear of the vehicle ahead of the gap (no longitudinal overlap with either)
    front_length = target_params.length[follower - 1]
    if not (x_lc - gap_back > av_length and gap_front - x_lc > front_length):
        raise ConfigError(
            f"lane_change.distance_to_follower: {lc['distance_to_follower']} m puts AV_LC alongside "
            f"(overlapping) vehicle {follower if gap_front - x_lc <= front_length else follower + 1}; allowed "
            f"({av_length:g}, {gap_front - gap_back - front_length:.2f}) m for the gap between vehicles "
            f"{follower} and {follower + 1}"
        )
    k = lc["obstacle_count"]
    models = np.concatenate([target_params.model, [EXTERNAL] * (1 + k)]).astype(np.int8)
    classes = [int(c) for c in vehicle_classes(config)]
    base = np.array(classes + [AV] * (1 + k), dtype=np.int8)
    # the target lane's drawn drivers by their numbers; AV_LC and the stopped vehicles nominal
    numbers = np.concatenate([np.arange(1, n + 1), np.zeros(1 + k, dtype=np.int64)])
    params = driver_params(base, drivers, numbers=numbers, seed=config["seed"])
    params.model = models
    params.noise_sigma[models == EXTERNAL] = 0.0  # vehicle 1 follows the lead speed exactly
    x = np.concatenate([target.x, [x_lc], x_lc + lc["obstacle_distance"] + np.arange(k) * (av_length + 0.5)])
    v = np.concatenate([target.v, [lc["speed"]], np.zeros(k)])
    a = np.concatenate([target.a, np.zeros(1 + k)])
    jerk = np.concatenate([target.jerk, np.zeros(1 + k)])
    leader = scene_leaders(n, follower, k, 0 if k else None, lc["stage1_leader"])
    roles = np.array([ROLE_AV if c == AV else ROLE_HV for c in classes] + [ROLE_AV_LC] + [ROLE_OBSTACLE] * k)
    lanes = np.array([TARGET_LANE] * n + [ORIGIN_LANE] * (1 + k))
    ids = np.concatenate([np.arange(1, n + 1), [0], first_obstacle_id(n) + np.arange(k)])
    scene = Scene(
        PlatoonState(target.t, x, v, a, jerk), params, classes, ids, roles, lanes, n, follower, leader, report
    )
    scene = with_more_lane_changers(scene, lc["more_lane_changers"], lc["speed"], drivers)
    return apply_to_scene(scene, config["fault"], drivers)  # a fault of the scenario's drivers (none by default)


def with_more_lane_changers(scene: Scene, distances: list[float], speed: float, drivers: dict) -> Scene:
    """The scene with further lane changers behind AV_LC in its lane (`distances` m behind it,
    front to front, at `speed`; nominal AVs on IDM, each following the one ahead), as its last
    columns with ids from `first_lane_changer_id`."""
    if not distances:
        return scene
    m, total = len(distances), scene.state.x.shape[0]
    extra = driver_params(np.full(m, AV, dtype=np.int8), drivers)
    extra.noise_sigma[:] = 0.0
    params = scene.params.appended(extra)
    s = scene.state
    x_lc = s.x[scene.av_lc]
    state = PlatoonState(
        s.t, np.concatenate([s.x, x_lc - np.asarray(distances, float)]), np.concatenate([s.v, np.full(m, speed)]),
        np.concatenate([s.a, np.zeros(m)]), np.concatenate([s.jerk, np.zeros(m)]),
    )  # fmt: skip
    leader = np.concatenate([scene.leader, [scene.av_lc], total + np.arange(m - 1)])
    return replace(
        scene,
        state=state,
        params=params,
        ids=np.concatenate([scene.ids, first_lane_changer_id(len(scene.target_lane)) + np.arange(m)]),
        roles=np.concatenate([scene.roles, np.full(m, ROLE_AV_LC)]),
        lanes=np.concatenate([scene.lanes, np.full(m, ORIGIN_LANE)]),
        leader=leader,
    )


def observed_params(roles, models, lengths, widths, drivers: dict) -> DriverParams:
    """What an observer of the traffic can use: the class values of `drivers` by role (HV:
    LCM, every other role the AV class), the given model codes and the observed sizes; no noise."""
    base = np.array([HV if r == ROLE_HV else AV for r in roles], dtype=np.int8)
    params = driver_params(base, drivers)
    params.model = np.array(models, dtype=np.int8)
    params.length, params.width = np.array(lengths, float), np.array(widths, float)
    params.noise_sigma[:] = 0.0
    return params


def as_observed(scene: Scene, drivers: dict) -> Scene:
    """`scene` as a road-side unit sees it: the same state, sizes and roles, with every
    vehicle's driver parameters replaced by the class values of `drivers` (its nominal model)."""
    p = scene.params
    return replace(scene, params=observed_params(scene.roles, p.model, p.length, p.width, drivers))


class SceneInputError(ValueError):
    """A traffic state that cannot be planned for (the message names what is wrong)."""


FREE_LANE_DISTANCE = 1000.0  # m from AV_LC: where a vehicle stands in for an empty stretch of the target lane
FREE_LANE_LEADER_ID, FREE_LANE_FOLLOWER_ID = 2**32 - 1, 2**32 - 2  # its ids (lc_msgs ids are uint32)


def scene_from_vehicles(
    t: float,
    ids,
    lanes,
    roles,
    x_front,
    v,
    a,
    jerk,
    lengths,
    widths,
    av_lc_id: int,
    target_lane: int,
    drivers: dict,
    stage1_leader: str = "obstacle",
    radius: float = 0.0,
) -> Scene:
    """A Scene from per-vehicle arrays (e.g. a TrafficState): ordered as build_scene orders it.

    With `radius` > 0 only the vehicles within it of AV_LC along the road (|x - x_AV_LC|, m)
    enter the scene (the RSU's selection radius): a planner's cost that does not grow with the
    network.

    Target-lane vehicles front to back, then AV_LC, then the stopped vehicles, then the traffic
    ahead of AV_LC in its own lane (back to front; each follows the next of it or the stopped
    vehicles, and AV_LC the nearest in stage 1: a queue before a closure). The models
    come from the roles (HV: LCM, AV: IDM, AV_LC and obstacles: driven from outside) with
    the class parameters of `drivers`; the frontmost target-lane vehicle holds its speed
    (as vehicle 1 does after t0 in a built scene). Where the target lane (within `radius`) has
    nobody ahead of AV_LC, or nobody behind, a vehicle FREE_LANE_DISTANCE away at the AV class's
    desired speed stands in (id FREE_LANE_LEADER_ID / FREE_LANE_FOLLOWER_ID): a free lane is
    planned, not refused. Raises SceneInputError on anything unusable.
    """
    ids, lanes, roles = (np.asarray(q) for q in (ids, lanes, roles))
    numbers = [np.asarray(q, float) for q in (x_front, v, a, jerk, lengths, widths)]
    if not all(q.shape == ids.shape for q in [lanes, roles, *numbers]):
        raise SceneInputError("vehicle arrays of different lengths")
    for name, q in zip(("x", "v", "a", "jerk", "length", "width"), numbers, strict=True):
        bad = np.flatnonzero(~np.isfinite(q))
        if bad.size:
            raise SceneInputError(f"non-finite {name} for vehicle {int(ids[bad[0]])}")
    x_front, v, a, jerk, lengths, widths = numbers
    if np.any(v < 0):
        raise SceneInputError(f"negative speed for vehicle {int(ids[np.flatnonzero(v < 0)[0]])}")
    if np.any(lengths <= 0) or np.any(widths <= 0):
        raise SceneInputError("non-positive vehicle length or width")
    if len(set(ids.tolist())) != ids.size:
        raise SceneInputError("duplicate vehicle ids")
    unknown = set(roles.tolist()) - {ROLE_HV, ROLE_AV, ROLE_AV_LC, ROLE_OBSTACLE}
    if unknown:
        raise SceneInputError(f"unknown vehicle role(s) {sorted(unknown)}")
    where = np.flatnonzero((ids == av_lc_id) & (roles == ROLE_AV_LC))
    if where.size != 1:
        raise SceneInputError(f"no AV_LC with id {av_lc_id} in the traffic state")
    i_lc = int(where[0])
    near = np.abs(x_front - x_front[i_lc]) <= radius if radius > 0 else np.ones(ids.shape, bool)
    in_target = (lanes == target_lane) & np.isin(roles, (ROLE_HV, ROLE_AV)) & near
    free = [
        (vid, x_front[i_lc] + offset)
        for vid, offset, side in ((FREE_LANE_LEADER_ID, FREE_LANE_DISTANCE, x_front >= x_front[i_lc]),
                                  (FREE_LANE_FOLLOWER_ID, -FREE_LANE_DISTANCE, x_front < x_front[i_lc]))
        if not np.any(in_target & side)
    ]  # fmt: skip
    if free:  # an empty stretch of the target lane: a vehicle far away at the AVs' speed stands in
        av = nominal_drivers(drivers)["av"]
        k = len(free)
        ids = np.append(ids, [vid for vid, _ in free])
        lanes, roles = np.append(lanes, [target_lane] * k), np.append(roles, [ROLE_AV] * k)
        x_front = np.append(x_front, [x for _, x in free])
        v, a, jerk = np.append(v, [av["desired_speed"]] * k), np.append(a, [0.0] * k), np.append(jerk, [0.0] * k)
        lengths, widths = np.append(lengths, [av["length"]] * k), np.append(widths, [av["width"]] * k)
        near = np.append(near, [True] * k)
    target = np.flatnonzero((lanes == target_lane) & np.isin(roles, (ROLE_HV, ROLE_AV)) & near)
    target = target[np.argsort(-x_front[target])]
    behind = target[x_front[target] < x_front[i_lc]]
    own_lane = np.flatnonzero((lanes == lanes[i_lc]) & (roles == ROLE_OBSTACLE) & near)
    own_lane = own_lane[np.argsort(x_front[own_lane])]
    # traffic ahead of AV_LC in its own lane (a queue before a closure): driven by its models
    ahead_in_lane = np.flatnonzero(
        (lanes == lanes[i_lc]) & np.isin(roles, (ROLE_HV, ROLE_AV)) & near & (x_front > x_front[i_lc])
    )
    ahead_in_lane = ahead_in_lane[np.argsort(x_front[ahead_in_lane])]
    order = np.concatenate([target, [i_lc], own_lane, ahead_in_lane])
    n = target.size
    classes = [AV if roles[j] == ROLE_AV else HV for j in target]
    ahead_models = [AV if roles[j] == ROLE_AV else HV for j in ahead_in_lane]
    models = np.array(classes + [EXTERNAL] * (1 + own_lane.size) + ahead_models, dtype=np.int8)
    models[0] = EXTERNAL  # the frontmost target-lane vehicle holds its speed, as in build_scene
    params = observed_params(roles[order], models, lengths[order], widths[order], drivers)
    obstacles_ahead = [k for k, j in enumerate(own_lane) if x_front[j] > x_front[i_lc]]
    follower = int(np.flatnonzero(target == behind[0])[0])  # its index in the new order
    first_ahead = obstacles_ahead[0] if obstacles_ahead else None
    leader = scene_leaders(n, follower, own_lane.size, first_ahead, stage1_leader)
    if ahead_in_lane.size:
        leader = _with_lane_ahead(leader, x_front[order], n, own_lane.size, stage1_leader)
    state = PlatoonState(t, *(q[order].copy() for q in (x_front, v, a, jerk)))
    report = WarmupReport(t, True, float("nan"), float("nan"), float("nan"), float("nan"))
    return Scene(
        state, params, classes, ids[order].copy(), roles[order].copy(), lanes[order].copy(), n, follower, leader, report
    )


def _with_lane_ahead(leader: np.ndarray, x: np.ndarray, n: int, obstacles: int, stage1_leader: str) -> np.ndarray:
    """Leaders with the traffic ahead of AV_LC in its lane (the scene's last columns, back to
    front, x of the scene's order): each follows the nearest of it or the stopped vehicles
    ahead of it, as AV_LC does in stage 1 (unless it follows the target lane's leader)."""
    lane = np.arange(n + 1, x.size)  # the stopped vehicles, then the traffic ahead
    movers = lane[obstacles:]
    extended = np.concatenate([leader, np.full(movers.size, NO_LEADER)])

    def nearest_ahead(j: int) -> int:
        ahead = lane[(x[lane] > x[j]) & (lane != j)]
        return int(ahead[np.argmin(x[ahead])]) if ahead.size else NO_LEADER

    for j in movers:
        extended[j] = nearest_ahead(j)
    if stage1_leader != "target_leader":
        extended[n] = nearest_ahead(n)
    return extended


def scene_from_state(
    v, av_lc_id: int, target_lane: int, drivers: dict, stage1_leader: str = "obstacle", radius: float = 0.0
) -> Scene:
    """A Scene from a decoded TrafficState (lc_ros.messages.Vehicles: t_ns and per-vehicle arrays),
    validated; ValueError or SceneInputError naming the problem."""
    return scene_from_vehicles(
        v.t_ns / 1e9,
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
        radius,
    )

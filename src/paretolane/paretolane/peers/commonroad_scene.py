"""The project's straight two-lane road and its vehicles as a CommonRoad scenario (commonroad-io).

Positions: the project's x is the front bumper and y the lane's centre (vehicle_sim.road);
CommonRoad's is the vehicle's centre, so x - length / 2 along the heading. Lanelets: one per
lane, the origin lane (y = 0) and the target lane (y = lane width) beside it, same direction,
from `x_from` to `x_to`. Every vehicle but the ego is a dynamic obstacle; with `steps` its
prediction is constant velocity (what CommonRoad's planners assume of an obstacle without a
prediction of their own), or a recorded trajectory. The ego is the planning problem's
initial state, its goal the target lanelet within the horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from commonroad.common.util import Interval
from commonroad.geometry.shape import Rectangle
from commonroad.planning.goal import GoalRegion
from commonroad.planning.planning_problem import PlanningProblem, PlanningProblemSet
from commonroad.prediction.prediction import TrajectoryPrediction
from commonroad.scenario.lanelet import Lanelet, LaneletNetwork, LaneletType, LineMarking
from commonroad.scenario.obstacle import DynamicObstacle, ObstacleType
from commonroad.scenario.scenario import Scenario, ScenarioID
from commonroad.scenario.state import CustomState, InitialState
from commonroad.scenario.trajectory import Trajectory

import paretolane.peers  # noqa: F401  (protobuf's implementation, before commonroad-io loads)

ORIGIN_LANELET, TARGET_LANELET = 1, 2  # lanelet ids: y = 0 and y = lane width
PLANNING_PROBLEM_ID = 3
FIRST_OBSTACLE_ID = 100  # obstacle id = FIRST_OBSTACLE_ID + the project's vehicle id


@dataclass(frozen=True)
class Snapshot:
    """Vehicles at one instant in the project's convention (front bumper x, lane-centre y)."""

    ids: np.ndarray
    x_front: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    v: np.ndarray
    a: np.ndarray
    length: np.ndarray
    width: np.ndarray
    yaw_rate: np.ndarray | None = None  # rad/s; None: every vehicle straight


def centre(snapshot: Snapshot, j: int) -> np.ndarray:
    half = snapshot.length[j] / 2
    h = snapshot.heading[j]
    return np.array([snapshot.x_front[j] - half * np.cos(h), snapshot.y[j] - half * np.sin(h)])


def road(lane_width: float, x_from: float, x_to: float) -> LaneletNetwork:
    """The two lanelets, the target lane left of the origin lane (both forward)."""

    def lanelet(lanelet_id: int, y: float, **neighbour) -> Lanelet:
        line = np.array([[x_from, y], [x_to, y]])
        half = np.array([0.0, lane_width / 2])
        return Lanelet(
            left_vertices=line + half, center_vertices=line, right_vertices=line - half, lanelet_id=lanelet_id,
            line_marking_left_vertices=LineMarking.DASHED if "adjacent_left" in neighbour else LineMarking.SOLID,
            line_marking_right_vertices=LineMarking.DASHED if "adjacent_right" in neighbour else LineMarking.SOLID,
            lanelet_type={LaneletType.HIGHWAY}, **neighbour,
        )  # fmt: skip

    return LaneletNetwork.create_from_lanelet_list(
        [
            lanelet(ORIGIN_LANELET, 0.0, adjacent_left=TARGET_LANELET, adjacent_left_same_direction=True),
            lanelet(TARGET_LANELET, lane_width, adjacent_right=ORIGIN_LANELET, adjacent_right_same_direction=True),
        ]
    )


def _initial(snapshot: Snapshot, j: int) -> InitialState:
    return InitialState(
        time_step=0, position=centre(snapshot, j), orientation=float(snapshot.heading[j]),
        velocity=float(snapshot.v[j]), acceleration=float(snapshot.a[j]),
        yaw_rate=0.0 if snapshot.yaw_rate is None else float(snapshot.yaw_rate[j]), slip_angle=0.0,
    )  # fmt: skip


def obstacle(snapshot: Snapshot, j: int, dt: float, steps: int, track: Snapshot | None = None) -> DynamicObstacle:
    """Vehicle j as a dynamic obstacle: constant velocity for `steps` steps of dt, or `track`'s
    rows if given (a Snapshot whose x_front, y, heading, v and a are (steps, n): the steps after)."""
    shape = Rectangle(float(snapshot.length[j]), float(snapshot.width[j]))
    start = centre(snapshot, j)
    h, v = float(snapshot.heading[j]), float(snapshot.v[j])
    states = []
    for k in range(1, steps + 1):
        if track is None:
            position, heading, speed = start + v * k * dt * np.array([np.cos(h), np.sin(h)]), h, v
        else:
            row = Snapshot(snapshot.ids, *(getattr(track, f)[k - 1] for f in ("x_front", "y", "heading", "v", "a")),
                           snapshot.length, snapshot.width)  # fmt: skip
            position, heading, speed = centre(row, j), float(row.heading[j]), float(row.v[j])
        states.append(CustomState(time_step=k, position=position, orientation=heading, velocity=speed))
    prediction = TrajectoryPrediction(Trajectory(1, states), shape) if states else None
    return DynamicObstacle(
        FIRST_OBSTACLE_ID + int(snapshot.ids[j]), ObstacleType.CAR, shape, _initial(snapshot, j), prediction
    )


def commonroad_scene(
    snapshot: Snapshot, ego: int | None, lane_width: float, dt: float, steps: int, x_from: float, x_to: float,
    track: Snapshot | None = None, name: str = "ParetoLane",
) -> tuple[Scenario, PlanningProblem | None]:  # fmt: skip
    """The scenario (road, every vehicle but `ego` as an obstacle) and the ego's planning problem:
    from its state now to the target lanelet within steps x dt (None without an ego)."""
    scenario = Scenario(dt=dt, scenario_id=ScenarioID(country_id="ZAM", map_name=name, map_id=1))
    network = road(lane_width, x_from, x_to)
    scenario.add_objects(network)
    for j in range(len(snapshot.ids)):
        if j != ego:
            scenario.add_objects(obstacle(snapshot, j, dt, steps, track))
    target = network.find_lanelet_by_id(TARGET_LANELET).polygon  # the goal: anywhere on the target lanelet
    goal = GoalRegion(
        [CustomState(time_step=Interval(0, steps), position=target)], lanelets_of_goal_position={0: [TARGET_LANELET]}
    )
    return scenario, None if ego is None else PlanningProblem(PLANNING_PROBLEM_ID, _initial(snapshot, ego), goal)


def write_commonroad(path, scenario: Scenario, problem: PlanningProblem | None, source: str) -> None:
    """The scenario and its planning problem (if any) as a CommonRoad XML file."""
    from commonroad.common.file_writer import CommonRoadFileWriter, OverwriteExistingFile

    problems = PlanningProblemSet([] if problem is None else [problem])
    writer = CommonRoadFileWriter(scenario, problems, author="ParetoLane", affiliation="", source=source, tags=set())
    writer.write_to_file(str(path), OverwriteExistingFile.ALWAYS)


def scene_snapshot(scene, lane_width: float) -> Snapshot:
    """A vehicle_sim Scene at its t0 (every vehicle on its lane's centre, heading along the road)."""
    from vehicle_sim.road import lane_y

    s, p = scene.state, scene.params
    y = lane_y(scene.lanes, lane_width)
    zeros = np.zeros_like(y)
    return Snapshot(scene.ids.copy(), s.x.copy(), y, zeros, s.v.copy(), s.a.copy(), p.length.copy(), p.width.copy())


def log_snapshots(log, first: int) -> tuple[Snapshot, Snapshot]:
    """A RunLog's row `first` and every row after it (arrays (k, n)), as Snapshots."""

    def rows(index) -> Snapshot:
        return Snapshot(log.ids, log.x_front[index], log.y_front[index], log.heading[index], log.v[index],
                        log.a[index], log.length, log.width)  # fmt: skip

    return rows(first), rows(slice(first + 1, None))


def export_run(log, path, lane_width: float, source: str) -> tuple[int, int]:
    """A recorded run (RunLog) as a CommonRoad scenario: every vehicle a dynamic obstacle on its
    recorded trajectory from the first row where every vehicle is known; (obstacles, steps)."""
    known = np.flatnonzero(np.all(np.isfinite(log.x_front), axis=1))
    if known.size < 2:
        raise ValueError("fewer than two recorded states with every vehicle in them")
    first = int(known[0])
    dt = round(float(np.median(np.diff(log.t[first:]))), 6)  # the recorded stamps carry float noise
    start, track = log_snapshots(log, first)
    steps = len(log.t) - first - 1
    x = log.x_front[first:]
    scenario, _ = commonroad_scene(start, None, lane_width, dt, steps, float(np.nanmin(x)) - 200.0,
                                   float(np.nanmax(x)) + 200.0, track)  # fmt: skip
    write_commonroad(path, scenario, None, source)
    return len(scenario.dynamic_obstacles), steps

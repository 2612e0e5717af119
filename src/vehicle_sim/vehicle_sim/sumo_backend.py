"""The SUMO backend: a scene stepped by Eclipse SUMO (libsumo, in-process) behind SceneSimulator's interface.

`SumoSimulator` answers what the Lockstep and the offline closed loop ask of
`vehicle_sim.run.SceneSimulator` (state, advance, the lane change's schedule, events), so
neither knows which engine runs. What SUMO computes and what this project does:

- SUMO: every vehicle's car following (IDM for the AVs, Krauss for the HVs:
  `vehicle_sim.sumo_scenario`), who follows whom (its sublane model sees AV_LC's lateral
  position: the follower reacts when AV_LC's outline reaches its sublanes, not by this
  project's insertion rule), the integration (ballistic by default, as vehicle_sim), and
  collisions (`getCollisions`, any overlap: `--collision.mingap-factor 0`).
- ParetoLane: the scene at t0 (the builtin warm-up of the target lane, so both engines start
  from one state), vehicle 1's and the stopped vehicles' speeds, a fault's prescribed
  braking, and AV_LC from t_start: its pose set every step from the bicycle plant
  (`moveToXY`, keepRoute=2) and its speed with SUMO's speed and lane-change logic off for it.
  Before t_start AV_LC drives on SUMO's IDM behind the vehicle ahead in its lane; after its
  arrival, on SUMO's IDM in the target lane. Further lane changers (`lane_change.more_lane_changers`)
  the same way, each from its own t_start (`schedule_lane_change(t, index)`), their motions
  passed to `advance` by scene index.

Hard and emergency braking of the scene's vehicles are judged from SUMO's accelerations by
the same BrakingMonitor (SUMO gives no demand: an emergency is a step at the emergencyDecel).
libsumo runs one instance per process: `close()` always ends it (also on a failed start).
"""

from __future__ import annotations

import math
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from traci import constants as tc

from vehicle_sim import sumo_scenario
from vehicle_sim.metrics.braking import BrakingMonitor
from vehicle_sim.platoon import PlatoonState
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV, ROLE_AV_LC, ROLE_HV, ROLE_OBSTACLE, TARGET_LANE, first_obstacle_id
from vehicle_sim.run import CollisionEvent
from vehicle_sim.scenario import Scene, SceneInputError, scene_from_vehicles
from vehicle_sim.schedule import LaneChangeSchedule
from vehicle_sim.sumo_settings import check_supported

DEFAULT_SPEED_MODE = 31  # SUMO's: every safety check on
SPEED_MODE_OFF = 0  # no safety check: the commanded speed is driven (SUMO's speed mode bits all off)
LANE_CHANGE_OFF = 0  # SUMO's lane-change mode: no lane change of its own
LANE_CHANGE_STRATEGIC = 1 | 512 | 1024  # strategic lane changes only, respecting others (its mode bits)
LANE_CHANGE_ON_REQUEST = 512  # none of its own; a TraCI changeLane is done respecting others' gaps, speed adapted
# the vehicle variables a run subscribes to, by SUMO's own names: the one place the project names them
POSITION, SPEED, ACCELERATION, ANGLE, LANE_INDEX = (
    tc.VAR_POSITION, tc.VAR_SPEED, tc.VAR_ACCELERATION, tc.VAR_ANGLE, tc.VAR_LANE_INDEX
)  # fmt: skip
CO2_EMISSION, FUEL_CONSUMPTION = tc.VAR_CO2EMISSION, tc.VAR_FUELCONSUMPTION  # mg/s, by its emission model
ROAD_ID = tc.VAR_ROAD_ID  # the edge a vehicle is on

_running: list[SumoSimulator] = []  # libsumo: one instance per process


def braking_bound(v_now: float, v_next: float, dt: float, decel: float, emergency_decel: float) -> float:
    """SUMO's `decel` for one step of a vehicle whose commanded speed comes through an onboard safety
    layer, driven under SUMO's full speed mode (DEFAULT_SPEED_MODE: its deceleration bound on, so that
    neither the command nor SUMO's own safe speed brakes beyond `emergency_decel`): `decel` (its type's,
    so that SUMO's model drives as it does), raised to `emergency_decel` for a step whose command
    `v_next` needs harder braking. Why not the bound off or raised for good: docs/WORKZONE.md."""
    return emergency_decel if (v_now - v_next) / dt > decel + 1e-9 else decel


def sumo_running() -> bool:
    """Whether this process has a SUMO run open (libsumo runs one per process)."""
    return bool(_running)


class SumoError(ConfigError):
    """SUMO refused to start or to take a command (a configuration problem: exit 2); the message is SUMO's."""


class SumoSimulator(LaneChangeSchedule):
    """One scene stepped by SUMO from its t0; the interface of `vehicle_sim.run.SceneSimulator`."""

    def __init__(self, scene: Scene, config: dict, folder: Path | str | None = None):
        self._setup(config, folder)
        try:
            self._adopt(scene, [sumo_scenario.sumo_id(v) for v in scene.ids])
            self._speeds_set = [scene.target_lane[0], *scene.obstacles]  # the builtin's EXTERNAL vehicles
            self._start()
        except BaseException:
            self.close()
            raise

    @classmethod
    def from_sumo(cls, config: dict, drivers: dict, folder: Path | str | None = None) -> SumoSimulator:
        """A scene SUMO builds (`sumo.scene: sumo`): the routes file's traffic from SUMO time 0 to
        t0, then the vehicle `sumo.av_lc` becomes AV_LC (on lane 0, changing to lane 1): the
        lane-1 vehicles are the target lane (numbered 1.. front to back), the stopped lane-0
        vehicles ahead of it the stopped vehicles, every other vehicle background traffic."""
        self = cls.__new__(cls)
        self._setup(config, folder)
        try:
            self._start_native(drivers)
        except BaseException:
            self.close()
            raise
        return self

    def _setup(self, config: dict, folder) -> None:
        check_supported(config)
        if _running:
            raise SumoError("a SUMO run is already open in this process (libsumo runs one); close it first")
        try:
            import libsumo
        except ImportError as error:
            raise SumoError(f"backend: 'sumo' needs libsumo ({error}); run scripts/setup.sh") from None
        self.traci = libsumo
        self.config, self.settings, self.dt = config, config["sumo"], config["dt"]
        self._own_folder = folder is None
        self.folder = Path(tempfile.mkdtemp(prefix="paretolane-sumo-")) if folder is None else Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.lane_width = config["lane_change"]["lane_width"]
        self.steps_done, self.y_av_lc, self.t_start, self.finished = 0, 0.0, None, False
        self.insertion_time: float | None = None
        self.collisions: list[CollisionEvent] = []
        self.prescribed: dict[int, tuple[float, object]] = {}
        self._seen: set[frozenset[int]] = set()
        self.background: dict[str, tuple[int, int, float, float]] = {}  # id -> (number, role, length, width)
        self.step_seconds = 0.0  # wall time in SUMO's own simulationStep (the rest is this module's)
        self._speeds_set: list[int] = []
        self.number: dict[str, int] = {}  # SUMO id -> TrafficState id
        self.other_starts: dict[int, float] = {}  # further lane changers' t_start, by scene index
        self.other_y: dict[int, float] = {}  # their lateral position (m) as last commanded

    def _adopt(self, scene: Scene, sumo_ids: list[str]) -> None:
        """The scene's arrays, and which SUMO vehicle each of its columns is."""
        self.scene, self.t0, self.ids = scene, scene.state.t, sumo_ids
        self.state = scene.state.copy()
        self.braking = BrakingMonitor(
            scene.ids, np.isin(scene.roles, (ROLE_HV, ROLE_AV)), scene.params.hard_braking_decel,
            scene.params.emergency_decel,
        )  # fmt: skip
        self.number.update({vid: int(v) for vid, v in zip(sumo_ids, scene.ids, strict=True)})
        self._background_base = 10 * first_obstacle_id(len(scene.target_lane))

    # ------------------------------------------------------------------ start and stop

    def _launch(self, network: Path, route_files: list[str]) -> None:
        """Start SUMO on the network and route files (SumoError with SUMO's message)."""
        settings, traci = self.settings, self.traci
        command = [
            "sumo", "-n", str(network), "-r", ",".join(route_files), "--step-length", f"{self.dt:g}",
            "--lateral-resolution", f"{settings['lateral_resolution']:g}", "--seed", str(self.config["seed"]),
            "--step-method.ballistic", str(settings["step_method"] == "ballistic").lower(),
            "--collision.action", "warn", "--collision.mingap-factor", "0", "--collision.check-junctions", "true",
            "--no-step-log", str(not settings["step_log"]).lower(), "--time-to-teleport", "-1",
            "--default.action-step-length", f"{self.dt:g}", "--no-warnings", "true",
        ]  # fmt: skip
        try:
            traci.start(command)
        except traci.TraCIException as error:
            raise SumoError(f"SUMO refused to start on {network}, {', '.join(route_files)}: {error}") from None
        _running.append(self)

    def _road(self, network: Path) -> None:
        self.network = network
        self.road = sumo_scenario.road_layout(network, self.settings["route"])
        self.y0 = self.road.y0
        if abs(self.road.lane_width - self.lane_width) > 1e-6:
            raise ConfigError(
                f"sumo.network: the lanes of {self.road.edges[0]!r} are {self.road.lane_width:g} m apart; "
                f"lane_change.lane_width is {self.lane_width:g} m"
            )

    def _routes_file(self) -> Path:
        path = Path(self.settings["routes"])
        if not path.is_file():
            raise ConfigError(f"sumo.routes: {path}: no such file")
        return path

    def _follow_scene(self) -> None:
        """The scene's vehicles keep their lanes from t0 (AV_LC's change is ParetoLane's), and their
        state comes back every step."""
        for vid in self.ids:
            self.traci.vehicle.setLaneChangeMode(vid, LANE_CHANGE_OFF)
            self.traci.vehicle.subscribe(vid, (POSITION, SPEED, ACCELERATION, LANE_INDEX))

    def _start_native(self, drivers: dict) -> None:
        settings, traci, t0 = self.settings, self.traci, self.config["lane_change"]["t0"]
        self._road(sumo_scenario.build_network(settings, self.folder, 0.0, 0.0, self.lane_width))
        self.routes = self._routes_file()
        self._launch(self.network, [str(self.routes)])
        for _ in range(round(t0 / self.dt)):  # SUMO's own traffic up to t0, unpublished
            traci.simulationStep()
        self._sumo_t0 = traci.simulation.getTime()  # = t0: the steps from here count
        scene, sumo_ids = scene_at_t0(traci, settings["av_lc"], t0, drivers)
        self._adopt(scene, sumo_ids)
        self._follow_scene()
        for vid in traci.vehicle.getIDList():
            if vid not in self.number:
                self._add_background(vid)
        self._read()

    def _start(self) -> None:
        scene, settings, traci = self.scene, self.settings, self.traci
        x_start, x_end = sumo_scenario.road_extent(scene, self.config, settings)
        self._road(sumo_scenario.build_network(settings, self.folder, x_start, x_end, self.lane_width))
        routes = sumo_scenario.write_routes(scene, self.folder, self.road, self.dt, settings, self.config["seed"])
        self.routes = routes
        route_files = [str(routes)] + ([str(self._routes_file())] if settings["routes"] else [])
        self._launch(self.network, route_files)
        traci.simulationStep()  # SUMO inserts the vehicles departing at its time 0 in its first step
        self._sumo_t0 = traci.simulation.getTime()
        present = set(traci.vehicle.getIDList())
        missing = [vid for vid in self.ids if vid not in present]
        if missing:
            raise SumoError(f"SUMO did not insert vehicle(s) {', '.join(missing[:5])} of {routes}")
        self._follow_scene()
        for i in self._speeds_set:
            traci.vehicle.setSpeedMode(self.ids[i], SPEED_MODE_OFF)
            traci.vehicle.setSpeed(self.ids[i], float(self.state.v[i]))
        self._track_background()
        self._read()
        inserted = self._positions_match()
        if inserted is not None:
            raise SumoError(f"SUMO placed vehicle {inserted} elsewhere than the scene at t0")

    def close(self) -> None:
        """End the SUMO run (idempotent); a folder of our own is removed."""
        if self in _running:
            _running.remove(self)
            self.traci.close()
        if self._own_folder and self.folder.exists():
            shutil.rmtree(self.folder, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ SceneSimulator's interface

    def cancel_lane_change(self) -> None:
        self._drop_schedule()

    def end_lane_change(self) -> None:
        """Back in its own lane (an abort): SUMO's IDM and safety checks again."""
        self.t_start, self.insertion_time, self.y_av_lc = None, None, 0.0
        self.traci.vehicle.setSpeedMode(self.ids[self.scene.av_lc], DEFAULT_SPEED_MODE)
        self.traci.vehicle.setSpeed(self.ids[self.scene.av_lc], -1)

    def finish_lane_change(self, lane_width: float, index: int | None = None) -> None:
        """Arrived: SUMO's IDM in the target lane from now on (AV_LC, or the lane changer `index`)."""
        own = index is None or index == self.scene.av_lc
        vid = self.ids[self.scene.av_lc if own else index]
        self.traci.vehicle.setSpeedMode(vid, DEFAULT_SPEED_MODE)
        self.traci.vehicle.setSpeed(vid, -1)  # -1: back to the car-following model
        if not own:
            self.other_starts.pop(index, None)
            return
        self.y_av_lc, self.finished = lane_width, True
        if self.insertion_time is None:
            self.insertion_time = self.t

    def schedule_lane_change(self, t_start: float, index: int | None = None) -> None:
        """AV_LC's lane change from t_start; with `index`, that further lane changer's."""
        if index is None or index == self.scene.av_lc:
            super().schedule_lane_change(t_start)
        else:
            self.other_starts[index] = t_start

    def in_stage2(self, t: float | None = None, index: int | None = None) -> bool:
        """Whether AV_LC's (with `index`: that lane changer's) motion comes from outside at time t."""
        if index is None or index == self.scene.av_lc:
            return super().in_stage2(t)
        t = self.t if t is None else t
        start = self.other_starts.get(index)
        return start is not None and t >= start - 1e-9

    def prescribe(self, index: int, accel, start: float) -> None:
        """From `start`, vehicle `index`'s speed follows accel(t) (a fault), never below 0."""
        self.prescribed[index] = (start, accel)

    def schedule_join(self, index: int, t: float, behind: int, model: int) -> None:
        raise ConfigError("fault.kind: 'upstream_joiner' is not run by the sumo backend")

    def advance(self, av_lc=None, others: dict | None = None) -> PlatoonState:
        """Step once; in stage 2 `av_lc` gives AV_LC's (x, y, v, a) at the end of the step (a
        tuple or a callable of that time), set on SUMO before it steps; `others` the further lane
        changers' (scene index -> a tuple, or None before their t_start)."""
        traci, i, t = self.traci, self.scene.av_lc, self.t
        stage2 = self.in_stage2(t)
        for j, (start, accel) in self.prescribed.items():
            if t >= start - 1e-9:
                vid = self.ids[j]
                traci.vehicle.setSpeedMode(vid, SPEED_MODE_OFF)
                traci.vehicle.setSpeed(vid, max(float(self.state.v[j] + accel(t) * self.dt), 0.0))
        commanded = None
        if stage2:
            if av_lc is None:
                raise ValueError(f"AV_LC's motion is needed at t = {t + self.dt:.2f} s (stage 2)")
            commanded = av_lc(t + self.dt) if callable(av_lc) else av_lc
            self._move(i, *commanded, self.y_av_lc)
        moved = {j: motion for j, motion in (others or {}).items() if motion is not None}
        for j, motion in moved.items():
            if not self.in_stage2(t, j):
                raise ValueError(f"vehicle {self.ids[j]}'s motion before its t_start")
            self._move(j, *motion, self.other_y.get(j, 0.0))
        started = time.perf_counter()
        try:
            traci.simulationStep()
            self.step_seconds += time.perf_counter() - started
        except traci.TraCIException as error:
            raise SumoError(f"SUMO failed at t = {t:.2f} s: {error}") from None
        self.steps_done += 1
        if abs(traci.simulation.getTime() - self._sumo_t0 - self.steps_done * self.dt) > 1e-6:
            raise SumoError(f"SUMO's clock is at {traci.simulation.getTime():g} s, not t0 + {self.t - self.t0:g} s")
        previous_a = self.state.a.copy()
        self._track_background()  # before the read: a vehicle that departed now is subscribed to
        self._read()
        if commanded is not None:  # the plant's state (SUMO holds its pose to ~1e-7 m after moveToXY)
            self.state.x[i], self.y_av_lc, self.state.v[i], self.state.a[i] = commanded
        for j, (x, y, v, a) in moved.items():
            self.state.x[j], self.other_y[j], self.state.v[j], self.state.a[j] = x, y, v, a
        self.state.jerk = (self.state.a - previous_a) / self.dt
        self.braking.update(self.state.t, self.state.a)
        if self.insertion_time is None and self.t_start is not None:
            follower_leader = traci.vehicle.getLeader(self.ids[self.scene.follower], 200.0)
            if follower_leader and follower_leader[0] == self.ids[i]:
                self.insertion_time = self.state.t
        for collision in traci.simulation.getCollisions():
            pair = (self.number[collision.collider], self.number[collision.victim])
            if frozenset(pair) not in self._seen:  # once per pair, whichever SUMO calls the collider
                self._seen.add(frozenset(pair))
                self.collisions.append(CollisionEvent(self.state.t, *pair))
        return self.state

    # ------------------------------------------------------------------ state

    def _move(self, index: int, x: float, y: float, v: float, a: float, y_before: float) -> None:
        """A lane changer's pose and speed at the end of the coming step, SUMO's own logic off for it."""
        vid, traci = self.ids[index], self.traci
        # its angle: the front bumper's direction over the step (the interface passes no heading)
        heading = math.atan2(y - y_before, max(x - self.state.x[index], 1e-9))
        lane = 1 if abs(y) > self.lane_width / 2 else 0
        edge = self.road.edges[self.road.edge_at(x) or 0]  # a hint: keepRoute=2 places it by x, y alone
        try:
            traci.vehicle.setSpeedMode(vid, SPEED_MODE_OFF)
            traci.vehicle.moveToXY(
                vid, edge, lane, float(x), float(y + self.y0), 90.0 - math.degrees(heading), keepRoute=2
            )
            traci.vehicle.setSpeed(vid, max(float(v), 0.0))
        except traci.TraCIException as error:
            raise SumoError(f"SUMO refused vehicle {vid}'s pose at t = {self.t + self.dt:.2f} s: {error}") from None

    def _track_background(self) -> None:
        """The vehicles that departed this step join the published traffic; the arrived leave it."""
        for vid in self.traci.simulation.getDepartedIDList():
            if vid not in self.number:
                self._add_background(vid)
        for vid in self.traci.simulation.getArrivedIDList():
            self.background.pop(vid, None)

    def _add_background(self, vid: str) -> None:
        """A vehicle of the routes file that is not in the scene (ids from 10 x the stopped
        vehicles' first, in departure order). Beside a scene the scenario built it keeps its lane,
        2 or up; in a scene SUMO built it drives on SUMO's own models, on any lane."""
        traci, native = self.traci, self.settings["scene"] == "sumo"
        lane = traci.vehicle.getLaneIndex(vid)
        if lane < 2 and not native:
            raise SumoError(
                f"sumo.routes: vehicle {vid} departed on lane {lane}; background traffic drives on lanes 2 and up "
                "(0 and 1 are the scene's origin and target lanes)"
            )
        if not native:
            traci.vehicle.setLaneChangeMode(vid, LANE_CHANGE_OFF)
        traci.vehicle.subscribe(vid, (POSITION, SPEED, ACCELERATION, LANE_INDEX))
        number = self._background_base + len(self.number) - len(self.ids)
        role = sumo_scenario.role_of_type(traci.vehicle.getTypeID(vid))
        self.number[vid] = number
        self.background[vid] = (number, role, traci.vehicle.getLength(vid), traci.vehicle.getWidth(vid))

    def background_columns(self) -> tuple[np.ndarray, ...] | None:
        """(ids, lanes, roles, x, y, heading, v, a, jerk, length, width) of the background traffic now,
        in departure order; None without any. Its heading and jerk are not modelled here (0)."""
        if not self.background:
            return None
        rows = [(*self.background[vid], self._results[vid]) for vid in self.background]
        n = len(rows)
        ids, roles = np.array([r[0] for r in rows]), np.array([r[1] for r in rows])
        length, width = np.array([r[2] for r in rows]), np.array([r[3] for r in rows])
        x = np.array([r[4][POSITION][0] for r in rows])
        y = np.array([r[4][POSITION][1] - self.y0 for r in rows])
        lanes = np.array([sumo_scenario.LANE_OF_SUMO.get(r[4][LANE_INDEX], r[4][LANE_INDEX]) for r in rows])
        v, a = np.array([r[4][SPEED] for r in rows]), np.array([r[4][ACCELERATION] for r in rows])
        return ids, lanes, roles, x, y, np.zeros(n), v, a, np.zeros(n), length, width

    def _read(self) -> None:
        """The scene's state from this step's subscriptions (kept for `background_columns`)."""
        self._results = results = self.traci.vehicle.getAllSubscriptionResults()
        s = self.state
        s.t = self.t
        self.lateral, self.sumo_lanes = np.empty(len(self.ids)), np.empty(len(self.ids), dtype=int)
        for k, vid in enumerate(self.ids):
            values = results.get(vid)
            if values is None:  # SUMO removes a vehicle at the end of its route
                raise SumoError(
                    f"vehicle {vid} left SUMO's network at t = {self.t:.1f} s (the route ends at "
                    f"x = {self.road.ends[-1]:.0f} m; a built road is as long as `duration` needs)"
                )
            (s.x[k], y), s.v[k], s.a[k] = values[POSITION], values[SPEED], values[ACCELERATION]
            self.lateral[k], self.sumo_lanes[k] = y - self.y0, values[LANE_INDEX]

    def _positions_match(self) -> str | None:
        """The id of a vehicle SUMO placed elsewhere than the scene, or None."""
        expected = self.scene.state
        y = np.where(self.scene.lanes == TARGET_LANE, self.lane_width, 0.0)
        wrong = (np.abs(self.state.x - expected.x) > 1e-6) | (np.abs(self.lateral - y) > 1e-6)
        wrong |= np.abs(self.state.v - expected.v) > 1e-6
        return self.ids[int(np.argmax(wrong))] if wrong.any() else None


def scene_at_t0(traci, av_lc: str, t0: float, drivers: dict):
    """The Scene SUMO's traffic makes at t0 around vehicle `av_lc` (on lane 0), and the SUMO id of
    each of its columns: the lane-1 vehicles are the target lane (1, 2, .. front to back), the
    stopped lane-0 vehicles ahead of AV_LC the stopped vehicles; SumoError/ConfigError naming
    what is missing (the vehicle, a target-lane vehicle ahead or behind)."""
    present = traci.vehicle.getIDList()
    if av_lc not in present:
        raise SumoError(f"sumo.av_lc: {av_lc!r} is not a vehicle in SUMO at t0 = {t0:g} s ({len(present)} there)")
    lane = {vid: traci.vehicle.getLaneIndex(vid) for vid in present}
    x = {vid: traci.vehicle.getPosition(vid)[0] for vid in present}
    v = {vid: traci.vehicle.getSpeed(vid) for vid in present}
    if lane[av_lc] != 0:
        raise SumoError(f"sumo.av_lc: {av_lc!r} is on lane {lane[av_lc]} at t0; AV_LC changes from lane 0 to 1")
    target = sorted((vid for vid in present if lane[vid] == 1), key=lambda vid: -x[vid])
    stopped = sorted(
        (vid for vid in present if lane[vid] == 0 and vid != av_lc and x[vid] > x[av_lc] and v[vid] < 0.1),
        key=lambda vid: x[vid],
    )
    base = first_obstacle_id(len(target))
    vids = [*target, av_lc, *stopped]
    numbers = [*range(1, len(target) + 1), 0, *(base + k for k in range(len(stopped)))]
    roles = [sumo_scenario.role_of_type(traci.vehicle.getTypeID(vid)) for vid in target]
    roles += [ROLE_AV_LC] + [ROLE_OBSTACLE] * len(stopped)
    lanes = [TARGET_LANE] * len(target) + [ORIGIN_LANE] * (1 + len(stopped))
    column = np.array
    try:
        scene = scene_from_vehicles(
            t0, column(numbers), column(lanes), column(roles), column([x[vid] for vid in vids]),
            column([v[vid] for vid in vids]), column([traci.vehicle.getAcceleration(vid) for vid in vids]),
            np.zeros(len(vids)), column([traci.vehicle.getLength(vid) for vid in vids]),
            column([traci.vehicle.getWidth(vid) for vid in vids]), 0, TARGET_LANE, drivers,
        )  # fmt: skip
    except SceneInputError as error:
        raise ConfigError(f"sumo.av_lc: {av_lc!r} at t0 = {t0:g} s: {error}") from None
    by_number = dict(zip(numbers, vids, strict=True))
    return scene, [by_number[int(n)] for n in scene.ids]

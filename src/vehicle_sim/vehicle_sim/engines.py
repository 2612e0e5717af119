"""The traffic engine a run steps from t0: the builtin simulator or SUMO (scenario `backend:`)."""

from __future__ import annotations

from pathlib import Path

from vehicle_sim.run import SceneSimulator
from vehicle_sim.scenario import Scene


def scene_simulator(scene: Scene, config: dict, folder: Path | str | None = None):
    """A SceneSimulator, or a SumoSimulator with its interface (SUMO's files in `folder`, else a
    temporary one); close it with `close_simulator` (libsumo runs one instance per process)."""
    if config["backend"] == "sumo":
        from vehicle_sim.sumo_backend import SumoSimulator  # libsumo is loaded only when asked for

        return SumoSimulator(scene, config, folder)
    return SceneSimulator(scene, config)


# m: a centre this close to the lane line counts as over it. A quintic lane change is exactly on
# the line at its midpoint, and a tracked car a hair either side: the tie is decided the conservative
# way (seen), and alike in the kernels and the scalar reference, whose rounding differs there
LINE_TOLERANCE = 1e-6


def engine_drivers(config: dict, drivers: dict) -> dict:
    """`drivers` with the car-following models the scenario's engine drives, for a model that predicts
    it (the RSU): the builtin engine drives the drivers' own, SUMO its own (`sumo_drivers`)."""
    return sumo_drivers(drivers) if config["backend"] == "sumo" else drivers


def sumo_drivers(drivers: dict) -> dict:
    """`drivers` as SUMO drives them: its AVs on its IDM, without the constant-acceleration heuristic
    (`av.model: idm`; `sumo_scenario` and `workzone_scenario` write their vTypes). A new dict."""
    return {**drivers, "av": {**drivers["av"], "model": "idm"}}


def followers_see(config: dict) -> tuple[str, float]:
    """(insertion rule, lateral offset): from when the engine's target-lane followers follow a lane
    changer. The builtin engine: the scenario's `lane_change.insertion_rule`; SUMO: once the
    changer's centre is over the lane line (`lateral_overlap` at half a lane width, less
    LINE_TOLERANCE) — it places a changer moved by moveToXY in the lane its centre is in, at any
    sublane width (measured)."""
    lane_change = config["lane_change"]
    if config["backend"] == "sumo":
        return "lateral_overlap", lane_change["lane_width"] / 2 - LINE_TOLERANCE
    return lane_change["insertion_rule"], lane_change["insertion_lateral_offset"]


def close_simulator(sim) -> None:
    """End a SUMO run; nothing to do for the builtin simulator."""
    close = getattr(sim, "close", None)
    if close is not None:
        close()


def sumo_scene_simulator(config: dict, drivers: dict, folder: Path | str | None = None):
    """A SumoSimulator whose scene SUMO makes at t0 (`sumo.scene: sumo`); `.scene` holds it."""
    from vehicle_sim.sumo_backend import SumoSimulator

    return SumoSimulator.from_sumo(config, drivers, folder)

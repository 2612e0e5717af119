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


def close_simulator(sim) -> None:
    """End a SUMO run; nothing to do for the builtin simulator."""
    close = getattr(sim, "close", None)
    if close is not None:
        close()


def sumo_scene_simulator(config: dict, drivers: dict, folder: Path | str | None = None):
    """A SumoSimulator whose scene SUMO makes at t0 (`sumo.scene: sumo`); `.scene` holds it."""
    from vehicle_sim.sumo_backend import SumoSimulator

    return SumoSimulator.from_sumo(config, drivers, folder)

"""Driver parameters: YAML schema, defaults, and per-vehicle parameter arrays."""

from __future__ import annotations

from dataclasses import dataclass, fields
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError, Field, load_config

from vehicle_sim import kernels
from vehicle_sim.car_following import IdmParams, LcmParams

# model codes; EXTERNAL: driven from outside (AV_LC, obstacles); defined with the compiled step
from vehicle_sim.kernels import AV, EXTERNAL, HV

MODEL_NAMES = {HV: "HV", AV: "AV", EXTERNAL: "external"}

_POS = 1e-6  # smallest positive value accepted where zero would divide
AV_MODELS = ("idm", "acc")  # av.model: IDM as the paper prints it, or ACC (IDM + CAH, Kesting et al. 2010)


def _bounds(kind: str) -> dict:
    """The physical-bound keys every driver class has (SUMO's passenger-car vType values)."""
    return {
        "emergency_decel": Field(
            float, 9.0, "m/s^2", f"{kind}: largest deceleration the vehicle can apply (SUMO emergencyDecel)", 1.0, 15.0
        ),
        "hard_braking_decel": Field(
            float,
            4.5,
            "m/s^2",
            f"{kind}: applied deceleration above which braking is logged as hard (SUMO decel)",
            0.5,
            15.0,
        ),
    }


DRIVER_SCHEMA = {
    "hv": {
        "max_accel": Field(float, 5.0, "m/s^2", "LCM A, maximum acceleration", _POS, 20.0),
        "desired_speed": Field(float, 33.0, "m/s", "LCM v_desire", 1.0, 70.0),
        "decel": Field(float, 4.0, "m/s^2", "LCM b, maximum confident deceleration", _POS, 20.0),
        "leader_decel": Field(float, 4.0, "m/s^2", "LCM B, estimated leader deceleration", _POS, 20.0),
        "reaction_time": Field(float, 1.0, "s", "LCM tau, reaction delay", 0.0, 5.0),
        "jam_distance": Field(
            float,
            3.0,
            "m",
            "LCM standstill gap added to eq. 2's s* (0: eq. 2 as printed)",
            0.0,
            50.0,
        ),
        "length": Field(float, 5.0, "m", "vehicle length", 1.0, 30.0),
        "width": Field(float, 2.0, "m", "vehicle width", 0.5, 4.0),
        **_bounds("HV"),
    },
    "av": {
        "model": Field(
            str, "acc", "", "car-following model: idm (eq. 5-6 as printed) or acc (IDM + CAH)", choices=AV_MODELS
        ),
        "coolness": Field(float, 0.99, "-", "ACC coolness factor c (Kesting et al. 2010); 0 = IDM", 0.0, 1.0),
        "max_accel": Field(float, 0.73, "m/s^2", "IDM A, maximum acceleration", _POS, 20.0),
        "desired_speed": Field(float, 31.0, "m/s", "IDM v0", 1.0, 70.0),
        "comfort_decel": Field(float, 1.67, "m/s^2", "IDM b, comfortable deceleration", _POS, 20.0),
        "time_headway": Field(float, 1.6, "s", "IDM T, desired time headway", 0.0, 10.0),
        "jam_distance": Field(float, 2.0, "m", "IDM s_jam, standstill gap", 0.0, 50.0),
        "s1": Field(float, 0.0, "m", "IDM s1, speed-dependent minimum spacing", 0.0, 50.0),
        "delta": Field(float, 4.0, "-", "IDM acceleration exponent", 1.0, 10.0),
        "length": Field(float, 5.0, "m", "vehicle length", 1.0, 30.0),
        "width": Field(float, 2.0, "m", "vehicle width", 0.5, 4.0),
        **_bounds("AV"),
    },
}


def default_drivers_file() -> Path:
    return Path(str(resources.files("vehicle_sim") / "config" / "drivers.yaml"))


def load_drivers(path: Path | str | None = None, overrides: tuple[str, ...] | list[str] = ()) -> dict:
    """Driver parameters from `path` (default: the shipped drivers.yaml) and overrides, validated."""
    drivers = load_config(DRIVER_SCHEMA, default_drivers_file() if path is None else path, overrides)
    for kind in DRIVER_SCHEMA:
        bounds = drivers[kind]
        if bounds["emergency_decel"] < bounds["hard_braking_decel"]:
            raise ConfigError(
                f"{kind}.emergency_decel: {bounds['emergency_decel']:g} m/s^2 is below "
                f"{kind}.hard_braking_decel {bounds['hard_braking_decel']:g} m/s^2; allowed >= it"
            )
    return drivers


@dataclass
class DriverParams:
    """Per-vehicle parameter arrays, all of shape (n,); unused entries hold harmless values.

    `model` selects the law per vehicle (HV, AV, EXTERNAL). Heterogeneous drivers are
    just different values in the arrays.
    """

    model: np.ndarray
    length: np.ndarray
    width: np.ndarray
    max_accel: np.ndarray
    desired_speed: np.ndarray
    decel: np.ndarray  # LCM b
    leader_decel: np.ndarray  # LCM B
    reaction_time: np.ndarray  # LCM tau (0 for non-HV)
    comfort_decel: np.ndarray  # IDM b
    time_headway: np.ndarray
    jam_distance: np.ndarray  # IDM s_jam for AVs, LCM standstill gap for HVs
    s1: np.ndarray
    delta: np.ndarray
    coolness: np.ndarray  # ACC's c; 0: IDM (and for non-AVs)
    emergency_decel: np.ndarray  # bound of the applied deceleration (m/s^2)
    hard_braking_decel: np.ndarray  # applied deceleration logged as hard braking (m/s^2)

    @cached_property
    def lcm(self) -> LcmParams:
        return LcmParams(
            self.max_accel, self.desired_speed, self.decel, self.leader_decel, self.reaction_time, self.jam_distance
        )

    @cached_property
    def idm(self) -> IdmParams:
        return IdmParams(
            self.max_accel,
            self.desired_speed,
            self.comfort_decel,
            self.time_headway,
            self.jam_distance,
            self.s1,
            self.delta,
        )

    @cached_property
    def kernel_table(self) -> np.ndarray:
        """(kernels.PARAMETER_ROWS, n): the parameters as the compiled step reads them, row kernels.P_*."""
        rows = {
            kernels.P_MAX_ACCEL: self.max_accel,
            kernels.P_DESIRED_SPEED: self.desired_speed,
            kernels.P_DECEL: self.decel,
            kernels.P_LEADER_DECEL: self.leader_decel,
            kernels.P_REACTION_TIME: self.reaction_time,
            kernels.P_TIME_HEADWAY: self.time_headway,
            kernels.P_JAM_DISTANCE: self.jam_distance,
            kernels.P_S1: self.s1,
            kernels.P_DELTA: self.delta,
            kernels.P_ROOT_AB: self.idm.root_ab,
            kernels.P_COMFORT_DECEL: self.comfort_decel,
            kernels.P_COOLNESS: self.coolness,
            kernels.P_EMERGENCY_DECEL: self.emergency_decel,
        }
        table = np.empty((kernels.PARAMETER_ROWS, self.count))
        for row, values in rows.items():
            table[row] = values
        return table

    @property
    def count(self) -> int:
        return int(self.model.shape[0])

    def subset(self, index) -> DriverParams:
        return DriverParams(**{f.name: getattr(self, f.name)[index] for f in fields(self)})


def lcm_params(drivers: dict) -> LcmParams:
    """The HV class's LCM parameters as floats, from a `load_drivers` dict."""
    hv = drivers["hv"]
    return LcmParams(
        hv["max_accel"], hv["desired_speed"], hv["decel"], hv["leader_decel"], hv["reaction_time"], hv["jam_distance"]
    )


def idm_params(drivers: dict) -> IdmParams:
    """The AV class's IDM parameters as floats, from a `load_drivers` dict."""
    av = drivers["av"]
    return IdmParams(
        av["max_accel"],
        av["desired_speed"],
        av["comfort_decel"],
        av["time_headway"],
        av["jam_distance"],
        av["s1"],
        av["delta"],
    )


def driver_params(models: list[int] | np.ndarray, drivers: dict) -> DriverParams:
    """Arrays for vehicles of the given model codes, from a `load_drivers` dict.

    EXTERNAL vehicles get the AV's size and IDM values (used only if they fall back to IDM).
    """
    models = np.asarray(models, dtype=np.int8)
    hv, av = drivers["hv"], drivers["av"]
    is_hv = models == HV

    def pick(hv_value: float, av_value: float) -> np.ndarray:
        return np.where(is_hv, hv_value, av_value).astype(float)

    return DriverParams(
        model=models,
        length=pick(hv["length"], av["length"]),
        width=pick(hv["width"], av["width"]),
        max_accel=pick(hv["max_accel"], av["max_accel"]),
        desired_speed=pick(hv["desired_speed"], av["desired_speed"]),
        decel=np.full(models.shape, hv["decel"]),
        leader_decel=np.full(models.shape, hv["leader_decel"]),
        reaction_time=np.where(is_hv, hv["reaction_time"], 0.0),
        comfort_decel=np.full(models.shape, av["comfort_decel"]),
        time_headway=np.full(models.shape, av["time_headway"]),
        jam_distance=pick(hv["jam_distance"], av["jam_distance"]),
        s1=np.full(models.shape, av["s1"]),
        delta=np.full(models.shape, av["delta"]),
        coolness=np.where(is_hv, 0.0, av_coolness(drivers)),
        emergency_decel=pick(hv["emergency_decel"], av["emergency_decel"]),
        hard_braking_decel=pick(hv["hard_braking_decel"], av["hard_braking_decel"]),
    )


def av_coolness(drivers: dict) -> float:
    """The AV class's ACC coolness, 0 (plain IDM) with av.model = idm."""
    return drivers["av"]["coolness"] if drivers["av"]["model"] == "acc" else 0.0

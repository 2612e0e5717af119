"""Driver parameters: YAML schema, defaults, and per-vehicle parameter arrays."""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from functools import cached_property
from importlib import resources
from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError, Field, load_config

from vehicle_sim import kernels
from vehicle_sim.car_following import IdmParams, LcmParams
from vehicle_sim.driver_draws import class_values, nominal

# model codes; EXTERNAL: driven from outside (AV_LC, obstacles); defined with the compiled step
from vehicle_sim.kernels import AV, EXTERNAL, HV

MODEL_NAMES = {HV: "HV", AV: "AV", EXTERNAL: "external"}

_POS = 1e-6  # smallest positive value accepted where zero would divide
AV_MODELS = ("idm", "acc")  # av.model: IDM as the paper prints it, or ACC (IDM + CAH, Kesting et al. 2010)


def _bounds(kind: str) -> dict:
    """The physical-bound and noise keys every driver class has (bounds: SUMO's passenger-car vType)."""
    return {
        "noise_sigma": Field(
            float, 0.0, "m/s^2", f"{kind}: sd of the coloured acceleration noise (AR(1)); 0 = off", 0.0, 3.0
        ),
        "noise_correlation_time": Field(
            float, 1.4, "s", f"{kind}: correlation time of the acceleration noise", 0.05, 100.0
        ),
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


# model parameters that may be a distribution (drawn per vehicle) instead of a number
DISTRIBUTED_KEYS = {
    "hv": ("max_accel", "desired_speed", "decel", "leader_decel", "reaction_time", "jam_distance"),
    "av": ("max_accel", "desired_speed", "comfort_decel", "time_headway", "jam_distance", "s1", "delta", "coolness"),
}
for _kind, _keys in DISTRIBUTED_KEYS.items():
    for _key in _keys:
        DRIVER_SCHEMA[_kind][_key] = replace(DRIVER_SCHEMA[_kind][_key], distribution=True)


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


def nominal_drivers(drivers: dict) -> dict:
    """`drivers` with every distribution replaced by its nominal value (what a class model assumes)."""
    return {kind: {key: nominal(value) for key, value in values.items()} for kind, values in drivers.items()}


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
    noise_sigma: np.ndarray  # sd of the AR(1) acceleration noise (m/s^2); 0: none
    noise_correlation_time: np.ndarray  # its correlation time (s)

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

    def table(self) -> tuple[list[str], np.ndarray]:
        """(names, values (n, len(names))): every per-vehicle parameter, the model code first."""
        names = [f.name for f in fields(self)]
        return names, np.column_stack([np.asarray(getattr(self, name), float) for name in names])

    @property
    def count(self) -> int:
        return int(self.model.shape[0])

    def subset(self, index) -> DriverParams:
        return DriverParams(**{f.name: getattr(self, f.name)[index] for f in fields(self)})

    def appended(self, other: DriverParams) -> DriverParams:
        """These vehicles' parameters followed by `other`'s."""
        return DriverParams(**{f.name: np.append(getattr(self, f.name), getattr(other, f.name)) for f in fields(self)})


def lcm_params(drivers: dict) -> LcmParams:
    """The HV class's LCM parameters as floats, from a `load_drivers` dict."""
    hv = nominal_drivers(drivers)["hv"]
    return LcmParams(
        hv["max_accel"], hv["desired_speed"], hv["decel"], hv["leader_decel"], hv["reaction_time"], hv["jam_distance"]
    )


def idm_params(drivers: dict) -> IdmParams:
    """The AV class's IDM parameters as floats, from a `load_drivers` dict."""
    av = nominal_drivers(drivers)["av"]
    return IdmParams(
        av["max_accel"],
        av["desired_speed"],
        av["comfort_decel"],
        av["time_headway"],
        av["jam_distance"],
        av["s1"],
        av["delta"],
    )


def driver_params(models: list[int] | np.ndarray, drivers: dict, numbers=None, seed: int = 0) -> DriverParams:
    """Arrays for vehicles of the given model codes, from a `load_drivers` dict.

    A parameter given as a distribution is drawn for each vehicle whose entry of `numbers`
    (its vehicle number, >= 1) is given, from `seed` (`driver_draws`); vehicles without a
    number (0, or `numbers` None) get its nominal value. EXTERNAL vehicles get the AV's size
    and IDM values (used only if they fall back to IDM).
    """
    models = np.asarray(models, dtype=np.int8)
    numbers = np.zeros(models.shape, dtype=np.int64) if numbers is None else np.asarray(numbers, dtype=np.int64)
    is_hv = models == HV

    def value(kind: str, key: str) -> np.ndarray:
        index = list(DRIVER_SCHEMA[kind]).index(key)
        return class_values(drivers[kind][key], seed, kind, index, numbers)

    def pick(key: str) -> np.ndarray:
        return np.where(is_hv, value("hv", key), value("av", key))

    return DriverParams(
        model=models,
        length=pick("length"),
        width=pick("width"),
        max_accel=pick("max_accel"),
        desired_speed=pick("desired_speed"),
        decel=value("hv", "decel"),
        leader_decel=value("hv", "leader_decel"),
        reaction_time=np.where(is_hv, value("hv", "reaction_time"), 0.0),
        comfort_decel=value("av", "comfort_decel"),
        time_headway=value("av", "time_headway"),
        jam_distance=pick("jam_distance"),
        s1=value("av", "s1"),
        delta=value("av", "delta"),
        coolness=np.where(is_hv, 0.0, value("av", "coolness") if drivers["av"]["model"] == "acc" else 0.0),
        emergency_decel=pick("emergency_decel"),
        hard_braking_decel=pick("hard_braking_decel"),
        noise_sigma=np.where(models == EXTERNAL, 0.0, pick("noise_sigma")),
        noise_correlation_time=pick("noise_correlation_time"),
    )

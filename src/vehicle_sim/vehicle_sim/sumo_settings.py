"""The scenario's `backend` and `sumo:` keys (schema and the checks across keys), without SUMO.

vehicle_sim.scenario validates them with the rest of a scenario; vehicle_sim.sumo_scenario and
vehicle_sim.sumo_backend read them (docs/SUMO.md says what each does).
"""

from __future__ import annotations

from lc_ros.config_io import ConfigError, Field

BACKENDS = ("builtin", "sumo")
SUMO_SCHEMA = {
    "network": Field(
        str, "", "", "a SUMO .net.xml, or a .nod.xml built with `edges` by netconvert; '' = a straight road"
    ),
    "edges": Field(str, "", "", "with a .nod.xml network: its .edg.xml"),
    "route": Field(str, "", "", "the edges the scene drives on, in order, space-separated ('' = the built road's)"),
    "segment_length": Field(float, 1000.0, "m", "length of each edge of the built road", 100.0, 100000.0),
    "extra_lanes": Field(int, 0, "", "lanes of the built road beyond the target lane (for `routes`' traffic)", 0, 6),
    "background_density": Field(
        float, 0.0, "veh/km", "vehicles per km placed at t0 on each extra lane (SUMO's default drivers)", 0.0, 150.0
    ),
    "background_speed": Field(float, 30.0, "m/s", "their speed at t0 and desired speed", 0.0, 60.0),
    "background_av_share": Field(float, 0.5, "", "their share of AVs (IDM; the rest Krauss)", 0.0, 1.0),
    "routes": Field(
        str,
        "",
        "",
        "a .rou.xml of background traffic (vTypes, flows, vehicles; SUMO time 0 = t0) on lanes 2 "
        "and up; route 'road' is the scene's route from end to end",
    ),
    "scene": Field(
        str,
        "scenario",
        "",
        "who makes the scene at t0: the scenario (its warm-up) or SUMO (`routes`, `av_lc`)",
        choices=("scenario", "sumo"),
    ),
    "av_lc": Field(str, "", "", "with scene sumo: the SUMO vehicle that becomes AV_LC at t0 (on lane 0)"),
    "step_method": Field(
        str, "ballistic", "", "SUMO's integration (ballistic: as vehicle_sim)", choices=("ballistic", "euler")
    ),
    "lateral_resolution": Field(
        float, 0.5, "m", "SUMO's sublane width (a changer moved by moveToXY is seen once its centre is over)", 0.05, 3.5
    ),
    "hv_sigma": Field(float, 0.0, "", "Krauss driver imperfection of the HVs (0: deterministic)", 0.0, 1.0),
    "road_behind": Field(float, 200.0, "m", "built road behind the last vehicle at t0", 10.0, 10000.0),
    "road_ahead_margin": Field(float, 500.0, "m", "built road beyond the farthest a vehicle can go", 0.0, 100000.0),
    "step_log": Field(bool, False, "", "SUMO's own per-step log on stderr"),
}


def check_supported(config: dict) -> None:
    """The scenario options the SUMO backend does not run; ConfigError naming the key."""
    settings = config["sumo"]
    if settings["scene"] == "sumo":
        for key, what in (("network", "a .net.xml or .nod.xml"), ("routes", "a .rou.xml"), ("av_lc", "a vehicle id")):
            if not settings[key]:
                raise ConfigError(f"sumo.{key}: (empty); sumo.scene 'sumo' needs {what}")
        if config["fault"]["kind"] != "none":
            raise ConfigError("fault.kind: a fault needs the scenario's scene (sumo.scene: 'scenario')")
    if config["fault"]["kind"] == "upstream_joiner":
        raise ConfigError("fault.kind: 'upstream_joiner' needs the on-ramp lane; the sumo backend has two lanes")
    if config["lane_change"]["stage1_leader"] != "obstacle":
        raise ConfigError(
            "lane_change.stage1_leader: 'target_leader' is not physical; on the sumo backend AV_LC follows "
            "the vehicle ahead in its lane (allowed: 'obstacle')"
        )

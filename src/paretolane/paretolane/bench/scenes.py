"""The scenes the RSU benchmarks plan from: lane changers abreast of their gaps in the paper's scenario."""

from __future__ import annotations

import numpy as np
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV_LC, ROLE_OBSTACLE, TARGET_LANE
from vehicle_sim.scenario import build_scene

CHANGER_ID_BASE = 200  # the lane changers' ids (the target lane's are 1..n, the stopped vehicles' from 1000)


CHANGER_SPEED = 20.0  # m/s, AV_LC's in the paper's scenario


CHANGER_AHEAD = 20.0  # m ahead of its gap's follower, as AV_LC in the paper's scenario


def burst_state(config: dict, drivers: dict, changers: int) -> tuple[bytes, list[int], float]:
    """The serialized state, the lane changers' ids (front to back) and t0."""
    from lc_ros import messages

    config = {**config, "target_lane": {**config["target_lane"]}}
    config["target_lane"]["vehicles"] = max(config["target_lane"]["vehicles"], changers + 2)
    scene = build_scene(config, drivers)
    s, p, n = scene.state, scene.params, scene.av_lc  # AV_LC's index: the target lane's count
    gaps = np.arange(1, changers + 1)  # the follower's index of each lane changer's gap
    obstacles = scene.obstacles
    x_changers = s.x[gaps] + CHANGER_AHEAD
    x_obstacles = x_changers[0] + config["lane_change"]["obstacle_distance"] + (s.x[obstacles] - s.x[obstacles[0]])
    ids = np.concatenate([scene.ids[:n], CHANGER_ID_BASE + np.arange(changers), scene.ids[obstacles]])
    lanes = np.concatenate([scene.lanes[:n], np.full(changers + obstacles.size, ORIGIN_LANE)])
    roles = np.concatenate([scene.roles[:n], np.full(changers, ROLE_AV_LC), np.full(obstacles.size, ROLE_OBSTACLE)])
    x = np.concatenate([s.x[:n], x_changers, x_obstacles])
    v = np.concatenate([s.v[:n], np.full(changers, CHANGER_SPEED), np.zeros(obstacles.size)])
    zeros = np.zeros(ids.size)
    a, jerk = np.concatenate([s.a[:n], zeros[n:]]), np.concatenate([s.jerk[:n], zeros[n:]])
    length = np.concatenate([p.length[:n], np.full(changers, p.length[scene.av_lc]), p.length[obstacles]])
    width = np.concatenate([p.width[:n], np.full(changers, p.width[scene.av_lc]), p.width[obstacles]])
    y = np.where(lanes == TARGET_LANE, config["lane_change"]["lane_width"], 0.0)
    columns = messages.state_columns(ids, lanes, roles, x, y, zeros, v, a, jerk, length, width)
    t_ns = messages.ns_from_seconds(s.t)
    return messages.traffic_state_cdr(t_ns, columns), [int(i) for i in ids[n : n + changers]], float(s.t)

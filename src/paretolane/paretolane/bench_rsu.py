"""`paretolane bench rsu`: bursts of simultaneous lane-change requests against one RSU.

The RSU's service (`rsu_planner.service.PlannerService`, what the node runs) in this process,
on one traffic state: the paper's target lane (warmed up, longer) with a lane changer in each
of the first gaps, each 20 m ahead of its follower at 20 m/s, and the stopped vehicles ahead
of the first. A burst of k requests for the same t0 comes before that state (the upstream
vehicle's first); the state comes; the service answers each, in its queue's order, each plan
in the world the plans before it committed. Printed: every answer's status, the queue delay
(from the state's arrival to its plan's start) and plan latency percentiles, and the time to
the burst's last answer. Then the flood case (paretolane.bench_flood) against a real node.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np
from vehicle_sim.road import ORIGIN_LANE, ROLE_AV_LC, ROLE_OBSTACLE, TARGET_LANE
from vehicle_sim.scenario import build_scene, load_scenario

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


def bench_rsu(args: argparse.Namespace) -> int:
    from rsu_planner.plan_message import status_names
    from rsu_planner.service import PlannerService
    from rsu_planner.settings import load_planner_settings, prediction_overrides
    from vehicle_sim.parameters import load_drivers

    from lc_msgs.msg import LaneChangeRequest

    drivers = load_drivers()
    config = load_scenario(overrides=args.overrides)
    settings = load_planner_settings(overrides=prediction_overrides(drivers))
    bursts = sorted(set(args.bursts))
    state, changers, t0 = burst_state(config, drivers, max(bursts))
    names = status_names()
    print(f"one RSU service in this process; state: {len(changers)} lane changers in consecutive gaps at t0 = {t0:g} s")
    print(f"each burst {args.repeats}x, a new service each time (nothing committed from the last)")
    for size in bursts:
        delays, latencies, totals, statuses, asked, answered = [], [], [], Counter(), 0, 0
        for repeat in range(args.repeats):
            service = PlannerService(config, settings, None, lambda _: None)
            for k, vehicle in enumerate(reversed(changers[:size])):  # the upstream one asks first
                request = LaneChangeRequest(request_id=1000 * repeat + k, vehicle_id=vehicle, target_lane=0, t0=t0)
                service.on_request(request)
                asked += 1
            started = time.perf_counter()
            answers = service.on_state(state)
            totals.append(time.perf_counter() - started)
            answered += len(answers)
            statuses.update(names.get(a.plan.status, str(a.plan.status)) for a in answers)
            delays += [a.queue_delay for a in answers]
            latencies += [a.plan_time for a in answers]
        d, lat = np.array(delays) * 1e3, np.array(latencies) * 1e3
        counts = ", ".join(f"{name} {count}" for name, count in sorted(statuses.items()))
        print(
            f"burst {size:2d}: answered {answered}/{asked} ({counts}); "
            f"queue delay p50 {np.percentile(d, 50):.0f} ms, p90 {np.percentile(d, 90):.0f} ms, max {d.max():.0f} ms; "
            f"plan p50 {np.percentile(lat, 50):.0f} ms, p90 {np.percentile(lat, 90):.0f} ms; "
            f"last answer after {np.median(totals):.2f} s median ({min(totals):.2f}-{max(totals):.2f})"
            + (" (target: 10 within 2 s)" if size == 10 else ""),
            flush=True,
        )
    if args.flood:
        from paretolane.bench_flood import flood_case

        return flood_case(config, drivers, args.flood, args.domain_id)
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from paretolane.options import at_least

    parser.add_argument("--bursts", type=_positive_ints, default=[1, 5, 10, 20], help="burst sizes (default 1,5,10,20)")
    parser.add_argument(
        "--repeats", type=at_least(int, 1), default=3, help="runs per burst, a new service each (default 3)"
    )
    parser.add_argument(
        "--flood", type=at_least(int, 0), default=20_000,
        help="requests of the flood case against a real planner node, then one real (0: skip; default 20000)",
    )  # fmt: skip
    parser.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID of the flood case (default: private, leased)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="scenario override (e.g. target_lane.penetration=1.0)")  # fmt: skip


def _positive_ints(text: str) -> list[int]:
    try:
        values = [int(part) for part in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a comma-separated list of integers: {text!r}") from None
    if not values or min(values) < 1 or max(values) > 50:
        raise argparse.ArgumentTypeError(f"burst sizes must be within [1, 50]: {text!r}")
    return values

"""`paretolane bench rsu`: bursts of simultaneous lane-change requests against one RSU.

The RSU's service (`rsu_planner.service.PlannerService`, what the node runs) in this process,
on one traffic state: the paper's target lane (warmed up, longer) with a lane changer in each
of the first gaps, each 20 m ahead of its follower at 20 m/s, and the stopped vehicles ahead
of the first. A burst of k requests for the same t0 comes before that state (the upstream
vehicle's first); the state comes; the service answers each, in its queue's order, each plan
in the world the plans before it committed. Printed: every answer's status, the queue delay
(from the state's arrival to its plan's start) and plan latency percentiles, and the time to
the burst's last answer. Then the flood case (paretolane.bench.flood) against a real node.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np
from vehicle_sim.scenario import load_scenario

from paretolane.bench.scenes import burst_state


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
        from paretolane.bench.flood import flood_case

        return flood_case(config, drivers, args.flood, args.domain_id)
    return 0

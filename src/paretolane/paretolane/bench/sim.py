"""`paretolane bench sim`: simulator steps per second."""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
from vehicle_sim.platoon import Leaders, start_history, step
from vehicle_sim.scalar_platoon import ScalarPlatoon
from vehicle_sim.scenario import load_scenario, scenario_file, warm_up


def bench_sim(args: argparse.Namespace) -> int:
    config = load_scenario(scenario_file("macro"), args.overrides)
    steps = round(config["duration"] / config["dt"]) if args.steps is None else args.steps
    config["lane_change"]["t0"] = 0.0  # only to build the platoon: no warm-up steps
    config["warmup"]["spacing_tolerance"] = config["warmup"]["speed_tolerance"] = float("inf")
    state0, params, _ = warm_up(config)
    n = state0.x.shape[0]
    leader = np.arange(-1, n - 1)
    dt = config["dt"]
    external = np.zeros(n)
    print(f"platoon kernel: {n} vehicles x {steps} steps (dt {dt} s) = {n * steps / 1e6:.1f} M vehicle-steps")
    state = state0.copy()
    history = start_history(state, params, leader, dt)
    start = time.perf_counter()
    leaders = Leaders(leader, params, state.x.shape)  # the topology never changes here
    for k in range(steps):
        state, _ = step(state, params, leaders, history, dt, external)
        if args.progress and k % max(steps // 10, 1) == 0:
            print(f"  step {k}/{steps}", flush=True)
    vectorised = time.perf_counter() - start
    rate = n * steps / vectorised
    print(f"vectorised: {vectorised:.2f} s wall, {rate / 1e6:.2f} M vehicle-steps/s (target >= 2.0)")
    reference_steps = min(steps, args.reference_steps)
    scalar = ScalarPlatoon(state0.x, state0.v, state0.a, params, leader, dt)
    start = time.perf_counter()
    for _ in range(reference_steps):
        scalar.step(external)
    scalar_rate = n * reference_steps / (time.perf_counter() - start)
    print(
        f"scalar reference: {scalar_rate / 1e6:.3f} M vehicle-steps/s over {reference_steps} steps; "
        f"vectorised/scalar = {rate / scalar_rate:.1f}x"
    )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory: {peak:.0f} MiB")
    return 0

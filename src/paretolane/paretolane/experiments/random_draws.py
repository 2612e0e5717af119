"""Randomly drawn scenarios: the distribution of the improvement."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from lc_ros.config_io import ConfigError
from vehicle_sim.plots import pyplot, save_figure

from paretolane.experiments.common import (
    cell_inputs,
    run_cells,
    safety_summary,
    write_csv,
)

DRAWS_SEED = 7  # the random experiment's draws when no seed is given
RANDOM_DRAWS = 40  # scenarios drawn when --n is not given

RANDOM_DISTRIBUTIONS = {  # documented in docs/REPRODUCTION.md
    "lane_change.speed": (16.0, 25.0),  # AV_LC's speed at t0, uniform (m/s)
    "lane_change.distance_to_follower": (10.0, 50.0),  # uniform (m)
    "target_lane.penetration": (0.0, 1.0),  # uniform; order seeded random
    "target_lane.lead_speed": (20.0, 28.0),  # uniform (m/s); initial speed the same
}


def random_experiment(args, inputs, out: Path) -> int:
    """Randomly drawn scenarios: the distribution of the improvement and of infeasible cases."""
    # --seed S seeds the draws as well as NSGA-II; --seed-draws varies the draws alone
    if args.seed_draws is not None and len(args.seed_draws) > 1:
        raise ConfigError(f"--seed-draws: {','.join(map(str, args.seed_draws))}; random takes one seed")
    seed = args.seed_draws[0] if args.seed_draws is not None else args.seed if args.seed is not None else DRAWS_SEED
    rng = np.random.default_rng(seed)
    print(f"[random] draws seeded with {seed}", flush=True)
    count = 4 if args.quick else (args.n or RANDOM_DRAWS)
    cells = []
    for k in range(count):
        draw = {key: float(np.round(rng.uniform(*bounds), 1)) for key, bounds in RANDOM_DISTRIBUTIONS.items()}
        overrides = [f"{key}={value}" for key, value in draw.items()]
        overrides += [
            "target_lane.order=random",
            f"seed={int(rng.integers(2**31 - 1))}",
            f"target_lane.initial_speed={draw['target_lane.lead_speed']}",
        ]
        try:
            cells.append((f"draw {k}", cell_inputs(args, overrides)))
        except ConfigError as error:
            print(f"  draw {k}: rejected ({error})")
    results = run_cells(args, cells)
    improvements = [c["improvement"] for _, c in results if "improvement" in c]
    infeasible = sum(1 for _, c in results if c["status"] == "INFEASIBLE")
    rejected = sum(1 for _, c in results if c["status"] == "REJECTED")  # e.g. AV_LC placed alongside a vehicle
    write_csv(
        out / "random.csv",
        ["draw", "status", "improvement_percent"],
        [[label, c["status"], c.get("improvement", np.nan)] for label, c in results],
    )
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.hist(improvements, bins=20)
    ax.set(
        xlabel="total cost reduction vs leftmost (%)",
        ylabel="scenarios",
        title=f"{len(improvements)} feasible of {len(results)} drawn scenarios",
    )
    save_figure(fig, out / "improvement_histogram.png")
    text = (
        (
            f"# Random scenarios\n\n{len(results)} drawn: {infeasible} without a feasible plan, {rejected} rejected "
            f"by the scenario checks; reduction "
            f"median {np.median(improvements):.2f} %, range {min(improvements):.2f} .. {max(improvements):.2f} %\n"
            if improvements
            else "# Random scenarios\n\nno feasible scenario\n"
        )
        + "\n".join(safety_summary([cell for _, cell in results]))
        + "\n"
    )
    (out / "summary.md").write_text(text)
    print(text)
    return 0

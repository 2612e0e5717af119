"""`experiment mismatch --link`: drawn scenarios and drivers over a late and lossy RSU link.

The subset of `experiment mismatch` the link is run on: its first LINK_DRAWS scenario draws
(--n), the human drivers drawn at spread LINK_SPREAD with coloured noise (the mismatch the RSU
cannot see), each over every link of `experiments.fault_link` and LINK_SEEDS link seeds, plan
once and receding, as `experiment faults --link` runs them (paretolane.offline.v2x_link).
Reported the same way, the realised cost against the same draw on the ideal link.
"""

from __future__ import annotations

from lc_ros.config_io import ConfigError
from mpc_tracker.settings import load_mpc_settings
from rsu_planner.planner import plan
from rsu_planner.settings import prediction_drivers
from rsu_planner.state import planning_state
from vehicle_sim.scenario import WarmupError, as_observed, build_scene

from paretolane.experiments.common import cell_inputs
from paretolane.experiments.executors import run_tasks
from paretolane.experiments.fault_link import HORIZON, LinkRun, budgeted, link_cells, write_link_outputs
from paretolane.experiments.mismatch import NOISE, draw_seeds, scenario_draws, spread_overrides

LINK_DRAWS, QUICK_LINK_DRAWS = 10, 2
LINK_SPREAD = 1.0  # the drivers' spread multiplier (experiments.mismatch.DRIVER_SPREADS)
LINK_SEEDS, QUICK_LINK_SEEDS = (1, 2, 3), (1,)


def mismatch_link_case(task: dict) -> dict:
    """One drawn scenario over one link and seed, both arms: a row each (none: it could not be drawn)."""
    channel, config, drivers = task["channel"], task["scenario"], task["drivers"]
    settings = budgeted(task["planner"], channel, config["dt"])
    try:
        scene = build_scene(config, drivers)
    except (ConfigError, WarmupError):
        return {"rows": []}
    state = planning_state(scene, config, settings)
    result = plan(state, settings)
    observed = as_observed(scene, prediction_drivers(settings))  # the cost's desired speeds: the RSU's
    desired = {int(v): float(observed.params.desired_speed[j]) for j, v in enumerate(scene.ids)}
    run = LinkRun(config, drivers, settings, task["planner"]["replan"]["latency"], task["mpc"], desired)
    t_end = state.t0 + state.steps * state.dt + HORIZON
    return {"rows": run.rows(task["draw"], scene, state, result, t_end, None, channel, task["seed"])}


def mismatch_link(args, inputs, out) -> int:
    draws = scenario_draws(draw_seeds(args)[0], QUICK_LINK_DRAWS if args.quick else (args.n or LINK_DRAWS))
    cells, seeds = link_cells(args.quick, args.channels), QUICK_LINK_SEEDS if args.quick else LINK_SEEDS
    mpc, tasks = load_mpc_settings(), []
    for k, scenario in enumerate(draws):
        try:
            cell = cell_inputs(args, scenario + spread_overrides(inputs.drivers, LINK_SPREAD) + NOISE)
        except ConfigError:
            continue
        base = {"scenario": cell.scenario, "drivers": cell.drivers, "planner": cell.planner, "mpc": mpc}
        for channel in cells:
            for seed in seeds if channel.jitter or channel.loss else seeds[:1]:
                draw = f"draw{k:03d}"
                tasks.append({**base, "draw": draw, "channel": channel, "seed": seed,
                              "id": f"{draw}, {channel.label()}, seed {seed}"})  # fmt: skip
    results = run_tasks(mismatch_link_case, tasks, args.executor, args.jobs, args.address)
    rows = [row for result in results for row in result["rows"]]
    intro = (
        f"{len(draws)} scenario draws (seed {draw_seeds(args)[0]}), human drivers at spread {LINK_SPREAD:g} with "
        f"noise; link seeds {list(seeds)} per link that draws; as `experiment faults --link` otherwise."
    )
    return write_link_outputs(out, rows, cells, "Drawn scenarios and drivers over a late and lossy RSU link", intro)

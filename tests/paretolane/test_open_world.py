"""Open world: drawn and noisy drivers, the RSU's own prediction model, surrogate safety
measures, and the mismatch campaign on either executor."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from paretolane.recording.runlog import RunLog
from rsu_planner.planner import plan
from rsu_planner.settings import PREDICTION_SCHEMA, load_planner_settings
from rsu_planner.state import planning_state
from scipy.stats import truncnorm
from vehicle_sim.driver_draws import class_values, draw, nominal
from vehicle_sim.metrics.safety import collision_pairs, surrogate_measures
from vehicle_sim.noise import AccelerationNoise
from vehicle_sim.parameters import AV, EXTERNAL, HV, driver_params, load_drivers, nominal_drivers
from vehicle_sim.platoon import PlatoonState, start_history, step
from vehicle_sim.scalar_platoon import ScalarPlatoon
from vehicle_sim.scenario import build_scene, load_scenario

REACTION = "hv.reaction_time={dist: normal, mean: 1.0, sd: 0.3, min: 0.6, max: 1.8}"


@pytest.mark.parametrize(
    "override, message",
    [
        ("hv.reaction_time={dist: gamma, mean: 1}", "hv.reaction_time.dist: 'gamma' not allowed"),
        ("hv.reaction_time={dist: normal, mean: 1, sd: -0.1}", "hv.reaction_time.sd: -0.1 is negative"),
        ("hv.reaction_time={dist: normal, mean: 1, sd: 0.1, min: 1.5, max: 0.7}", "min 1.5 > max 0.7"),
        ("hv.reaction_time={dist: uniform, low: 0.5, high: 7}", "hv.reaction_time.high: 7 would draw out of"),
        ("hv.reaction_time={dist: normal, mean: 1}", "hv.reaction_time.sd: missing"),
        ("hv.length={dist: normal, mean: 5, sd: 1}", "hv.length: expected float"),
    ],
)
def test_bad_distributions_name_the_key(override, message):
    with pytest.raises(ConfigError, match=message.replace(".", r"\.").replace("(", r"\(")):
        load_drivers(overrides=[override])


def test_bad_distribution_on_the_command_line_exits_2(tmp_path):
    done = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "plan", "--set", "hv.reaction_time={dist: normal, mean: 1, sd: -1}"],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "hv.reaction_time.sd" in done.stderr


def test_truncated_normal_draws_match_scipy_and_stay_in_bounds():
    spec = load_drivers(overrides=[REACTION])["hv"]["reaction_time"]
    values = class_values(spec, 3, "hv", 4, np.arange(1, 20001))
    assert values.min() >= 0.6 and values.max() <= 1.8
    a, b = (0.6 - 1.0) / 0.3, (1.8 - 1.0) / 0.3
    expected = truncnorm(a, b, loc=1.0, scale=0.3)
    assert values.mean() == pytest.approx(expected.mean(), abs=0.01)
    assert values.std() == pytest.approx(expected.std(), abs=0.01)
    assert nominal(spec) == 1.0
    uniform = {"dist": "uniform", "low": 2.0, "high": 4.0, "min": 2.0, "max": 4.0}
    assert draw(uniform, np.array([0.0, 0.5, 0.999])).tolist() == pytest.approx([2.0, 3.0, 3.998])


def test_draws_are_per_vehicle_number_and_seeded():
    drivers = load_drivers(overrides=[REACTION])
    models = np.array([HV] * 6)
    whole = driver_params(models, drivers, numbers=np.arange(1, 7), seed=5)
    part = driver_params(models[:3], drivers, numbers=np.array([6, 2, 4]), seed=5)
    assert part.reaction_time.tolist() == whole.reaction_time[[5, 1, 3]].tolist()  # whichever subset is built
    other = driver_params(models, drivers, numbers=np.arange(1, 7), seed=6)
    assert not np.array_equal(other.reaction_time, whole.reaction_time)
    nominal_only = driver_params(models, drivers)  # no numbers: the nominal value
    assert nominal_only.reaction_time.tolist() == [1.0] * 6
    assert len(set(whole.reaction_time.tolist())) == 6


def test_fixed_drivers_give_todays_scene_bit_for_bit():
    """Numbers (today's drivers.yaml) and a zero-spread distribution give the same scene."""
    config = load_scenario()
    today = build_scene(config)
    zero = build_scene(config, load_drivers(overrides=["hv.reaction_time={dist: normal, mean: 1.0, sd: 0}"]))
    assert np.array_equal(today.state.x, zero.state.x) and np.array_equal(today.state.v, zero.state.v)


def test_ar1_noise_has_its_sd_and_correlation():
    noise = AccelerationNoise(np.full(4000, 0.2), np.full(4000, 1.4), 0.1, seed=2)
    samples, previous = [], []
    for _ in range(400):
        previous.append(noise.value.copy())
        noise.advance()
        samples.append(noise.value.copy())
    late = np.array(samples[200:]).ravel()  # from 0 at t0; stationary after a few correlation times
    assert late.std() == pytest.approx(0.2, rel=0.03)
    x, y = np.array(previous[200:]).ravel(), np.array(samples[200:]).ravel()
    assert np.corrcoef(x, y)[0, 1] == pytest.approx(np.exp(-0.1 / 1.4), abs=0.01)


def test_compiled_step_equals_scalar_reference_with_a_noise_sequence():
    drivers = load_drivers(overrides=["hv.reaction_time=0.75", "av.model=acc"])
    models = np.array([EXTERNAL, HV, AV, HV, AV, HV])
    params = driver_params(models, drivers)
    n = len(models)
    state = PlatoonState(0.0, -40.0 * np.arange(n), np.full(n, 24.0), np.zeros(n), np.zeros(n))
    leader = np.arange(-1, n - 1)
    reference = ScalarPlatoon(state.x, state.v, state.a, params, leader, 0.1)
    history = start_history(state, params, leader, 0.1)
    rng = np.random.default_rng(0)
    for _ in range(300):
        added = np.concatenate([[0.0], 0.5 * rng.standard_normal(n - 1)])  # column 0: the leader's own
        state, _ = step(state, params, leader, history, 0.1, added)
        reference.step(added)
    for name in ("x", "v", "a", "jerk"):
        assert np.allclose(getattr(state, name), getattr(reference, name), rtol=0, atol=1e-9), name


def test_noisy_standing_traffic_never_reverses():
    drivers = load_drivers(overrides=["hv.noise_sigma=1.5"])
    models = np.array([EXTERNAL, HV, HV, HV])
    params = driver_params(models, drivers)
    state = PlatoonState(0.0, -12.0 * np.arange(4), np.zeros(4), np.zeros(4), np.zeros(4))
    leader = np.arange(-1, 3)
    history = start_history(state, params, leader, 0.1)
    noise = AccelerationNoise(params.noise_sigma, params.noise_correlation_time, 0.1, seed=1)
    x0 = state.x.copy()
    for _ in range(600):
        state, _ = step(state, params, leader, history, 0.1, noise.value * (models != EXTERNAL))
        noise.advance()
        assert np.all(state.v >= 0)
    assert np.all(state.x >= x0 - 1e-9)


def test_planner_predicts_with_its_own_model_not_the_drawn_drivers():
    """A scene with drawn human drivers is planned exactly as its nominal twin: the RSU
    observes the state, not the drivers."""
    config = load_scenario()
    drawn = build_scene(config, load_drivers(overrides=[REACTION, "hv.max_accel={dist: normal, mean: 5, sd: 1}"]))
    assert len(set(drawn.params.reaction_time[drawn.params.model == HV].tolist())) > 3
    settings = load_planner_settings(overrides=["solver.population=12", "solver.generations=3"])
    twin = replace(drawn, params=driver_params(drawn.params.model.copy(), nominal_drivers(load_drivers())))
    twin.params.model = drawn.params.model
    twin.params.length, twin.params.width = drawn.params.length, drawn.params.width
    a, b = planning_state(drawn, config, settings), planning_state(twin, config, settings)
    humans = a.follower_params.model == HV
    assert humans.any() and np.all(a.follower_params.reaction_time[humans] == 1.0)  # the nominal tau
    assert np.array_equal(a.follower_params.kernel_table, b.follower_params.kernel_table)
    assert np.array_equal(plan(a, settings).front_objectives, plan(b, settings).front_objectives)
    # a different assumption changes the prediction
    slower = load_planner_settings(overrides=["prediction.hv.reaction_time=1.6", "solver.population=12"])
    c = planning_state(drawn, config, slower)
    assert not np.array_equal(c.follower_params.kernel_table, a.follower_params.kernel_table)


def test_prediction_defaults_are_the_nominal_drivers():
    predicted = load_planner_settings()["prediction"]
    nominal = nominal_drivers(load_drivers())
    for kind, keys in PREDICTION_SCHEMA.items():
        for key in keys:
            assert predicted[kind][key] == nominal[kind][key], f"prediction.{kind}.{key}"


def _two_car_log(x_follower, x_leader, v_follower, v_leader, y_follower=None) -> RunLog:
    k = len(x_follower)
    t = 300.0 + 0.1 * np.arange(k)
    y = np.zeros((k, 2)) if y_follower is None else np.column_stack([y_follower, np.zeros(k)])
    return RunLog(
        t=t,
        wall=t,
        ids=np.array([5, 0]),
        roles=np.array([0, 2]),  # an HV behind AV_LC
        lanes=np.zeros((k, 2), dtype=int),
        x_front=np.column_stack([x_follower, x_leader]),
        y_front=y,
        heading=np.zeros((k, 2)),
        v=np.column_stack([v_follower, v_leader]),
        a=np.zeros((k, 2)),
        jerk=np.zeros((k, 2)),
        length=np.array([5.0, 5.0]),
        width=np.array([2.0, 2.0]),
    )


def test_ttc_and_drac_hand_computed():
    # net gap 100 - 5 - 0 = 95 m closing at 30 - 20 = 10 m/s: TTC 9.5 s, DRAC 100 / 190
    log = _two_car_log([0.0, 3.0], [100.0, 102.0], [30.0, 30.0], [20.0, 20.0])
    m = surrogate_measures(log, 300.0)
    assert m["min_ttc_s"] == pytest.approx(9.4)  # the second row: gap 102 - 5 - 3 = 94 m
    assert m["min_ttc_pair"] == [5, 0]
    assert m["max_drac_m_s2"] == pytest.approx(100.0 / (2 * 94.0))
    assert m["min_net_gap_m"] == pytest.approx(94.0)
    apart = _two_car_log([0.0, 3.0], [100.0, 102.0], [30.0, 30.0], [20.0, 20.0], y_follower=[3.5, 3.5])
    assert surrogate_measures(apart, 300.0)["min_ttc_s"] is None  # different lanes: no pair


def test_pet_of_a_cut_in_hand_computed():
    """AV_LC (id 0) reaches into the target lane at row 2 (|1.6 - 3.5| < 2 m) with its rear at
    51 - 5 = 46 m; the follower (x = 38 + 2 k) reaches 46 m at row 4: PET 0.2 s."""
    k = 10
    log = _two_car_log(38.0 + 2.0 * np.arange(k), 50.0 + 0.5 * np.arange(k), np.full(k, 20.0), np.full(k, 5.0))
    log.y_front[:, 0] = 3.5  # the follower on the target lane
    log.y_front[:, 1] = [0.0, 0.5, 1.6, 2.5, 3.5, 3.5, 3.5, 3.5, 3.5, 3.5]  # AV_LC changing lanes
    log.lanes[:, 0] = 0
    log.roles = np.array([0, 2])
    m = surrogate_measures(log, 300.0)
    assert m["pet_s"] == pytest.approx(0.2)


def _campaign_args(**extra) -> argparse.Namespace:
    args = dict(quick=True, n=None, seed=None, seed_draws=None, mode="realistic", scenario=None, macro=False)
    args.update(drivers=None, planner=None, jobs=1, executor="pool", address=None)
    args["overrides"] = ["solver.population=12", "solver.generations=3"]
    args.update(extra)
    return argparse.Namespace(**args)


def test_zero_spread_without_noise_plans_as_perfect_prediction():
    """Spread 0 is today's drivers: the case's plan is the plan of the same scenario with the
    shipped drivers.yaml (and the noise, which acts only from t0, changes nothing before it)."""
    from paretolane.config.inputs import inputs_from_args
    from paretolane.experiments.mismatch import case_tasks, run_case

    args = _campaign_args()
    tasks = case_tasks(args, inputs_from_args(args))
    task = next(t for t in tasks if t["spread"] == 0 and "rejected" not in t and t["draw"] == 0)
    quiet, noisy = run_case(task)
    assert not quiet["noise"] and noisy["noise"]
    config, settings = task["scenario"], task["planner"]
    reference = plan(planning_state(build_scene(config, load_drivers()), config, settings), settings)
    assert quiet["front"] == noisy["front"] == reference.front_objectives.tolist()
    assert quiet["selected"]["realised"] != noisy["selected"]["realised"]  # the noise did act after t0


@pytest.mark.slow
def test_campaign_same_on_pool_jobs_and_local_ray():
    from paretolane.config.inputs import inputs_from_args
    from paretolane.experiments.executors import run_tasks
    from paretolane.experiments.mismatch import case_tasks, run_case

    args = _campaign_args()
    tasks = case_tasks(args, inputs_from_args(args))[:3]
    before = child_pids()
    serial = run_tasks(run_case, tasks, "pool", 1)
    pooled = run_tasks(run_case, tasks, "pool", 2)
    on_ray = run_tasks(run_case, tasks, "ray", 2)  # a private Ray on loopback, 2 CPUs
    assert json.dumps(serial) == json.dumps(pooled) == json.dumps(on_ray)
    assert child_pids() == before  # the pool's workers and Ray's processes are gone


def child_pids() -> set[str]:
    """PIDs of this process's children, from /proc."""
    from pathlib import Path

    return {pid for task in Path("/proc/self/task").iterdir() for pid in (task / "children").read_text().split()}


@pytest.mark.slow
def test_mismatch_quick_writes_outputs_and_resumes(tmp_path):
    command = [sys.executable, "-m", "paretolane.cli", "experiment", "mismatch", "--quick", "--out", str(tmp_path)]
    first = subprocess.run([*command, "--jobs", "2"], capture_output=True, text=True, timeout=300)
    assert first.returncode == 0, first.stderr
    out = tmp_path / "mismatch"
    for name in ("cases.csv", "settings.csv", "summary.md", "ttc_cdf.png", "degradation.png", "metadata.json"):
        assert (out / name).stat().st_size > 0, name
    rows = (out / "cases.csv").read_text().splitlines()
    assert len(rows) == 1 + 12
    again = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0 and "12 cases (12 already in" in again.stdout
    assert (out / "cases.csv").read_text().splitlines() == rows
    # a case file cut short (what a kill during a plain write left) is said in one line and run again
    cases = sorted((out / "cases").glob("*.json"))
    cases[0].write_text(cases[0].read_text()[:40])
    mended = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert mended.returncode == 0 and "unreadable (JSONDecodeError); its cases run again" in mended.stdout
    assert "12 cases (10 already in" in mended.stdout and "Traceback" not in mended.stderr
    assert (out / "cases.csv").read_text().splitlines() == rows
    # SIGKILL mid-campaign: every case that had ended is kept, the rerun computes only the rest
    killed = tmp_path / "killed"
    running = subprocess.Popen([*command[:-1], str(killed)], stdout=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 240
        while len(list((killed / "mismatch" / "cases").glob("*.json"))) < 2 and time.monotonic() < deadline:
            time.sleep(0.2)
    finally:
        os.killpg(running.pid, signal.SIGKILL)
        running.wait()
    kept = len(list((killed / "mismatch" / "cases").glob("*.json")))
    assert 2 <= kept < 6 and not list((killed / "mismatch" / "cases").glob("*.partial"))
    resumed = subprocess.run([*command[:-1], str(killed)], capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0 and f"12 cases ({2 * kept} already in" in resumed.stdout
    assert (killed / "mismatch" / "cases.csv").read_text().splitlines() == rows


def test_an_unreachable_ray_address_is_one_line_and_exit_2(tmp_path):
    command = ["experiment", "mismatch", "--quick", "--out", str(tmp_path), "--executor", "ray"]
    done = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", *command, "--address", "127.0.0.1:1"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        "paretolane experiment: --address 127.0.0.1:1: no Ray head answers there (Connection refused)"
    ]


def _fails_first(task: dict) -> dict:
    """A campaign case for the executor test: marks that it ran; the first one fails."""
    import time
    from pathlib import Path

    Path(task["folder"], f"{task['k']}.ran").touch()
    if task["k"] == 0:
        raise ValueError("a bug in case 0")
    time.sleep(0.2)
    return {"k": task["k"]}


def test_a_failing_case_stops_the_pool_at_once(tmp_path):
    """The case's error surfaces, and the queued cases are cancelled, not all run first."""
    from paretolane.experiments.executors import run_tasks

    tasks = [{"k": k, "folder": str(tmp_path)} for k in range(40)]
    with pytest.raises(ValueError, match="a bug in case 0"):
        run_tasks(_fails_first, tasks, "pool", 2)
    ran = len(list(tmp_path.glob("*.ran")))
    assert ran < 10  # two workers: case 0 and the few begun before it failed


@pytest.mark.slow
def test_the_active_plan_held_to_its_own_prediction_raises_no_false_alarm():
    """Spread 0 without noise: the world drives as predicted. Held to the RSS rule itself the
    monitor gives up draw 20's plan (it aborts: closer than the rule asks, as planned);
    held to the plan's own predicted margin (the default) it keeps it; neither collides (by
    lane occupancy the smallest net gap is -0.17 m: two vehicles alongside while one straddles
    the line, their bodies apart)."""
    from mpc_tracker.settings import load_mpc_settings
    from paretolane.config.inputs import inputs_from_args
    from paretolane.experiments.mismatch import REPLAN_INTERVAL, case_tasks
    from paretolane.offline.closed_loop import receding_run

    args = _campaign_args(quick=False, n=21, overrides=[])  # the campaign's first 21 draws
    task = next(t for t in case_tasks(args, inputs_from_args(args)) if t["spread"] == 0 and t["draw"] == 20)
    config, drivers, settings = task["scenario"], task["drivers"], task["planner"]
    scene = build_scene(config, drivers)
    scene = replace(scene, params=scene.params.subset(slice(None)))
    scene.params.noise_sigma = np.zeros_like(scene.params.noise_sigma)
    state = planning_state(scene, config, settings)
    first = plan(state, settings)
    t_end = state.t0 + state.steps * state.dt
    actions = {}
    for against in ("rule", "plan"):
        receding = {
            **settings,
            "replan": {**settings["replan"], "interval": REPLAN_INTERVAL},
            "safety_check": {**settings["safety_check"], "active_against": against},
        }
        log, planner = receding_run(scene, config, receding, load_mpc_settings(), t_end, None, first)
        actions[against] = [d.action for d in planner.log]
        assert collision_pairs(log) == []
    assert {"cancel", "abort"} & set(actions["rule"])  # a false alarm: the world drove as predicted
    assert not {"cancel", "abort", "brake"} & set(actions["plan"])


def test_several_draw_seeds_pool_their_cases_with_intervals():
    """--seed-draws 11,12: each draw's tasks under its own ids and scenarios; the pooled rows count
    every planned case of both, with Wilson's interval and each draw's own rate."""
    from paretolane.config.inputs import inputs_from_args
    from paretolane.experiments.intervals import wilson
    from paretolane.experiments.mismatch import ARMS, case_tasks, draw_seeds, seed_rows

    args = _campaign_args(seed_draws=(11, 12))
    assert draw_seeds(args) == (11, 12) and draw_seeds(_campaign_args()) == (11,)
    inputs = inputs_from_args(args)
    first, second = case_tasks(args, inputs, 11, "seed11-"), case_tasks(args, inputs, 12, "seed12-")
    assert first[0]["id"].startswith("seed11-") and first[0]["seed"] == 11 and second[0]["seed"] == 12
    assert first[0]["scenario"] != second[0]["scenario"]  # other draws
    assert case_tasks(args, inputs, 11)[0]["id"] == "spread0-draw000"  # one seed: the ids as before

    def case(seed: int, collided: bool) -> dict:
        arm = {"collisions": int(collided), "min_ttc_s": 2.0, "realised": 1.0, "guard_steps": int(collided)}
        return {"spread": 0.0, "noise": False, "seed": seed, **{name: dict(arm) for name in ARMS}}

    results = [case(11, k < 1) for k in range(4)] + [case(12, k < 3) for k in range(6)]  # 1 / 4 and 3 / 6
    row = next(r for r in seed_rows(results, (11, 12)) if r["arm"] == "receding")
    assert row["planned"] == 10 and row["collision_rate"] == pytest.approx(0.4)
    assert (row["collision_low"], row["collision_high"]) == wilson(4, 10)
    assert row["seed11_collision_rate"] == 0.25 and row["seed12_collision_rate"] == 0.5
    assert row["ttc_p5_s"] == row["ttc_p5_low"] == row["ttc_p5_high"] == 2.0 and row["guard_rate"] == 0.4

"""The receding-horizon RSU: replans from mid-manoeuvre, the RSS check, the closed loop, faults."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from mpc_tracker.settings import load_mpc_settings
from paretolane.experiments.fault_case import fault_case
from paretolane.experiments.faults import FAULTS, run_fault
from paretolane.offline.closed_loop import receding_run
from rsu_planner.evaluation import evaluate, predict_followers
from rsu_planner.planner import STATUS_OK, plan
from rsu_planner.quintic import evaluate as polyval
from rsu_planner.receding import EXECUTE, PREPARE, RecedingPlanner, abort_motion
from rsu_planner.safety_check import RssParams, check_gaps, required_gap, rss_distance
from rsu_planner.scalar_reference import evaluate_scalar
from rsu_planner.settings import load_planner_settings, prediction_overrides
from rsu_planner.state import planning_state, predict_scene
from rsu_planner.trajectory import lane_change_motion
from vehicle_sim.faults import JOINER_ID
from vehicle_sim.metrics.safety import run_safety
from vehicle_sim.parameters import load_drivers
from vehicle_sim.road import RAMP_LANE, TARGET_LANE
from vehicle_sim.run import run_scene
from vehicle_sim.scenario import build_scene, load_scenario

DRIVERS = load_drivers()
SETTINGS = load_planner_settings(overrides=prediction_overrides(DRIVERS))
CONFIG = load_scenario()
RSS = RssParams(0.5, 0.2, 4.0, 6.0, 2.0, 0.1, 2.0)


@pytest.fixture(scope="module")
def scene():
    return build_scene(CONFIG, DRIVERS)


@pytest.fixture(scope="module")
def state(scene):
    return planning_state(scene, CONFIG, SETTINGS)


def test_rss_distance_hand_computed():
    # rear 20 m/s, front 15 m/s: 20 * 0.7 + 400 / 8 - 225 / 12 = 14 + 50 - 18.75
    assert rss_distance(15.0, 20.0, RSS) == pytest.approx(45.25)
    # the floor: 2 m + 0.1 s * 20 m/s = 4 m beats a negative RSS distance (front much faster)
    assert required_gap(30.0, 5.0, RSS) == pytest.approx(max(5 * 0.7 + 25 / 8 - 900 / 12, 2.0 + 0.1 * 30))
    follower = (np.array([0.0]), np.array([20.0]), 5.0)  # front bumper 0 m, 20 m/s
    # AV_LC (15 m/s, 5 m long) with its rear 40 m ahead of the follower's front: 40 < 45.25
    unsafe = check_gaps(3.5, 45.0, 15.0, 5.0, {"follower": follower}, 3.5, RSS)
    assert not unsafe.safe and unsafe.margin == pytest.approx(40.0 - 45.25) and "follower" in unsafe.reason
    assert check_gaps(3.5, 51.0, 15.0, 5.0, {"follower": follower}, 3.5, RSS).safe
    # laterally farther than lateral_distance_max: not checked
    assert check_gaps(0.0, 45.0, 15.0, 5.0, {"follower": follower}, 3.5, RSS).margin == np.inf
    # a floor below 0 tolerates what a plan was made with: -5.25 m passes -6, fails -5 by 0.25 m
    assert check_gaps(3.5, 45.0, 15.0, 5.0, {"follower": follower}, 3.5, RSS, floor=-6.0).safe
    held = check_gaps(3.5, 45.0, 15.0, 5.0, {"follower": follower}, 3.5, RSS, floor=np.array([-5.0]))
    assert not held.safe and held.margin == pytest.approx(-0.25) and "worse than the plan was made with" in held.reason


def test_fixed_wait_replan_keeps_it_and_warm_start_is_used(state):
    settings = {**SETTINGS, "decisions": {**SETTINGS["decisions"], "wait": [0.0, 0.0]}}
    cold = plan(state, settings)
    assert cold.status == STATUS_OK and np.all(cold.front_decisions[:, 0] == 0.0)
    warm = plan(state, settings, initial=cold.population, generations=1)
    assert warm.evaluations < cold.evaluations
    # one generation from the finished population is at least as good as that population's front
    best_cold = min(c.sum() for c in cold.front_objectives)
    assert min(c.sum() for c in warm.front_objectives) <= best_cold + 1e-12


def test_warm_start_keeps_the_end_of_every_started_member(scene, state):
    """Moved to a replan during the lane change, a member of the last population whose lane
    change has started ends where and when it did (to the 0.1 grid), from AV_LC's state now."""
    settings = {**SETTINGS, "replan": {**SETTINGS["replan"], "interval": 0.5, "fresh_share": 0.0}}
    planner = RecedingPlanner(CONFIG, settings)
    planner.start(scene)
    _, later = receding_run(scene, CONFIG, settings, load_mpc_settings(), state.t0 + 0.6)
    now, now_settings = later.log[1].planned_from  # the state a replan at t0 + 0.5 plans from
    assert now.t0 == pytest.approx(state.t0 + 0.5) and now.stage1.x[0] != state.stage1.x[0]
    before, moved = planner.population, planner.warm_start(now, True, now_settings)
    planned, replanned = lane_change_motion(state, before), lane_change_motion(now, moved)
    bounds = now_settings["decisions"]
    kept = (before[:, 0] + before[:, 1] - 0.5 >= bounds["duration"][0]) & (np.abs(moved[:, 3]) < 15.0)
    assert before[:, 0].max() <= 0.5 and kept.sum() >= 20  # (the paper's plans start at t0)
    end = planned.x_start + planned.distance
    assert np.all(np.abs((replanned.x_start + replanned.distance - end)[kept]) <= 0.05 + 1e-9)
    assert np.allclose((moved[:, 1] + 0.5)[kept], (before[:, 0] + before[:, 1])[kept])
    assert np.allclose(moved[:, 2], before[:, 2]) and np.all(moved[:, 0] == 0.0)


def test_replan_mid_manoeuvre_starts_from_the_current_state(state):
    lateral = np.array([1.2, 0.6, -0.3])  # y, y', y'' mid-manoeuvre
    mid = replace(state, lateral=lateral)
    decisions = np.array([[0.0, 3.0, 24.0, 2.0], [0.0, 4.5, 20.0, -3.0]])
    m = lane_change_motion(mid, decisions)
    s1 = mid.stage1
    assert np.allclose(m.y[:, 0], 1.2) and np.allclose(m.vy[:, 0], 0.6) and np.allclose(m.ay[:, 0], -0.3)
    assert np.allclose(m.x[:, 0], s1.x[0]) and np.allclose(m.vx[:, 0], s1.v[0]) and np.allclose(m.ax[:, 0], s1.a[0])
    k_end = m.k_end
    assert np.allclose(m.y[np.arange(2), k_end], mid.lane_width) and np.allclose(m.vy[np.arange(2), k_end], 0.0)
    # the scalar reference agrees from a mid-manoeuvre start too
    batch = evaluate(mid, decisions, SETTINGS)
    for row, decision in enumerate(decisions):
        j_lc, j_tf, g = evaluate_scalar(mid, decision, SETTINGS)
        assert j_lc == pytest.approx(batch.objectives[row, 0], rel=1e-12, abs=1e-9)
        assert j_tf == pytest.approx(batch.objectives[row, 1], rel=1e-12, abs=1e-9)
        assert np.allclose(g, batch.constraints[row], atol=1e-9)


def test_stage1_replan_is_continuous_at_the_switch(state):
    m = lane_change_motion(state, np.array([[1.3, 4.0, 26.0, 0.0]]))
    k = int(m.k_start[0])
    # the quintic starts where IDM's stage 1 is at t_start, in position, speed and acceleration
    assert m.x[0, k] == state.stage1.x[k] and m.vx[0, k] == state.stage1.v[k] and m.ax[0, k] == state.stage1.a[k]


def test_active_plan_judged_as_planned_not_refitted(scene, state):
    planner = RecedingPlanner(CONFIG, SETTINGS)
    first = planner.start(scene)
    active = first.plan
    later = planning_state(scene, CONFIG, planner.phase_settings(True, 0.0))
    later = replace(later, t0=active.t_start + 1.0)  # as if observed 1 s into the lane change
    own = planner.active_state(later)
    continued = lane_change_motion(own, planner.continued_decisions(own)[None, :])
    tau = 1.0 + later.dt * np.arange(20)
    # the rest of the active quintic is the continued one, in both axes
    assert np.allclose(continued.x[0, :20], polyval(active.x_coeffs, tau), atol=1e-6)
    assert np.allclose(continued.y[0, :20], polyval(active.y_coeffs, tau), atol=1e-9)


def test_abort_motion_returns_to_the_lane_centre(state):
    returning = replace(state, lateral=np.array([1.0, 0.8, 0.0]), target_y=0.0)
    m = abort_motion(returning, 3.0)
    k = round(3.0 / state.dt)
    assert m.y[0, 0] == pytest.approx(1.0) and m.vy[0, 0] == pytest.approx(0.8)
    assert m.y[0, k] == pytest.approx(0.0, abs=1e-12) and np.all(m.y[0, k:] == 0.0)
    assert np.array_equal(m.x[0], state.stage1.x)  # longitudinally IDM behind its own leader
    # under the lateral-overlap rule a return that never reaches the offset never cuts in: the
    # first follower keeps following the vehicle ahead of the gap to the horizon's end
    overlap = replace(returning, insertion_rule="lateral_overlap")
    assert np.abs(m.y).max() < overlap.insertion_offset
    followers = predict_followers(overlap, m)
    assert followers.k_insert[0] == state.steps + 1
    assert np.array_equal(followers.leader_x[0], state.leader.x)
    assert np.array_equal(followers.leader_v[0], state.leader.v)


def test_nominal_receding_run_keeps_the_plan_and_does_not_collide(scene):
    settings = {**SETTINGS, "replan": {**SETTINGS["replan"], "interval": 0.5}}
    log, planner = receding_run(scene, CONFIG, settings, load_mpc_settings(), scene.state.t + 12.0)
    actions = [d.action for d in planner.log]
    assert actions[0] == "plan" and planner.switches == 0 and "cancel" not in actions and "abort" not in actions
    assert [d.phase for d in planner.log[:2]] == [PREPARE, EXECUTE]
    # replans stop when AV_LC has arrived and follows on IDM in the target lane
    assert planner.log[-1].t < planner.active.t_end <= planner.log[-1].t + 0.5
    assert log.y_front[-1, log.column(0)] == CONFIG["lane_change"]["lane_width"]
    assert log.a.min() >= -3.0 and np.nanmin(log.v) >= 0.0  # the nominal run brakes at most -2.79 m/s^2
    # same inputs, same decisions (deterministic)
    _, again = receding_run(scene, CONFIG, settings, load_mpc_settings(), scene.state.t + 12.0)
    assert [(d.t, d.action, d.plan.revision) for d in again.log] == [
        (d.t, d.action, d.plan.revision) for d in planner.log
    ]


def test_leader_braking_fault_collides_only_without_the_onboard_layer():
    without = load_mpc_settings(overrides=["guard.enabled=false"])
    rows = {row[1]: row for row in run_fault("leader_brakes", CONFIG, DRIVERS, SETTINGS, without)}
    assert set(rows) == {"plan_once", "plan_once_follow", "receding"}
    assert rows["plan_once"][2] > 0  # holding v_end into a braking vehicle, nothing on board to stop it
    assert rows["plan_once_follow"][2] == 0
    rows = {row[1]: row for row in run_fault("leader_brakes", CONFIG, DRIVERS, SETTINGS, load_mpc_settings())}
    assert rows["plan_once"][2] == rows["plan_once_follow"][2] == rows["receding"][2] == 0
    assert sorted(FAULTS) == [
        "aggressive_follower", "leader_brakes", "origin_leader_brakes", "stopped_ahead", "upstream_joiner",
    ]  # fmt: skip


def test_upstream_joiner_enters_the_next_replan_and_is_not_braked_for():
    """A vehicle on the ramp at t0 (not in the first plan's state) joins behind vehicle 11 at
    35 m/s; the next replan predicts it, and its braking that no plan causes is not held against
    the plan (before, every candidate was infeasible and AV_LC braked in the target lane)."""
    config, scene, state, result, t_end, arm = fault_case("upstream_joiner", CONFIG, DRIVERS, SETTINGS)
    fault, t_join = config["fault"], scene.state.t + config["fault"]["join_after"]
    assert JOINER_ID not in state.follower_ids and result.status == STATUS_OK
    receding = {**SETTINGS, "replan": {**SETTINGS["replan"], "interval": 0.5}}
    log, planner = receding_run(scene, config, receding, load_mpc_settings(), t_end, arm)
    j, f = log.column(JOINER_ID), log.column(11)
    joined = log.t > t_join + 1e-9  # it follows from the step that starts at t_join
    assert np.all(log.lanes[~joined, j] == RAMP_LANE) and np.all(log.lanes[joined, j] == TARGET_LANE)
    assert np.all(log.y_front[~joined, j] == 2 * CONFIG["lane_change"]["lane_width"])
    k = int(np.flatnonzero(joined)[0]) - 1  # at t_join: `join_gap` behind vehicle 11, less 11's braking
    net_gap = log.x_front[k, f] - log.length[f] - log.x_front[k, j]
    assert log.t[k] == pytest.approx(t_join) and fault["join_gap"] - 5.0 < net_gap < fault["join_gap"]
    assert np.all(log.v[: k + 1, j] == fault["join_speed"]) and np.all(np.diff(log.x_front[:, j]) > 0)
    seen = [(d.t, d.planned_from[0]) for d in planner.log if d.planned_from is not None]  # every plan's state
    before = [s for t, s in seen if t <= t_join + 1e-9]
    first_after = next(s for t, s in seen if t > t_join + 1e-9)
    assert before and all(JOINER_ID not in s.follower_ids for s in before)
    joiner = int(np.flatnonzero(first_after.follower_ids == JOINER_ID)[0])
    assert first_after.follower_decel_undisturbed[joiner] > SETTINGS["constraints"]["follower_decel_max"]
    actions = [d.action for d in planner.log]
    assert "brake" not in actions and "cancel" not in actions and "abort" not in actions
    assert run_safety(log, DRIVERS, scene.state.t)["collisions"] == 0 and log.a.min() >= -9.0


def test_replan_settings_validated():
    with pytest.raises(ConfigError, match=r"replan\.interval"):
        load_planner_settings(overrides=["replan.interval=0.05", "replan.latency=0.1"])
    with pytest.raises(ConfigError, match=r"replan\.abort_durations"):
        load_planner_settings(overrides=["replan.abort_durations=[]"])


def test_one_compiled_prediction_equals_the_scene_simulation(scene):
    steps = 150
    run = run_scene(scene, CONFIG, t_end=scene.state.t + steps * CONFIG["dt"])
    fast = predict_scene(scene, CONFIG, steps)
    for name in ("x", "v", "a", "jerk"):
        assert np.array_equal(getattr(run, name), getattr(fast, name)), name


def test_wall_clock_cap_ends_a_run_only_off_simulation_time(scene, state):
    """replan.max_wall_ms stops NSGA-II after the generation that passes it, on wall time only."""
    population = SETTINGS["solver"]["population"]
    capped = plan(state, SETTINGS, optimizer="lean", max_wall_ms=1e-6)  # past after any generation
    assert capped.generations == 1 and capped.evaluations == population
    roomy = plan(state, SETTINGS, optimizer="lean", max_wall_ms=1e9)
    assert roomy.generations == SETTINGS["solver"]["generations"]
    assert np.array_equal(roomy.front_objectives, plan(state, SETTINGS, optimizer="lean").front_objectives)
    with pytest.raises(ValueError, match="max_wall_ms needs the lean optimizer"):
        plan(state, SETTINGS, optimizer="pymoo", max_wall_ms=10.0)
    settings = {**SETTINGS, "replan": {**SETTINGS["replan"], "interval": 0.5, "max_wall_ms": 1e-6}}
    later = replace(scene, state=replace(scene.state, t=scene.state.t + 0.5))
    by_clock = {}
    for on_wall_time in (False, True):
        planner = RecedingPlanner(CONFIG, settings, on_wall_time=on_wall_time)
        planner.start(scene)
        by_clock[on_wall_time] = planner.update(later).result
    assert by_clock[False].generations == settings["replan"]["generations"]  # the lockstep: never capped
    assert by_clock[True].generations == 1
    with pytest.raises(ConfigError, match=r"replan\.max_wall_ms: 5 ms needs solver\.optimizer lean, not pymoo"):
        load_planner_settings(overrides=["replan.max_wall_ms=5", "solver.optimizer=pymoo"])


@pytest.mark.parametrize("ends_later", [False, True])
def test_an_acceptable_new_plan_replaces_a_braking_one_unless_it_ends_later(monkeypatch, ends_later):
    """After BRAKE (vehicle 10 braking), a replan whose plan passes every check switches to it, unless
    it would end later than the braking plan's lateral motion: then AV_LC brakes on to the end (on
    SUMO's world, switching back each time, it never arrived: 567 replans over the graph)."""
    import paretolane.experiments.fault_case as fault_runs

    config, scene, _, _, t_end, arm = fault_runs.fault_case("leader_brakes", CONFIG, DRIVERS, SETTINGS)
    receding = {**SETTINGS, "replan": {**SETTINGS["replan"], "interval": 0.5}}
    _, planner = receding_run(scene, config, receding, load_mpc_settings(), t_end, arm)
    braked = next(d.t for d in planner.log if d.action == "brake")
    _, planner = receding_run(scene, config, receding, load_mpc_settings(), braked + 0.25, arm)  # just after it
    assert planner.active.kind == "follow" and planner.phase == EXECUTE
    monkeypatch.setattr(RecedingPlanner, "_acceptable", lambda *args: (True, "", None))
    now = planner.active.t_start + 0.5  # before its t_end
    later = replace(scene, state=replace(scene.state, t=now))
    planner.active = replace(planner.active, t_end=now + (0.1 if ends_later else 60.0))  # 60 s: after any plan
    switches = planner.switches
    decision = planner.update(later, (3.0, 0.1, 0.0))
    if ends_later:
        assert decision.action == "keep" and decision.plan.kind == "follow" and planner.switches == switches
    else:
        assert decision.action == "switch" and decision.plan.kind == "quintic" and planner.switches == switches + 1


def test_bench_replan_prints_latency_split_and_front_quality():
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "bench", "replan", "--runs", "1", "--duration", "2"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    out = result.stdout
    replans = [line for line in out.splitlines() if line.startswith("  run 1 at ")]
    assert [line.split(" s ")[0] for line in replans] == ["  run 1 at 0.5", "  run 1 at 1.0", "  run 1 at 1.5"]
    assert "replan latency p50" in out and "evaluation" in out
    assert "warm / cold hypervolume over 3 replans: min" in out and "a cold plan with another seed / cold: min" in out
    ratios = [float(line.split("hypervolume ")[1].split(" %")[0]) for line in replans]
    assert len(ratios) == 3 and all(50.0 < r <= 105.0 for r in ratios)


def _unsafe_active_plan(monkeypatch):
    """The active plan's RSS check fails at every replan and no new plan is acceptable: what the
    planner then does is its decision logic alone (the checks themselves are tested above)."""
    from rsu_planner.safety_check import GapCheck

    check = RecedingPlanner.gap_check

    def active_unsafe(self, state, ev, params, floor=None):
        if floor is None:  # an abort's own check (the active plan's passes its floor)
            return check(self, state, ev, params)
        return GapCheck(False, -1.0, "vehicle 11 too close (test)")

    monkeypatch.setattr(RecedingPlanner, "gap_check", active_unsafe)
    monkeypatch.setattr(RecedingPlanner, "_acceptable", lambda *args: (False, "no acceptable plan (test)", None))


@pytest.mark.parametrize("hysteresis", [1, 2, 3])
def test_the_active_plan_is_given_up_at_the_hysteresis_count_not_before(scene, monkeypatch, hysteresis):
    """`unsafe_hysteresis` failed checks in a row give the plan up (executing from t0: a return
    or a brake); one fewer keeps it."""
    settings = {**SETTINGS, "replan": {**SETTINGS["replan"], "unsafe_hysteresis": hysteresis}}
    planner = RecedingPlanner(CONFIG, settings)
    assert planner.start(scene).action == "plan"
    _unsafe_active_plan(monkeypatch)
    decisions = [planner.update(scene) for _ in range(hysteresis)]
    assert [d.action for d in decisions[:-1]] == ["keep"] * (hysteresis - 1) and planner.phase == EXECUTE
    assert decisions[-1].action in ("abort", "brake"), decisions[-1]
    assert f"active plan unsafe {hysteresis}x" in decisions[-1].reason


@pytest.mark.parametrize("return_clear", [True, False])
def test_a_given_up_plan_returns_when_the_return_is_clear_and_brakes_when_not(scene, monkeypatch, return_clear):
    """The abort gate: a return that passed its own checks (`abort_plan`, tested on its own
    elsewhere) is taken, once, and kept; without one, AV_LC brakes behind its leader."""
    planner = RecedingPlanner(CONFIG, SETTINGS)
    assert planner.start(scene).action == "plan"
    _unsafe_active_plan(monkeypatch)
    back = replace(planner.active, kind="return")
    monkeypatch.setattr(RecedingPlanner, "abort_plan", lambda *args: back if return_clear else None)
    decisions = [planner.update(scene) for _ in range(SETTINGS["replan"]["unsafe_hysteresis"])]
    if return_clear:
        assert decisions[-1].action == "abort" and planner.active is back and planner.phase == "ABORTING"
        assert planner.update(scene).action == "keep"
    else:
        assert decisions[-1].action == "brake" and planner.active.kind == "follow" and planner.phase == EXECUTE


@pytest.mark.parametrize("ends_later", [False, True])
def test_while_crossing_a_cheaper_plan_is_taken_only_if_it_does_not_end_later(scene, monkeypatch, ends_later):
    """The switch gate in EXECUTE: a feasible, safe new plan that costs less replaces a good active
    plan only if it arrives no later (each cheaper, longer plan put the arrival off on SUMO)."""
    import rsu_planner.receding as receding
    from rsu_planner.planner import Choice

    planner = RecedingPlanner(CONFIG, SETTINGS)
    assert planner.start(scene).action == "plan"
    active_end, real_plan = planner.active.t_end, receding.plan

    def cheaper(state, settings, **options):  # the real replan, its selected point made cheaper and timed
        result = real_plan(state, settings, **options)
        decisions = result.selected.decisions.copy()
        decisions[:2] = 0.0, active_end - state.t0 + (0.5 if ends_later else -0.5)
        return replace(result, selected=Choice(decisions, 0.0, 0.0))

    monkeypatch.setattr(receding, "plan", cheaper)
    monkeypatch.setattr(RecedingPlanner, "_acceptable", lambda *args: (True, "", None))
    decision = planner.update(scene)
    assert planner.phase == EXECUTE
    if ends_later:
        assert decision.action == "keep" and planner.active.t_end == active_end
    else:
        assert decision.action == "switch" and planner.active.t_end == pytest.approx(active_end - 0.5)

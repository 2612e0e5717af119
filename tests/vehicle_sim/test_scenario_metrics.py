"""Scenario files, bad input, warm-up, the lane-change scene, and Edie's metrics."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from vehicle_sim.metrics.flow import (
    crossing_times,
    edie_from_totals,
    edie_from_trajectories,
    total_travel_time,
)
from vehicle_sim.parameters import AV, HV, load_drivers
from vehicle_sim.run import run_scene
from vehicle_sim.scenario import (
    ROLE_AV_LC,
    ROLE_OBSTACLE,
    build_scene,
    load_scenario,
    scenario_file,
    vehicle_classes,
)


def test_default_scenario_is_the_papers():
    config = load_scenario()
    assert config["target_lane"]["vehicles"] == 20 and config["target_lane"]["penetration"] == 0.5
    assert config["lane_change"]["t0"] == 300.0 and config["lane_change"]["front_number"] == 10
    assert vehicle_classes(config)[:4] == [AV, HV, AV, HV]
    macro = load_scenario(scenario_file("macro"))
    assert macro["target_lane"]["vehicles"] == 200 and macro["lane_change"]["t0"] == 4000.0
    assert macro["lane_change"]["front_number"] == 100 and macro["duration"] == 6000.0


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (
            ["target_lane.penetration=1.5"],
            r"target_lane.penetration: 1.5 out of range; allowed \[0, 1\]",
        ),
        (["lane_change.speed=-3"], r"lane_change.speed: -3.0 out of range"),
        (["target_lane.vehicles=ten"], r"target_lane.vehicles: expected int"),
        (["target_lane.colour=red"], r"unknown key 'target_lane.colour'"),
        (
            ["lane_change.distance_to_follower=2"],
            r"puts AV_LC alongside \(overlapping\) vehicle 11",
        ),
        (["target_lane.order=zigzag"], r"not allowed; allowed one of 'alternating'"),
        (["lane_change.front_number=20"], r"needs a follower; allowed \[1, 19\]"),
        (["dt=nan"], "dt: nan is not finite"),
    ],
)
def test_bad_input_named(overrides, message):
    with pytest.raises(ConfigError, match=message):
        config = load_scenario(overrides=overrides)
        build_scene(config)


def test_bad_file(tmp_path):
    bad = tmp_path / "s.yaml"
    bad.write_text("target_lane: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_scenario(bad)
    bad.write_text("lane_change:\n  t0: 600\n")
    with pytest.raises(ConfigError, match=r"lane_change\.t0: 600\.0 must be before duration 500\.0"):
        load_scenario(bad)


def test_cli_bad_input_exit_status_2():
    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "scenario", "--set", "target_lane.penetration=2"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    assert "target_lane.penetration: 2.0 out of range; allowed [0, 1]" in result.stderr


def test_warm_up_reaches_papers_steady_state():
    scene = build_scene(load_scenario())
    assert scene.warmup.converged
    assert scene.warmup.mean_headway_av == pytest.approx(2.41, abs=0.02)
    assert scene.warmup.mean_headway_hv == pytest.approx(3.19, abs=0.02)
    i = scene.av_lc
    assert scene.roles[i] == ROLE_AV_LC and (scene.roles == ROLE_OBSTACLE).sum() == 2
    assert scene.state.x[i] - scene.state.x[scene.follower] == pytest.approx(20.0)
    assert scene.state.x[scene.obstacles[0]] - scene.state.x[i] == pytest.approx(100.0)
    assert scene.ids[scene.follower] == 11


def test_no_plan_av_lc_stops_behind_obstacles_without_collision():
    config = load_scenario()
    scene = build_scene(config)
    run = run_scene(scene, config, t_end=340.0)
    i = scene.av_lc
    assert run.v[-1, i] < 0.1
    assert run.collisions == []
    assert scene.state.x[scene.obstacles[0]] - run.x[-1, i] > 5.0


def test_prescribed_lane_change_makes_follower_react_and_collision_reported():
    config = load_scenario()
    scene = build_scene(config)
    x0, v0 = scene.state.x[scene.av_lc], 20.0

    def motion(t):  # constant speed, no lateral model needed for the follower's response
        return x0 + v0 * (t - 300.0), 0.0, v0, 0.0

    run = run_scene(scene, config, t_end=320.0, motion=motion, t_start=300.5)
    assert run.insertion_time == pytest.approx(300.5)
    follower = scene.follower
    # vehicle 11 (ACC, 25 m/s) slows for the 20 m/s AV_LC ahead, below its leader's speed, to 17.62 m/s
    assert run.v[:, follower].min() == pytest.approx(17.62, abs=0.01)
    assert not run.collisions

    x11 = scene.state.x[follower]

    def cut_in(t):  # AV_LC cuts in 3 m (front to front) ahead of vehicle 11: overlapping
        return x11 + 3.0 + 25.0 * (t - 300.0), 0.0, 25.0, 0.0

    run = run_scene(scene, config, t_end=302.0, motion=cut_in, t_start=300.0)
    assert [(e.follower_id, e.leader_id) for e in run.collisions] == [(11, 0)]  # once, not every step
    # vehicle 11 stays at contact behind AV_LC's rear (no body passes through another), at AV_LC's speed
    rear = run.x[:, scene.av_lc] - scene.params.length[scene.av_lc]
    assert np.all(run.x[1:, follower] <= rear[1:] + 1e-9) and np.all(run.v[1:, follower] <= 25.0 + 1e-9)


def test_edie_reproduces_papers_table1_totals():
    result = edie_from_totals(3061.68, 126.90, 500.0, 15.0)
    assert result.flow == pytest.approx(1469.61, abs=0.01)
    assert result.speed == pytest.approx(24.13, abs=0.005)
    # the paper's Table 1: t(A) = 126.90 s in 500 m x 15 s -> k = 126.90 / 7500 m s * 1000 = 16.92 veh/km
    assert result.density == pytest.approx(16.92, abs=0.005)


def test_edie_from_trajectories_and_travel_time():
    t = np.arange(0, 20.01, 0.1)
    x = np.stack([20.0 * t, 20.0 * t - 50.0], axis=1)  # two vehicles at 20 m/s
    result = edie_from_trajectories(t, x, (0.0, 100.0), (0.0, 10.0))
    assert result.distance == pytest.approx([100.0, 100.0])
    assert result.time == pytest.approx([5.0, 5.0])
    assert result.speed == pytest.approx(20.0)
    crossings = crossing_times(t, x, 200.0)
    assert crossings == pytest.approx([10.0, 12.5])
    assert total_travel_time(crossings, 0.0) == pytest.approx(22.5)


def test_drivers_file_loads_with_units():
    drivers = load_drivers()
    assert drivers["hv"]["reaction_time"] == 1.0 and drivers["av"]["time_headway"] == 1.6


def test_heatmap_png_written(tmp_path):
    out = tmp_path / "heat.png"
    result = subprocess.run(
        [sys.executable, "-m", "paretolane.cli", "scenario", "--heatmap", str(out), "--horizon", "10"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
    assert "collisions: 0" in result.stdout


def test_lead_speed_profile_drives_vehicle_one():
    from vehicle_sim.scenario import lead_speed, warm_up

    config = load_scenario(overrides=["target_lane.lead_speed_profile=[[0, 25], [60, 25], [90, 20], [300, 20]]"])
    assert lead_speed(config, 75.0) == pytest.approx(22.5)
    state, _, report = warm_up(config)
    assert state.v[0] == pytest.approx(20.0)
    assert np.all(np.abs(state.v - 20.0) < 0.05) and report.converged
    with pytest.raises(ConfigError, match=r"lead_speed_profile\[1\]: expected \[t, v\]"):
        load_scenario(overrides=["target_lane.lead_speed_profile=[[0, 25], [3]]"])


def test_rear_travel_time_rises_when_a_slow_vehicle_cuts_in():
    from vehicle_sim.metrics.flow import rear_travel_time

    config = load_scenario()
    scene = build_scene(config)
    x0 = scene.state.x[scene.av_lc]

    def slow(t):  # AV_LC enters at 20 m/s and stays there: the followers must slow
        return x0 + 20.0 * (t - 300.0), 0.0, 20.0, 0.0

    with_lc = run_scene(scene, config, t_end=360.0, motion=slow, t_start=300.0)
    without = run_scene(scene, config, t_end=360.0)
    rear = np.arange(scene.follower, scene.av_lc)  # vehicles 11..20
    section = x0 + 200.0
    result = rear_travel_time(with_lc.t, with_lc.x, without.t, without.x, rear, section, 300.0)
    # undisturbed, every rear vehicle keeps 25 m/s: crossing time = (section - x_i) / 25
    undisturbed = float(np.sum((section - scene.state.x[rear]) / 25.0))
    assert result.without_lane_change == pytest.approx(undisturbed, rel=1e-4)
    assert result.difference == pytest.approx(19.66, abs=0.01)  # the 20 m/s AV_LC delays the ten (2026-12-15)


def test_scene_from_vehicles_round_trip_plans_the_same():
    from rsu_planner.evaluation import evaluate
    from rsu_planner.settings import load_planner_settings
    from rsu_planner.state import planning_state
    from vehicle_sim.scenario import SceneInputError, scene_from_vehicles

    config = load_scenario()
    scene = build_scene(config)
    s = scene.state
    order = np.random.default_rng(0).permutation(len(scene.ids))  # the message may list vehicles in any order
    args = (
        scene.ids[order],
        scene.lanes[order],
        scene.roles[order],
        s.x[order],
        s.v[order],
        s.a[order],
        s.jerk[order],
        scene.params.length[order],
        scene.params.width[order],
    )
    rebuilt = scene_from_vehicles(s.t, *args, 0, 0, load_drivers())
    assert np.array_equal(rebuilt.ids, scene.ids) and rebuilt.follower == scene.follower
    assert np.array_equal(rebuilt.leader, scene.leader)
    settings = load_planner_settings()
    decisions = np.array([[0.0, 5.0, 25.0, 2.0], [1.0, 6.0, 24.0, 0.0]])
    first = evaluate(planning_state(scene, config, settings), decisions, settings)
    second = evaluate(planning_state(rebuilt, config, settings), decisions, settings)
    assert np.array_equal(first.objectives, second.objectives)
    bad = list(args)
    bad[4] = bad[4].copy()
    bad[4][3] = np.nan
    with pytest.raises(SceneInputError, match="non-finite v for vehicle"):
        scene_from_vehicles(s.t, *bad, 0, 0, load_drivers())
    with pytest.raises(SceneInputError, match="no AV_LC with id 99"):
        scene_from_vehicles(s.t, *args, 99, 0, load_drivers())


def test_selection_radius_keeps_the_near_vehicles_and_ids_stay_unique_at_any_size():
    from rsu_planner.planner import STATUS_OK, plan
    from rsu_planner.settings import load_planner_settings
    from rsu_planner.state import planning_state
    from vehicle_sim.scenario import FREE_LANE_DISTANCE, FREE_LANE_FOLLOWER_ID, FREE_LANE_LEADER_ID, scene_from_vehicles

    config = load_scenario()
    scene = build_scene(config)
    s, p = scene.state, scene.params
    args = (scene.ids, scene.lanes, scene.roles, s.x, s.v, s.a, s.jerk, p.length, p.width)
    everyone = scene_from_vehicles(s.t, *args, 0, 0, load_drivers())
    wide = scene_from_vehicles(s.t, *args, 0, 0, load_drivers(), radius=2000.0)  # beyond the whole platoon
    assert np.array_equal(wide.ids, everyone.ids) and np.array_equal(wide.state.x, everyone.state.x)
    near = scene_from_vehicles(s.t, *args, 0, 0, load_drivers(), radius=300.0)
    x_lc = s.x[scene.av_lc]
    kept = set(near.ids.tolist())
    assert kept == {int(i) for i, x in zip(scene.ids, s.x, strict=True) if abs(x - x_lc) <= 300.0}
    assert 3 < len(near.target_lane) < len(scene.target_lane) and 1000 in kept  # the stopped ones 100 m ahead
    settings = load_planner_settings(overrides=["selection_radius=300"])
    assert plan(planning_state(near, config, settings), settings).status == STATUS_OK
    # nobody of the target lane within 10 m: vehicles 1000 m ahead and behind stand in, and it is planned
    alone = scene_from_vehicles(s.t, *args, 0, 0, load_drivers(), radius=10.0)
    assert alone.ids[alone.target_lane].tolist() == [FREE_LANE_LEADER_ID, FREE_LANE_FOLLOWER_ID]
    assert alone.state.x[alone.target_lane].tolist() == [x_lc + FREE_LANE_DISTANCE, x_lc - FREE_LANE_DISTANCE]
    assert plan(planning_state(alone, config, settings), settings).status == STATUS_OK
    # 1000 target-lane vehicles: the stopped vehicles' ids start above them (not at 1000)
    big = build_scene(load_scenario(overrides=["target_lane.vehicles=1000", "lane_change.front_number=500"]))
    assert len(set(big.ids.tolist())) == big.ids.size
    assert big.ids[big.obstacles].tolist() == [10000, 10001]


def test_stage1_leader_option_round_trips_through_a_traffic_state():
    from vehicle_sim.scenario import scene_from_vehicles

    config = load_scenario(overrides=["lane_change.stage1_leader=target_leader"])
    scene = build_scene(config)
    assert scene.leader[scene.av_lc] == scene.follower - 1  # vehicle 10, not the stopped vehicle
    s = scene.state
    rebuilt = scene_from_vehicles(
        s.t,
        scene.ids,
        scene.lanes,
        scene.roles,
        s.x,
        s.v,
        s.a,
        s.jerk,
        scene.params.length,
        scene.params.width,
        0,
        0,
        load_drivers(),
        "target_leader",
    )
    assert np.array_equal(rebuilt.leader, scene.leader)
    run = run_scene(scene, config, t_end=301.0)
    assert run.a[1, scene.av_lc] > 0  # following the faster vehicle 10, AV_LC accelerates in stage 1


@pytest.mark.parametrize("delay", [2.0, 4.0, 6.0])
def test_a_lane_change_started_later_than_its_scene_enters_the_gap_beside_it_nobody_jumps_back(delay):
    """A plan made after the scene (asked again after a lost answer) starts where the scene's gap
    has passed AV_LC: its follower is level or ahead. AV_LC enters the gap it is beside; no vehicle
    moves backwards or jumps (before, the scene's follower was put at AV_LC's rear in one step). A
    start level with a car is still a contact (no plan starts so: here the start times are any)."""
    from vehicle_sim.run import SceneSimulator

    config = load_scenario()
    scene = build_scene(config)
    sim = SceneSimulator(scene, config)
    i, follower, dt = scene.av_lc, scene.follower, config["dt"]
    t_start = sim.t + delay
    sim.schedule_lane_change(t_start)
    xs = [sim.state.x.copy()]
    while sim.t < t_start + 2.0 - 1e-9:
        x, v = sim.state.x[i], sim.state.v[i]
        sim.advance((x + v * dt, 0.0, v, 0.0) if sim.in_stage2() else None)
        xs.append(sim.state.x.copy())
    steps = np.diff(np.array(xs), axis=0)
    moving = scene.roles != ROLE_OBSTACLE
    assert (steps[:, moving] >= -1e-9).all() and (steps[:, moving] <= 40.0 * dt).all()  # nobody jumps
    behind = sim.leader == i
    assert behind.sum() == 1 and sim.state.x[np.flatnonzero(behind)[0]] < sim.state.x[i]
    if delay >= 4.0:  # by then the scene's follower has passed AV_LC: another one follows it
        assert not behind[follower]

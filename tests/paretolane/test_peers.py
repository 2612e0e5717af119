"""The peers: CommonRoad export read back by commonroad-io, the Frenet planner's reference, the
gap a car-side planner enters, MOBIL and Frenet in the closed loop, `experiment peers --quick`."""

from __future__ import annotations

import argparse
import csv
from dataclasses import replace

import numpy as np
import pytest
from conftest import REPO_ROOT
from lc_ros.config_io import ConfigError
from mpc_tracker.settings import load_mpc_settings
from paretolane.peers.commonroad_scene import (
    FIRST_OBSTACLE_ID,
    TARGET_LANELET,
    commonroad_scene,
    export_run,
    scene_snapshot,
    write_commonroad,
)
from paretolane.peers.settings import load_peers
from vehicle_sim.parameters import load_drivers
from vehicle_sim.run import SceneSimulator
from vehicle_sim.scenario import build_scene, load_scenario

RECORDED = REPO_ROOT / "tests" / "data" / "paper_default_selected.mcap"


@pytest.fixture(scope="module")
def default_scene():
    config = load_scenario()
    return config, build_scene(config, load_drivers())


def _read(path):
    from commonroad.common.file_reader import CommonRoadFileReader

    return CommonRoadFileReader(str(path)).open()


def test_scene_export_reads_back(tmp_path, default_scene):
    """Every vehicle but AV_LC an obstacle at its centre (front bumper - length / 2) on its lane,
    moving at constant velocity; AV_LC the planning problem, its goal the target lanelet."""
    config, scene = default_scene
    width, dt, steps = config["lane_change"]["lane_width"], config["dt"], 30
    snapshot = scene_snapshot(scene, width)
    scenario, problem = commonroad_scene(snapshot, scene.av_lc, width, dt, steps, 6000.0, 8500.0)
    path = tmp_path / "scene.xml"
    write_commonroad(path, scenario, problem, "test")
    read, problems = _read(path)
    assert len(read.dynamic_obstacles) == len(scene.ids) - 1 and len(read.lanelet_network.lanelets) == 2
    for j, vehicle in enumerate(scene.ids):
        if j == scene.av_lc:
            continue
        obstacle = read.obstacle_by_id(FIRST_OBSTACLE_ID + int(vehicle))
        x = scene.state.x[j] - scene.params.length[j] / 2
        np.testing.assert_allclose(obstacle.initial_state.position, [x, snapshot.y[j]], atol=1e-6)
        last = obstacle.prediction.trajectory.state_list[-1]
        assert last.time_step == steps
        np.testing.assert_allclose(last.position[0], x + scene.state.v[j] * steps * dt, atol=1e-6)
    (ego,) = problems.planning_problem_dict.values()
    assert ego.initial_state.velocity == pytest.approx(scene.state.v[scene.av_lc])
    assert ego.goal.lanelets_of_goal_position == {0: [TARGET_LANELET]}


def test_recorded_run_export_reads_back(tmp_path):
    from paretolane.recording.runlog import read_run

    log = read_run(RECORDED)
    path = tmp_path / "run.xml"
    obstacles, steps = export_run(log, path, 3.5, "test")
    read, problems = _read(path)
    assert obstacles == len(read.dynamic_obstacles) == len(log.ids) and not problems.planning_problem_dict
    first = int(np.flatnonzero(np.all(np.isfinite(log.x_front), axis=1))[0])
    j = log.column(0)  # AV_LC, on its recorded lane change
    track = read.obstacle_by_id(FIRST_OBSTACLE_ID).prediction.trajectory.state_list
    assert len(track) == steps == len(log.t) - first - 1
    k = len(track) // 2
    centre = log.x_front[first + 1 + k, j] - log.length[j] / 2 * np.cos(log.heading[first + 1 + k, j])
    assert track[k].position[0] == pytest.approx(centre, abs=1e-3)  # the XML's 4 decimals
    assert track[k].position[1] == pytest.approx(
        log.y_front[first + 1 + k, j] - log.length[j] / 2 * np.sin(log.heading[first + 1 + k, j]), abs=1e-3
    )


def test_replay_export_of_a_missing_folder_is_one_line(capsys):
    from paretolane.cli.replay import export_commonroad

    assert export_commonroad(RECORDED, REPO_ROOT / "no-such-folder" / "run.xml", 3.5) == 2
    assert "no such folder" in capsys.readouterr().err


def test_insertion_into_the_gap_beside(default_scene):
    """A car-side planner enters the gap it is beside: AV_LC put between vehicles 12 and 11 is
    followed by 12 and follows 11 (the scene's own gap is 10-11)."""
    config, scene = default_scene
    scene.state.x[scene.av_lc] = scene.state.x[list(scene.ids).index(11)] - 15.0
    sim = SceneSimulator(scene, config)
    sim.insert_beside = True
    sim.schedule_lane_change(sim.t0)
    i = scene.av_lc
    sim.advance((sim.state.x[i] + 2.0, 0.5, 20.0, 0.0))
    column = {int(v): j for j, v in enumerate(scene.ids)}
    assert sim.leader[column[12]] == i and sim.leader[i] == column[11]
    assert sim.leader[column[11]] == column[10]


def test_mobil_in_the_closed_loop_default_scene(default_scene):
    """On the paper's scene MOBIL (p = 0) goes at t0 (vehicle 11 would brake less than b_safe),
    the lane change ends in the target lane, nobody collides or brakes beyond 9 m/s²."""
    from paretolane.config.inputs import planner_with_prediction
    from paretolane.offline.peer_runs import mobil_run
    from rsu_planner.settings import load_planner_settings

    config, scene = default_scene
    drivers = load_drivers()
    settings = load_planner_settings(None, planner_with_prediction([], drivers))
    peers = load_peers()
    run = mobil_run(scene, config, settings, load_mpc_settings(), scene.state.t + 15.0, peers["mobil"], 0.0)
    assert run.t_start == pytest.approx(scene.state.t)
    log = run.log
    i = log.column(0)
    assert abs(log.y_front[-1, i] - config["lane_change"]["lane_width"]) < 0.2
    assert np.nanmin(log.a) >= -9.0 - 1e-9
    assert np.all(np.diff(log.x_front, axis=0) >= -1e-9)  # nobody reverses


def test_frenet_reference_starts_at_the_ego(default_scene):
    """CommonRoad's planner from the scene at t0: the reference begins at AV_LC's front bumper in
    its lane at its speed, covers the horizon, and is the same when planned again."""
    from paretolane.peers.commonroad_scene import scene_snapshot
    from paretolane.peers.frenet import FrenetPlanner

    config, scene = default_scene
    width, i, frenet, mpc = (
        config["lane_change"]["lane_width"],
        scene.av_lc,
        load_peers()["frenet"],
        load_mpc_settings(),
    )

    def planned():
        planner = FrenetPlanner(width, 5.0, 1.8, mpc["wheelbase"], 8.0, frenet["horizon_steps"], config["dt"],
                                frenet["road_behind"], frenet["road_ahead"])  # fmt: skip
        return planner.plan(scene_snapshot(scene, width), i, scene.state.t, 30.0)

    first = planned()
    assert first.reference is not None, first.reason
    ref = first.reference
    assert ref.x[0] == pytest.approx(scene.state.x[i], abs=1e-6) and ref.y[0] == pytest.approx(0.0, abs=1e-6)
    assert ref.v[0] == pytest.approx(scene.state.v[i]) and ref.t[-1] == pytest.approx(
        scene.state.t + frenet["horizon_steps"] * config["dt"]
    )
    again = planned().reference
    np.testing.assert_array_equal(ref.x, again.x)
    np.testing.assert_array_equal(ref.y, again.y)


@pytest.mark.parametrize(
    "override, key", [("mobil.politeness=[0.5, 2]", "mobil.politeness"), ("frenet.replan_every=0", "replan_every")]
)
def test_bad_peer_parameters_are_one_line_errors(override, key):
    with pytest.raises(ConfigError, match=key):
        load_peers(overrides=[override])


@pytest.mark.slow
def test_experiment_peers_quick(tmp_path, capsys):
    """Every arm on the quick scenes; each either changed lanes or says why; no collision of the
    RSU's arms; a rerun into the folder computes nothing; the default scene's figures again from a
    case run in this process."""
    from paretolane.cli import experiment
    from paretolane.experiments.peers import peer_tasks, run_peer_case

    parser = argparse.ArgumentParser()
    experiment.add_arguments(parser)
    args = parser.parse_args(["peers", "--quick", "--jobs", "2", "--out", str(tmp_path)])
    assert experiment.main(args) == 0
    out = tmp_path / "peers"
    rows = list(csv.DictReader((out / "cases.csv").open()))
    arms = ["pareto", "leftmost", "mobil-p0", "mobil-p0.5", "mobil-p1", "frenet"]
    assert sorted({r["scene"] for r in rows}) == ["default", "draw000-spread0", "draw000-spread1"]
    assert [r["arm"] for r in rows[: len(arms)]] == arms
    for r in rows:
        assert r["changed"] == "1" or r["reason"], r
        if r["arm"] in ("pareto", "leftmost"):
            assert r["changed"] == "1" and float(r["collisions"]) == 0
    assert (out / "summary.png").stat().st_size > 0 and "| frenet |" in (out / "summary.md").read_text()
    table = (out / "cases.csv").read_text()
    capsys.readouterr()
    assert experiment.main(args) == 0  # each scene was kept as it ended
    said = capsys.readouterr().out
    assert "3 scenes already in" in said and "0 scenes in" in said, said
    assert (out / "cases.csv").read_text() == table
    args.quick = True
    task = next(t for t in peer_tasks(args, experiment.inputs_from_args(args)) if t["id"] == "default")
    case = run_peer_case(task)
    for r in (r for r in rows if r["scene"] == "default" and r["changed"] == "1"):
        assert float(r["total"]) == case["arms"][r["arm"]]["total"]  # the same with --jobs 2 and here


def _closing_log(steps: int = 40):
    """An HV at 25 m/s closing on AV_LC at 20 m/s, 40 m front to front, in one lane, both straight."""
    from paretolane.recording.runlog import RunLog

    t = 300.0 + 0.1 * np.arange(steps)
    x = np.column_stack([25.0 * (t - 300.0), 40.0 + 20.0 * (t - 300.0)])
    return RunLog(
        t=t, wall=t, ids=np.array([5, 0]), roles=np.array([0, 2]), lanes=np.ones((steps, 2), dtype=int),
        x_front=x, y_front=np.zeros((steps, 2)), heading=np.zeros((steps, 2)),
        v=np.column_stack([np.full(steps, 25.0), np.full(steps, 20.0)]), a=np.zeros((steps, 2)),
        jerk=np.zeros((steps, 2)), length=np.array([5.0, 5.0]), width=np.array([1.8, 1.8]),
    )  # fmt: skip


def test_ttc_equals_commonroad_crime_on_a_closing_pair(tmp_path):
    """The project's TTC (vehicle_sim.metrics.safety: net gap / closing speed, constant velocity)
    against CommonRoad-CriMe's TTC (its own code: distance along the lanelet, constant
    acceleration, which is constant velocity where the accelerations differ by <= 0.1 m/s²), on
    the same recorded rows exported to CommonRoad: equal at every step to CriMe's 0.01 s rounding.
    Where the definitions differ (CriMe pairs by the lanelet of the vehicle's centre, the project
    by lateral overlap of the bodies; accelerating pairs) the docs say so; not compared here."""
    from commonroad.common.file_reader import CommonRoadFileReader
    from commonroad_crime.data_structure.configuration import CriMeConfiguration
    from commonroad_crime.measure import TTC
    from paretolane.recording.runlog import PER_STEP
    from vehicle_sim.metrics.safety import surrogate_measures

    log = _closing_log()
    export_run(log, tmp_path / "pair.xml", 3.5, "test")
    scenario, _ = CommonRoadFileReader(str(tmp_path / "pair.xml")).open(lanelet_assignment=True)
    config = CriMeConfiguration()
    config.update(ego_id=FIRST_OBSTACLE_ID + 5, sce=scenario)
    crime = TTC(config)
    compared = 0
    for k in range(0, len(log.t) - 1, 5):  # the exported trajectory: rows 0 .. steps
        row = {name: getattr(log, name)[k : k + 1] for name in PER_STEP}
        ours = surrogate_measures(replace(log, **row), log.t[k])["min_ttc_s"]
        theirs = crime.compute(FIRST_OBSTACLE_ID + 0, k, verbose=False)
        assert ours == pytest.approx((35.0 - 5.0 * 0.1 * k) / 5.0)
        assert theirs == pytest.approx(ours, abs=0.006), k
        compared += 1
    assert compared == 8

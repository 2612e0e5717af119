"""The work-zone bottleneck on SUMO: its network, its parameters, the path follower, the experiment."""

from __future__ import annotations

import csv
import math
import subprocess
import xml.etree.ElementTree as ET
from types import SimpleNamespace

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from mpc_tracker.path_follower import PathFollower, poly, room_to_enter
from rsu_planner.quintic import lateral_coefficients, quintic_coefficients
from vehicle_sim.car_following import IdmParams
from vehicle_sim.parameters import load_drivers
from vehicle_sim.workzone_scenario import (
    CAPACITY,
    ZIPPER,
    ZONE_EDGE,
    build_network,
    edges,
    load_workzone,
    write_routes,
)

AV = load_drivers()["av"]
IDM = IdmParams(AV["max_accel"], AV["desired_speed"], AV["comfort_decel"], AV["time_headway"], AV["jam_distance"],
                AV["s1"], AV["delta"])  # fmt: skip
DT, WIDTH, LENGTH, LANE = 0.1, 2.0, 5.0, 3.5


def test_the_closed_lane_ends_at_the_closure_and_opens_after_it(tmp_path):
    config = load_workzone(overrides=["road.lanes=3"])
    network = ET.parse(build_network(config, tmp_path)).getroot()
    route = [name for name, _, _ in edges(config)]
    before, after = route[route.index(ZONE_EDGE) - 1], route[route.index(ZONE_EDGE) + 1]
    into_zone = [
        (c.get("fromLane"), c.get("toLane")) for c in network.findall("connection") if c.get("to") == ZONE_EDGE
    ]
    assert sorted(into_zone) == [("1", "1"), ("2", "2")]  # nothing from lane 0: a vehicle there must change lanes
    zone_lane0 = network.find(f"./edge[@id='{ZONE_EDGE}']/lane[@index='0']")
    assert zone_lane0.get("disallow") == "all"
    out_of_zone = {c.get("toLane") for c in network.findall("connection") if c.get("from") == ZONE_EDGE}
    assert "0" in out_of_zone and all(
        c.get("to") == after for c in network.findall("connection") if c.get("from") == ZONE_EDGE
    )
    assert before.startswith("road")


@pytest.mark.parametrize(
    ("override", "named"),
    [
        ("closure.start=3400", "closure.start + closure.length + detector_offset"),
        ("coordination.distance=3000", "coordination.distance"),
        ("simulation.warmup=1500", "simulation.warmup"),
        ("demand.av_share=1.5", "demand.av_share"),
        ("demand.flow=0", "demand.flow"),
        ("capacity.demand=0", "capacity.demand"),
        ("cooperative.fallback_distance=1000.0", "allowed < cooperative.distance 1000 m"),
    ],
)
def test_a_bad_work_zone_is_refused_naming_the_key(override, named):
    with pytest.raises(ConfigError, match=named.replace("+", r"\+")):
        load_workzone(overrides=[override])


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--workzone-set", "closure.length=2000"], "closure.start + closure.length"),
        (["--capacity", "--workzone-set", "capacity.demand=0"], "capacity.demand"),
        (["--arms", "sumo,fancy"], "--arms: fancy unknown"),
    ],
)
def test_a_bad_work_zone_on_the_command_line_exits_2_with_one_line(tmp_path, options, named):
    run = subprocess.run(
        ["paretolane", "experiment", "workzone", "--quick", "--out", str(tmp_path), *options],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert run.returncode == 2, run.stderr
    assert named in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1, run.stderr


def _arrivals(routes) -> list[tuple[str, str, str]]:
    root = ET.parse(routes).getroot()
    return [(v.get("depart"), v.get("departLane"), v.get("type")) for v in root.iter("vehicle")]


def test_every_arm_of_a_seed_drives_the_same_arrivals_and_human_makes_them_all_hvs(tmp_path):
    """Common random numbers: the arrivals are the seed's alone (not SUMO's RNG), the same whether
    SUMO or the RSU merges the AVs; `human` swaps each AV for an HV at the same time and lane."""
    config, drivers = load_workzone(overrides=["demand.flow=1800.0", "demand.av_share=0.5"]), load_drivers()
    sumo = _arrivals(write_routes(config, drivers, tmp_path / "a", True, seed=3))
    rsu = _arrivals(write_routes(config, drivers, tmp_path / "b", False, seed=3))
    human = _arrivals(write_routes(config, drivers, tmp_path / "c", True, seed=3, humans_only=True))
    other = _arrivals(write_routes(config, drivers, tmp_path / "d", True, seed=4))
    assert sumo == rsu and sumo != other
    assert [(d, lane) for d, lane, _ in human] == [(d, lane) for d, lane, _ in sumo]
    assert {kind for _, _, kind in human} == {"hv"} and {kind for _, _, kind in sumo} == {"hv", "av"}
    n, window = len(sumo), config["simulation"]["duration"] / 3600.0
    assert abs(n - 1800.0 * window) < 4 * math.sqrt(1800.0 * window)  # Poisson: within four sigma
    assert 0.4 < sum(kind == "av" for _, _, kind in sumo) / n < 0.6
    assert {lane for _, lane, _ in sumo} == {"0", "1"}
    for folder in ("a", "b"):  # the AVs cooperate (slow for a merging vehicle) at SUMO's default in every arm
        types = {t.get("id"): t for t in ET.parse(tmp_path / folder / "workzone.rou.xml").getroot().iter("vType")}
        assert "lcCooperative" not in types["av"].attrib


def test_the_zipper_road_merges_lanes_0_and_1_into_the_zones_one_lane_at_a_zipper_junction(tmp_path):
    config = load_workzone()
    network = ET.parse(build_network(config, tmp_path, ZIPPER)).getroot()
    zone = next(e for e in network.iter("edge") if e.get("id") == ZONE_EDGE)
    assert [lane.get("index") for lane in zone.iter("lane")] == ["0"]
    taper = next(j for j in network.iter("junction") if j.get("type") == "zipper")
    into_zone = sorted(
        (c.get("fromLane"), c.get("toLane")) for c in network.iter("connection") if c.get("to") == ZONE_EDGE
    )
    assert into_zone == [("0", "0"), ("1", "0")] and taper.get("id") == "n5"  # at x = closure.start


def test_the_capacity_road_has_the_open_lanes_only_and_saturated_arrivals_behind_the_last(tmp_path):
    config = load_workzone(overrides=["road.lanes=3"])
    network = ET.parse(build_network(config, tmp_path, CAPACITY)).getroot()
    lanes = {lane.get("id") for edge in network.iter("edge") if not edge.get("function") for lane in edge.iter("lane")}
    assert lanes and all(lane.rsplit("_", 1)[1] in ("0", "1") for lane in lanes)  # two lanes, none closed
    assert not any(lane.get("disallow") for lane in network.iter("lane"))
    routes = ET.parse(write_routes(config, load_drivers(), tmp_path, True, seed=1, capacity=True)).getroot()
    vehicles = list(routes.iter("vehicle"))
    assert {v.get("departPos") for v in vehicles} == {"last"} and {v.get("departLane") for v in vehicles} == {"0", "1"}
    window = config["simulation"]["duration"] / 3600.0
    assert abs(len(vehicles) - config["capacity"]["demand"] * window) < 4 * math.sqrt(3600.0 * window)


def lane_change(v0=20.0, v_end=22.0, duration=4.0, distance=None):
    distance = duration * (v0 + v_end) / 2 if distance is None else distance
    plan = SimpleNamespace(
        t_start=10.0, t_end=10.0 + duration,
        x_coeffs=quintic_coefficients(100.0, v0, 0.0, 100.0 + distance, v_end, 0.0, duration),
        y_coeffs=lateral_coefficients(LANE, duration),
    )  # fmt: skip
    return plan, PathFollower.from_plan(plan, 100.0, v0, 0.0, IDM, 8.0, AV["emergency_decel"])


def drive(follower, others_at, steps=200):
    """Step from t_start; others_at(k) -> list of (x, y, v, length, width). Returns (y, v, a) per step."""
    out = []
    for k in range(steps):
        a = follower.step(follower.t_start + (k + 1) * DT, DT, others_at(k), WIDTH, LENGTH, LANE)
        out.append((follower.y, follower.v, a, follower.x))
        if follower.done:
            break
    return np.array(out)


def test_on_a_free_road_it_drives_the_plan():
    plan, follower = lane_change()
    track = drive(follower, lambda k: [])
    assert follower.done and follower.held == 0
    k = np.arange(1, len(track) + 1)
    assert np.allclose(track[:, 0], [poly(plan.y_coeffs, t) for t in k * DT], atol=1e-9)
    assert np.allclose(track[:, 1], [poly(plan.x_coeffs, t, 1) for t in k * DT], atol=0.05)


def test_behind_a_stopped_car_it_stops_short_braking_within_a_cars_bound():
    _, follower = lane_change(v0=25.0, v_end=25.0)
    stopped = [(follower.x + 40.0, LANE, 0.0, 5.0, 1.8)]  # in the target lane, 40 m ahead
    track = drive(follower, lambda k: stopped, steps=400)
    gap = stopped[0][0] - stopped[0][3] - track[:, 3]
    assert gap.min() > 0.0 and track[:, 1].min() >= 0.0
    assert track[:, 2].min() >= -AV["emergency_decel"] - 1e-9
    assert not follower.done  # it waits, still beside its lane: no room ahead to finish


def test_it_holds_its_lateral_position_while_a_car_is_beside_it():
    _, follower = lane_change()

    def beside(k):  # a car in the target lane alongside for the first 2 s, then gone
        return [(follower.x + 1.0, LANE, follower.v, 5.0, 1.8)] if k < 20 else []

    track = drive(follower, beside)
    assert follower.held > 0 and follower.done
    first = track[:20, 0]
    assert first.max() + 0.5 * WIDTH < 0.5 * LANE  # its body stayed in its own lane
    assert track[-1, 0] == pytest.approx(LANE)


@pytest.mark.parametrize(
    ("y", "standing_y", "other"),
    [
        (0.7, 0.0, (0.5, LANE, None)),  # beside it in the target lane, its front just ahead
        (2.5, LANE, (0.5, LANE, None)),  # mostly over; the standing car ahead in the target lane
    ],
)
def test_no_car_beside_or_ahead_in_one_lane_hides_a_standing_one(y, standing_y, other):
    """Part-way over, a car standing 12 m ahead and another car near: it stops behind the standing
    one. (With the car beside taken as its leader, IDM's squared term of a negative gap let it
    creep on into the standing car: 6 of 8 collisions at 1800 veh/h on SUMO.)"""
    _, follower = lane_change(v0=3.0, v_end=3.0, duration=6.0)
    follower.y = y
    standing = (follower.x + 12.0, standing_y, 0.0, 5.0, 1.8)
    ahead, other_y, speed = other

    def others(k):
        return [standing, (follower.x + ahead, other_y, follower.v if speed is None else speed, 5.0, 1.8)]

    track = drive(follower, others, steps=150)
    gap = standing[0] - standing[3] - track[:, 3]
    assert gap.min() > 0.5 and track[-1, 1] == pytest.approx(0.0, abs=1e-6)


def test_it_crosses_the_lane_line_only_with_room_and_speed_and_backs_off_without():
    """Creeping at 0.1 m/s it would straddle the line for many seconds (a model without sublanes
    shows it to the target lane only once its centre is over): its body stays in its lane.
    Straddling when a fast car comes up behind in the target lane: it moves back into its lane."""
    line = 0.5 * LANE
    _, creeping = lane_change(v0=0.1, v_end=0.1, duration=6.0)
    track = drive(creeping, lambda k: [], steps=400)
    assert np.all(track[:, 0] + 0.5 * WIDTH <= line + 1e-9) and creeping.held > 0
    _, follower = lane_change(v0=8.0, v_end=8.0, duration=4.0)
    follower.y = line - 0.5 * WIDTH + 0.3  # its body 0.3 m over the line
    fast = (follower.x - 15.0, LANE, 20.0, 5.0, 1.8)  # 20 m/s, 20 m behind its front
    track = drive(follower, lambda k: [fast], steps=10)
    assert track[-1, 0] + 0.5 * WIDTH <= line + 1e-9 and track[-1, 0] < track[0, 0]


@pytest.mark.slow
def test_the_work_zone_experiment_runs_answers_every_request_and_nobody_collides(tmp_path):
    run = subprocess.run(
        ["paretolane", "experiment", "workzone", "--quick", "--jobs", "2", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    out = tmp_path / "workzone"
    with (out / "runs.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    arms = ["capacity", "capacity", "sumo", "sumo-zipper", "human", "leftmost", "pareto", "cooperative",
            "cooperative-fifo"]  # fmt: skip
    assert [row["arm"] for row in rows] == arms
    assert [row["penetration"] for row in rows[:2]] == ["0.0", "0.5"]  # C1 of HVs alone (human's) and of the mix
    for row in rows:
        assert int(row["collisions"]) == 0, row["id"]
        assert float(row["discharge_veh_h"]) > 0
        assert math.isfinite(float(row["delay_s"])) or row["arm"] == "capacity"  # (its queue outlasts a quick run)
        answered = sum(int(row[key]) for key in ("rsu_ok", "rsu_infeasible", "rsu_invalid"))
        assert answered == int(row["rsu_requests"]), row["id"]  # every request answered, none lost
    pareto, cooperative = rows[6], rows[7]
    assert int(pareto["rsu_requests"]) > 0 and int(pareto["rsu_merged"]) > 0
    assert int(cooperative["rsu_requests"]) > 0 and int(cooperative["rsu_merged"]) > 0
    assert float(rows[1]["discharge_veh_h"]) > 0  # C1
    assert (out / "heatmap_1200_0.5.png").stat().st_size > 30_000  # every arm side by side
    text = (out / "summary.md").read_text()
    assert (out / "summary.png").exists() and "| 1200 | 0.5 | pareto |" in text and "Paired difference" in text
    # a rerun into the same folder computes nothing (each run was kept as it ended) and writes the same table
    table = (out / "runs.csv").read_text()
    rerun = subprocess.run(
        ["paretolane", "experiment", "workzone", "--quick", "--out", str(tmp_path)], capture_output=True, text=True,
        timeout=600,
    )  # fmt: skip
    assert rerun.returncode == 0 and "9 already in" in rerun.stdout and "0 runs in" in rerun.stdout, rerun.stdout
    assert (out / "runs.csv").read_text() == table
    # the same run in this process, one worker: the same figures (any --jobs, the same result)
    from paretolane.experiments.common import QUICK_SOLVER
    from paretolane.experiments.workzone import QUICK_OVERRIDES
    from paretolane.offline.workzone_run import run_workzone

    config = load_workzone(overrides=[*QUICK_OVERRIDES, "demand.flow=1200.0", "demand.av_share=0.5"])
    again = run_workzone(config, load_drivers(), "pareto", 1, samples=False, planner_overrides=QUICK_SOLVER)
    for key in ("discharge_veh_h", "rsu_requests", "rsu_ok", "rsu_merged", "delay_s"):
        assert float(pareto[key]) == pytest.approx(again[key], rel=1e-12), key
    assert again["rsu_cancels_confirmed"] == again["rsu_cancelled"]  # each given-up plan reported and dropped
    advised = run_workzone(config, load_drivers(), "cooperative", 1, samples=False, planner_overrides=QUICK_SOLVER)
    assert advised["advice"].get("invite", 0) > 0  # AVs behind planned gaps were asked to open them
    assert sum(advised["advice"].values()) == advised["rsu_ok"]  # one advice (or its status) per plan
    assert advised["rsu_cancels_confirmed"] == advised["rsu_cancelled"]
    # each OK plan's followers watched beside the RSU's prediction for them
    assert advised["rsu_ok"] <= advised["braking_pairs"] <= 3 * advised["rsu_ok"]
    assert math.isfinite(advised["braking_excess_mean_ms2"]) and 0.0 <= advised["braking_beyond_1ms2_share"] <= 1.0
    assert int(rows[2]["braking_pairs"]) == 0 and rows[2]["braking_excess_mean_ms2"] == "nan"  # `sumo`: no RSU


def test_braking_against_prediction_by_hand():
    """Excess = predicted - realised hardest acceleration (positive: braked harder than predicted)."""
    from paretolane.offline.workzone_run import braking_against_prediction

    figures = braking_against_prediction([(-2.0, -2.5), (-1.0, -3.0), (-3.0, -2.0), (-1.0, -1.0)])
    assert figures["braking_pairs"] == 4
    assert figures["braking_excess_mean_ms2"] == pytest.approx((0.5 + 2.0 - 1.0 + 0.0) / 4)
    assert figures["braking_excess_p95_ms2"] == pytest.approx(np.percentile([0.5, 2.0, -1.0, 0.0], 95))
    assert figures["braking_beyond_1ms2_share"] == 0.25  # only the second: 2 m/s^2 harder
    empty = braking_against_prediction([])
    assert empty["braking_pairs"] == 0 and all(math.isnan(empty[k]) for k in empty if k != "braking_pairs")


def test_room_to_cross_the_lane_line_ahead_and_behind():
    """10 m free ahead in the target lane, and behind 2 m + 1 s of the follower's speed + its
    closing speed^2 / 8 m/s^2 (here 20 m/s behind a 10 m/s changer: 2 + 20 + 12.5 = 34.5 m)."""
    x = 100.0  # the changer's front bumper; its rear at 95 m

    def car(front, v):
        return [(front, LANE, v, 5.0, 1.8)]

    assert room_to_enter(x, 10.0, LENGTH, [], LANE)
    assert not room_to_enter(x, 10.0, LENGTH, car(x + 14.9, 10.0), LANE)  # its rear 9.9 m ahead
    assert room_to_enter(x, 10.0, LENGTH, car(x + 15.1, 10.0), LANE)
    assert not room_to_enter(x, 10.0, LENGTH, car(95.0 - 34.4, 20.0), LANE)
    assert room_to_enter(x, 10.0, LENGTH, car(95.0 - 34.6, 20.0), LANE)
    assert room_to_enter(x, 10.0, LENGTH, [(x + 1.0, 0.0, 0.0, 5.0, 1.8)], LANE)  # in its own lane: not asked
    # unseen for 3 s (a slow straddle): 2 + 60 + 12.5 = 74.5 m behind
    assert not room_to_enter(x, 10.0, LENGTH, car(95.0 - 74.4, 20.0), LANE, headway=3.0)
    assert room_to_enter(x, 10.0, LENGTH, car(95.0 - 74.6, 20.0), LANE, headway=3.0)
    # a car alongside is never room: level with it, its front just behind or just ahead
    for front in (x, x - 0.01, x - 3.0, x - 4.99, x + 0.01, x + 3.0):
        assert not room_to_enter(x, 10.0, LENGTH, car(front, 10.0), LANE), front
    # in the lane is within half a lane of its centre, either side (a car moving in or out)
    for offset in (-1.7, 1.7):
        assert not room_to_enter(x, 10.0, LENGTH, [(x + 14.9, LANE + offset, 10.0, 5.0, 1.8)], LANE), offset


def _approach(tmp_path, v0: float, gap: float, guarded: bool):
    """An AV at v0 commanded toward a car standing `gap` m ahead in its lane on real SUMO: the cooperative
    arm's way (guarded) or the first version's (its plan's speed under SUMO's default speed mode).
    Its least net gap and hardest deceleration, and whether SUMO saw a collision."""
    import libsumo as traci
    from mpc_tracker.settings import load_mpc_settings
    from paretolane.offline.workzone_run import _Run
    from vehicle_sim.onboard_guard import GuardSettings
    from vehicle_sim.sumo_backend import ANGLE, DEFAULT_SPEED_MODE, POSITION, SPEED, braking_bound

    network = build_network(load_workzone(), tmp_path, CAPACITY)  # one lane, no closure
    routes = tmp_path / "approach.rou.xml"
    routes.write_text(
        f'<routes><vType id="av" carFollowModel="IDM" accel="{AV["max_accel"]}" decel="{AV["comfort_decel"]}" '
        f'emergencyDecel="9" tau="{AV["time_headway"]}" minGap="2" length="5" width="2"/>'
        '<route id="r" edges="road0 road1"/>'
        '<vehicle id="standing" type="av" route="r" depart="0" departPos="300" departSpeed="0"/>'
        f'<vehicle id="ego" type="av" route="r" depart="0" departPos="{295.0 - gap:.3f}" departSpeed="{v0}" '
        'insertionChecks="none"/>'
        "</routes>"
    )
    traci.start(["sumo", "-n", str(network), "-r", str(routes), "--step-length", "0.1", "--no-step-log", "true",
                 "--step-method.ballistic", "true",
                 "--collision.action", "warn", "--collision.mingap-factor", "0", "--no-warnings", "true"])  # fmt: skip
    try:
        traci.simulationStep()
        for vid in ("standing", "ego"):
            traci.vehicle.subscribe(vid, (POSITION, SPEED, ANGLE))
        assert traci.vehicle.getSpeed("ego") == v0  # inserted where asked, at v0
        traci.vehicle.setSpeed("standing", 0.0)
        traci.vehicle.setSpeedMode("ego", DEFAULT_SPEED_MODE)
        guard = GuardSettings.of(load_mpc_settings())
        gaps, decels, collided = [], [], False
        for _ in range(200):
            results = traci.vehicle.getAllSubscriptionResults()
            fake = SimpleNamespace(sim={"dt": 0.1}, results=results, y0=results["ego"][POSITION][1],
                                   size={"standing": (5.0, 2.0), "ego": (5.0, 2.0)}, coord={"obstacle_length": 5.0},
                                   start=1e6, width=LANE, guard=guard)  # fmt: skip
            before = results["ego"][SPEED]
            speed = v0  # the plan keeps v0
            if guarded:  # as the cooperative arm drives it
                speed = _Run._guarded_speed(fake, "ego", v0)
                traci.vehicle.setDecel(
                    "ego", braking_bound(before, speed, 0.1, AV["comfort_decel"], guard.emergency_decel)
                )
            traci.vehicle.setSpeed("ego", speed)
            traci.simulationStep()
            collided |= bool(traci.simulation.getCollisions())
            after = traci.vehicle.getAllSubscriptionResults()
            gaps.append(after["standing"][POSITION][0] - 5.0 - after["ego"][POSITION][0])
            decels.append((before - after["ego"][SPEED]) / 0.1)
        return min(gaps), max(decels), collided
    finally:
        traci.close()


APPROACHES = [(v0, gap) for v0 in (6.0, 10.0, 14.0) for gap in (14.0, 30.0, 60.0, 120.0)]  # all stoppable at 9


@pytest.mark.parametrize(("v0", "gap"), APPROACHES)
def test_a_cooperative_changer_stops_short_of_a_standing_car(tmp_path, v0, gap):
    """The first cooperative arm drove into a car standing at the lane end: SUMO's default speed mode
    reaches a commanded speed no faster than the AV's comfortable 1.67 m/s^2. Swept over approach speed
    and gap: guarded, it never reaches the standing car; the old way collides wherever 1.67 m/s^2 from
    the start does not suffice (and at 14 m/s from 30 m, where it brakes too gently too long)."""
    least_gap, _, collided = _approach(tmp_path / "new", v0, gap, guarded=True)
    assert not collided and least_gap > 0.0
    _, _, old_collided = _approach(tmp_path / "old", v0, gap, guarded=False)
    assert old_collided == (v0 * v0 / (2 * AV["comfort_decel"]) > gap or (v0, gap) == (14.0, 30.0))


def test_a_cooperative_changer_never_brakes_beyond_a_cars_bound(tmp_path):
    """Physics first: over the same sweep no step brakes beyond 9 m/s^2. With SUMO's deceleration bound
    off (speed mode 27, the arm's first guarded mode) its IDM safe speed braked at 9.7-47 m/s^2 (14 m/s
    from 14-30 m, 10 m/s from 14-25 m); braking_bound keeps the bound, raised to 9 m/s^2 when needed."""
    hardest = max(_approach(tmp_path / f"{v0}-{gap}", v0, gap, guarded=True)[1] for v0, gap in APPROACHES)
    assert hardest <= 9.0 + 1e-6


def test_the_blocking_cause_names_every_bit_sumo_sets_toward_the_open_lane():
    import traci.constants as tc
    from paretolane.offline.workzone_run import blocking_cause

    assert blocking_cause(0) == "none"
    assert blocking_cause(tc.LCA_BLOCKED_BY_LEFT_LEADER) == "leader"
    both = tc.LCA_BLOCKED_BY_LEFT_LEADER | tc.LCA_BLOCKED_BY_LEFT_FOLLOWER | tc.LCA_OVERLAPPING
    assert blocking_cause(both | tc.LCA_LEFT | tc.LCA_TRACI) == "leader+follower+overlapping"
    assert blocking_cause(tc.LCA_BLOCKED_BY_RIGHT_LEADER) == "none"  # the other side: not the open lane
    assert blocking_cause(tc.LCA_INSUFFICIENT_SPACE | tc.LCA_INSUFFICIENT_SPEED) == "space+speed"


def test_a_crashed_run_is_listed_in_the_summary_with_how_it_ended():
    from paretolane.experiments.workzone import crashed_summary

    assert crashed_summary({}) == ""
    text = crashed_summary({"cooperative-3600-0.5-s3": "killed by SIGSEGV", "sumo-1800-0.5-s2": "killed by SIGABRT"})
    assert "## Runs that crashed (left out of every figure and pair above; a rerun runs them again)" in text
    assert text.index("| cooperative-3600-0.5-s3 | killed by SIGSEGV |") < text.index("| sumo-1800-0.5-s2 |")

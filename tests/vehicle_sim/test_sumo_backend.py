"""The SUMO backend on real SUMO (libsumo): the cross-check with the builtin simulator, AV_LC
under ParetoLane's control, the closed loop, and bad input (each run closed, also on failure)."""

from __future__ import annotations

import numpy as np
import pytest
from lc_ros.config_io import ConfigError
from mpc_tracker.settings import load_mpc_settings
from paretolane.offline.closed_loop import closed_loop_run
from rsu_planner.evaluation import predicted_braking
from rsu_planner.planner import STATUS_OK, plan
from rsu_planner.settings import load_planner_settings, prediction_overrides
from rsu_planner.state import planning_state
from vehicle_sim.engines import LINE_TOLERANCE, followers_see, scene_simulator
from vehicle_sim.parameters import load_drivers
from vehicle_sim.run import SceneSimulator
from vehicle_sim.scenario import build_scene, load_scenario
from vehicle_sim.sumo_backend import SumoError, SumoSimulator

IDM_DRIVERS = load_drivers(overrides=["av.model=idm"])  # SUMO's IDM: no constant-acceleration heuristic
ALL_IDM = ["target_lane.penetration=1.0", "backend=sumo"]


def brake(t0: float):
    return lambda t: -3.0 if t < t0 + 4.0 else 0.0


@pytest.mark.parametrize(("method", "rms_bound"), [("ballistic", 1e-6), ("euler", 0.1)])
def test_sumo_idm_platoon_equals_the_builtin_one(method, rms_bound):
    """Every target-lane vehicle on IDM, vehicle 5 braking at 3 m/s^2 for 3 s: with SUMO's
    ballistic step the two engines agree to rounding (0.0000 m/s measured); with its default
    Euler step within the issue's 0.1 m/s (0.02 measured)."""
    config = load_scenario(overrides=[*ALL_IDM, f"sumo.step_method={method}"])
    scene = build_scene(config, IDM_DRIVERS)
    builtin = SceneSimulator(scene, config)
    speeds = {"builtin": [], "sumo": []}
    with SumoSimulator(scene, config) as sumo:
        for sim in (builtin, sumo):
            sim.prescribe(4, brake(scene.state.t), scene.state.t + 1.0)
        for _ in range(600):
            builtin.advance()
            sumo.advance()
            speeds["builtin"].append(builtin.state.v.copy())
            speeds["sumo"].append(sumo.state.v.copy())
        assert sumo.collisions == [] and sumo.t == pytest.approx(scene.state.t + 60.0)
    b, s = np.array(speeds["builtin"]), np.array(speeds["sumo"])
    followers = scene.target_lane[5:]
    assert b[:, followers].min() < 16.5  # the braking wave reached them: the check is not of a cruise
    rms = np.sqrt(np.mean((b[:, followers] - s[:, followers]) ** 2, axis=0))
    assert rms.max() <= rms_bound
    assert b[-1, scene.av_lc] == 0.0 and s[-1, scene.av_lc] == 0.0  # AV_LC stopped behind the obstacles


@pytest.mark.parametrize("sublane", [0.25, 0.5, 1.75])
def test_av_lc_pose_set_from_outside_and_followers_see_it_once_its_centre_is_over(tmp_path, sublane):
    """From t_start AV_LC is where the plant puts it (road frame); SUMO's follower takes it as its
    leader from the first step its centre is over the lane line, at any sublane width (what
    `engines.followers_see` tells the RSU); the run's files are in the folder given."""
    config = load_scenario(overrides=[*ALL_IDM, f"sumo.lateral_resolution={sublane}"])
    assert followers_see(config) == ("lateral_overlap", 1.75 - LINE_TOLERANCE)
    scene = build_scene(config, IDM_DRIVERS)
    i, t0 = scene.av_lc, scene.state.t
    with SumoSimulator(scene, config, tmp_path) as sumo:
        sumo.schedule_lane_change(t0)
        x, v = float(scene.state.x[i]), float(scene.state.v[i])
        for k in range(40):  # 4 s: y from 0 to the target lane at 1 m/s (over 1.75 m from step 18), 1 m/s^2
            v += 0.1
            x += v * 0.1
            y = min(3.5, 0.1 * (k + 1))
            sumo.advance((x, y, v, 1.0))
            assert sumo.state.x[i] == pytest.approx(x, abs=1e-6) and sumo.state.v[i] == pytest.approx(v, abs=1e-6)
            assert sumo.lateral[i] == pytest.approx(y, abs=1e-6) and sumo.state.a[i] == 1.0
        assert sumo.insertion_time == pytest.approx(t0 + 1.8, abs=1e-9)
        assert sumo.sumo_lanes[i] == 1  # SUMO has it in the target lane
        sumo.finish_lane_change(3.5)
        sumo.advance()
        assert sumo.state.a[i] != 1.0  # its own IDM again
    assert (tmp_path / "road.net.xml").is_file() and (tmp_path / "scene.rou.xml").is_file()


BACKGROUND = """<routes>
  <vType id="hv_background" carFollowModel="Krauss" sigma="0" length="4.5" width="1.8" maxSpeed="33"/>
  <vType id="av_background" carFollowModel="IDM" length="5" width="2" maxSpeed="30"/>
  <flow id="hv" type="hv_background" route="road" begin="0" end="20" period="2" departLane="2" departSpeed="30"/>
  <flow id="av" type="av_background" route="road" begin="1" end="20" period="4" departLane="2" departSpeed="28"/>
</routes>
"""


def test_background_traffic_of_a_routes_file_is_published_beside_the_scene(tmp_path):
    """SUMO's flows on a third lane: published with ids from 10000 on lane 2 (y = 2 lane widths),
    roles from their vType; the scene's vehicles drive exactly as without them."""
    from vehicle_sim.lockstep import Lockstep, Timing

    from lc_msgs.msg import LaneChangePlan

    routes = tmp_path / "background.rou.xml"
    routes.write_text(BACKGROUND)
    plain = load_scenario(overrides=[*ALL_IDM, "sumo.extra_lanes=1"])
    busy = load_scenario(overrides=[*ALL_IDM, "sumo.extra_lanes=1", f"sumo.routes={routes}"])
    scene = build_scene(plain, IDM_DRIVERS)
    speeds = []
    for config in (plain, busy):
        with SumoSimulator(scene, config) as sumo:
            sumo.prescribe(4, brake(scene.state.t), scene.state.t + 1.0)
            for _ in range(200):
                sumo.advance()
            speeds.append(sumo.state.v.copy())
            background = sumo.background_columns()
    assert np.array_equal(speeds[0], speeds[1])
    ids, lanes, roles = background[:3]
    assert np.array_equal(ids, 10000 + np.arange(len(ids))) and len(ids) >= 12 and np.all(lanes == 2)  # 15 departures
    assert np.allclose(background[4], 7.0) and sorted(set(roles.tolist())) == [0, 1]
    timing = Timing(publish_lead=0.0, tail=0.5, infeasible_hold=1.0, replan_interval=0.4, step_timeout=2.0,
                    wheelbase=2.8)  # fmt: skip
    run = Lockstep(busy, IDM_DRIVERS, timing, 1 << 16, print, print)
    try:
        for _ in range(30):  # the lane change refused (INFEASIBLE): AV_LC keeps its lane, asks again
            columns = run.outbox().columns
            if run.waiting_for() is not None:
                run.on_plan(
                    LaneChangePlan(status=LaneChangePlan.STATUS_INFEASIBLE, request_id=run.request_id, vehicle_id=0,
                                   t0=run.t_ns / 1e9, reason="test")
                )  # fmt: skip
            run.advance()
        published = dict(zip(columns["id"].tolist(), columns["lane"].tolist(), strict=True))
        assert published[10000] == published[10001] == 2 and published[0] == 1 and published[11] == 0
    finally:
        run.close()
    bad = tmp_path / "bad.rou.xml"
    bad.write_text(BACKGROUND.replace('departLane="2"', 'departLane="1"'))
    on_scene_lane = load_scenario(overrides=[*ALL_IDM, "sumo.extra_lanes=1", f"sumo.routes={bad}"])
    with pytest.raises(SumoError, match="departed on lane 1"):
        SumoSimulator(scene, on_scene_lane)
    with pytest.raises(ConfigError, match=r"sumo\.routes: /nonexistent\.rou\.xml: no such file"):
        SumoSimulator(scene, load_scenario(overrides=[*ALL_IDM, "sumo.routes=/nonexistent.rou.xml"]))


def test_extra_lanes_filled_at_t0_by_density():
    """10 vehicles per km on a third lane along the whole built road, at 30 m/s, both roles,
    published beside the scene; the scene's vehicles are where the scenario put them."""
    config = load_scenario(overrides=[*ALL_IDM, "sumo.extra_lanes=1", "sumo.background_density=10"])
    scene = build_scene(config, IDM_DRIVERS)
    with SumoSimulator(scene, config) as sumo:  # (the start checks the scene's positions)
        ids, lanes, roles, x = sumo.background_columns()[:4]
        length_km = (sumo.road.ends[-1] - sumo.road.starts[0]) / 1000.0
        assert abs(len(ids) - 10 * length_km) <= 2 and np.all(lanes == 2) and set(roles.tolist()) == {0, 1}
        assert x.min() < scene.state.x.min() and x.max() > scene.state.x.max()  # along the whole road
        assert np.all(sumo.background_columns()[6] == 30.0)


def test_a_scene_sumo_makes_from_its_own_traffic():
    """scenario_sumo_native.yaml: SUMO's flows from its time 0; at t0 "ego" becomes AV_LC, the
    lane-1 vehicles the target lane front to back (roles from their vType), the two standing on
    lane 0 the stopped vehicles; flows after t0 are published beside the scene."""
    from vehicle_sim.lockstep import Lockstep, Timing
    from vehicle_sim.scenario import ROLE_AV_LC, ROLE_OBSTACLE, scenario_file

    config = load_scenario(scenario_file("sumo_native"))
    drivers = load_drivers()
    with SumoSimulator.from_sumo(config, drivers) as sumo:
        scene = sumo.scene
        assert scene.state.t == 60.0 and sumo.ids[scene.av_lc] == "ego" and scene.roles[scene.av_lc] == ROLE_AV_LC
        target = scene.target_lane
        assert len(target) > 20 and np.all(np.diff(scene.state.x[target]) < 0)  # front to back
        assert scene.ids[target].tolist() == list(range(1, len(target) + 1))
        assert {sumo.ids[i].split(".")[0] for i in target} == {"av", "hv"}
        assert scene.ids[scene.obstacles].tolist() == [1000, 1001] and np.all(
            scene.roles[scene.obstacles] == ROLE_OBSTACLE
        )
        assert np.all(scene.state.v[scene.obstacles] == 0.0)
        assert (
            scene.state.x[target[scene.follower]]
            < scene.state.x[scene.av_lc]
            < scene.state.x[target[scene.follower - 1]]
        )
        for _ in range(50):
            sumo.advance()
        ids, lanes = sumo.background_columns()[:2]
        assert len(ids) >= 1 and np.all(lanes == 0)  # the flows' later vehicles, on the target lane
    for av_lc, message in (("nobody", "'nobody' is not a vehicle in SUMO at t0"), ("av.3", "is on lane 1 at t0")):
        other = load_scenario(scenario_file("sumo_native"), [f"sumo.av_lc={av_lc}"])
        with pytest.raises(SumoError, match=message):
            SumoSimulator.from_sumo(other, drivers)
    with pytest.raises(ConfigError, match=r"sumo\.routes: \(empty\); sumo\.scene 'sumo' needs"):
        load_scenario(scenario_file("sumo_native"), ["sumo.routes=''"])
    with pytest.raises(ConfigError, match="publish_lead"):
        Lockstep(config, drivers, Timing(2.0, 0.5, 1.0, 0.4, 2.0, 2.8), 1 << 16, print, print)


def test_a_collision_sumo_detects_is_an_event():
    """AV_LC driven from outside straight on at 20 m/s into the stopped vehicle 100 m ahead: SUMO's
    collisions (any overlap) become CollisionEvents, once per pair: AV_LC into vehicle 1000, then
    (driven on through it) into 1001."""
    config = load_scenario(overrides=ALL_IDM)
    scene = build_scene(config, IDM_DRIVERS)
    i, t0 = scene.av_lc, scene.state.t
    with SumoSimulator(scene, config) as sumo:
        sumo.schedule_lane_change(t0)
        x = float(scene.state.x[i])
        for _ in range(60):
            x += 2.0
            sumo.advance((x, 0.0, 20.0, 0.0))
        gap = scene.state.x[scene.obstacles[0]] - scene.params.length[scene.obstacles[0]] - scene.state.x[i]
        assert [(e.follower_id, e.leader_id) for e in sumo.collisions] == [(0, 1000), (0, 1001)]
        assert sumo.collisions[0].t == pytest.approx(t0 + 0.1 * np.ceil(gap / 2.0 - 1e-9), abs=0.11)


def _plan_and_run_on_sumo(config: dict, plan_config: dict):
    """(planning state, predicted follower braking, log): the RSU plans in `plan_config`'s world
    and the plan is driven on SUMO (`config`) from the same scene."""
    drivers = load_drivers()
    settings = load_planner_settings(overrides=prediction_overrides(drivers))
    scene = build_scene(config, drivers)
    state = planning_state(scene, plan_config, settings)
    result = plan(state, settings)
    assert result.status == STATUS_OK
    decisions = result.selected.decisions
    log = closed_loop_run(scene, config, state, decisions, load_mpc_settings(), state.t0 + 20, follow_after=True)
    return state, predicted_braking(state, decisions), log


@pytest.mark.parametrize("distance", [15.0, 20.0, 25.0, 30.0])  # AV_LC's start ahead of the gap's follower (m)
def test_on_sumo_the_rsu_predicts_the_follower_braking_sumo_drives(distance):
    """The RSU plans in SUMO's world (its IDM for the AVs, a changer seen once its centre is over):
    the first follower within 0.3 m/s^2 of its predicted hardest braking, none more than 0.3 m/s^2
    harder than predicted or beyond the planner's follower limit by more, the onboard layer never
    acting; AV_LC arrives and no car does what a car cannot. (With a plan exactly on the line at a
    step counted as not yet over, SUMO saw the tracked car a step earlier: -4.55 against -3.91.)"""
    config = load_scenario(overrides=["backend=sumo", f"lane_change.distance_to_follower={distance}"])
    state, predicted, log = _plan_and_run_on_sumo(config, config)
    assert (state.insertion_rule, state.insertion_offset, state.own_leader_rule) == (
        "lateral_overlap",
        1.75 - LINE_TOLERANCE,
        "t_start",
    )
    realised = {v: float(log.a[:, log.column(v)].min()) for v in predicted}
    first = int(state.follower_ids[0])
    assert not log.guard, log.guard[:2]
    assert realised[first] == pytest.approx(predicted[first], abs=0.3), (realised, predicted)
    assert all(realised[v] >= predicted[v] - 0.3 for v in predicted), (realised, predicted)
    assert min(realised.values()) > -load_planner_settings()["constraints"]["follower_decel_max"] - 0.3
    assert log.y_front[-1, log.column(0)] == pytest.approx(3.5, abs=0.05)  # arrived in the target lane
    assert log.a.min() >= -9.0 - 1e-9 and np.all(log.v >= 0)


def test_a_plan_made_in_the_builtin_world_is_an_emergency_on_sumo():
    """Why the RSU predicts SUMO's world: the builtin world's plan (ACC followers that see AV_LC from
    t_start) driven on SUMO makes follower 11 brake at the 9 m/s^2 bound (it predicted -2.79)."""
    config = load_scenario(overrides=["backend=sumo"])
    _, predicted, log = _plan_and_run_on_sumo(config, load_scenario())
    assert predicted[11] > -3.0
    assert log.a[:, log.column(11)].min() == pytest.approx(-9.0, abs=1e-6)


def test_engine_choice_and_one_instance_per_process():
    config = load_scenario(overrides=ALL_IDM)
    scene = build_scene(config, IDM_DRIVERS)
    assert isinstance(scene_simulator(scene, load_scenario()), SceneSimulator)
    first = scene_simulator(scene, config)
    try:
        assert isinstance(first, SumoSimulator)
        with pytest.raises(SumoError, match="already open"):
            SumoSimulator(scene, config)
    finally:
        first.close()
    first.close()  # idempotent
    SumoSimulator(scene, config).close()  # a new run once the first is closed


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        (["sumo.network=/nonexistent/road.net.xml"], r"sumo.network: /nonexistent/road.net.xml: no such file"),
        (["sumo.network=/nonexistent/road.nod.xml", "sumo.edges=x.edg.xml"], r"sumo.network: /nonexistent/road.nod"),
        (["sumo.network=/nonexistent/road.nod.xml"], r"sumo.edges: \(empty\): a .nod.xml network"),
        (["sumo.network=road.osm"], r"sumo.network: road.osm: allowed a .net.xml"),
    ],
)
def test_bad_network_is_a_config_error_naming_it(overrides, message):
    config = load_scenario(overrides=[*ALL_IDM, *overrides])
    scene = build_scene(config, IDM_DRIVERS)
    with pytest.raises(ConfigError, match=message):
        SumoSimulator(scene, config)
    SumoSimulator(scene, load_scenario(overrides=ALL_IDM)).close()  # nothing left open


def test_network_without_the_target_lane_and_unsupported_options(tmp_path):
    nodes, edges = tmp_path / "one.nod.xml", tmp_path / "one.edg.xml"
    nodes.write_text('<nodes><node id="a" x="-9000" y="0"/><node id="b" x="20000" y="0"/></nodes>\n')
    edges.write_text('<edges><edge id="road" from="a" to="b" numLanes="1" width="3.5"/></edges>\n')
    config = load_scenario(overrides=[*ALL_IDM, f"sumo.network={nodes}", f"sumo.edges={edges}"])
    scene = build_scene(config, IDM_DRIVERS)
    with pytest.raises(ConfigError, match=r"sumo.route: \(empty\) and .* is not a built road"):
        SumoSimulator(scene, config, tmp_path / "run")
    config = load_scenario(overrides=[*ALL_IDM, f"sumo.network={nodes}", f"sumo.edges={edges}", "sumo.route=road"])
    with pytest.raises(ConfigError, match=r"has 1 lane.*target lane needs 2"):
        SumoSimulator(scene, config, tmp_path / "run")
    (tmp_path / "broken.net.xml").write_text("<net><edge")
    broken = load_scenario(overrides=[*ALL_IDM, f"sumo.network={tmp_path / 'broken.net.xml'}"])
    with pytest.raises(ConfigError, match=r"broken\.net\.xml: not a SUMO network"):
        SumoSimulator(scene, broken)
    with SumoSimulator(scene, load_scenario(overrides=ALL_IDM), tmp_path / "built"):
        pass  # a network of the right shape, then asked for an edge it does not have
    built = tmp_path / "built" / "road.net.xml"
    other_edge = load_scenario(overrides=[*ALL_IDM, f"sumo.network={built}", "sumo.route=road0 motorway"])
    with pytest.raises(ConfigError, match="'motorway' is not an edge of"):
        SumoSimulator(scene, other_edge)
    with SumoSimulator(scene, load_scenario(overrides=[*ALL_IDM, f"sumo.network={built}"])) as given:
        assert given.network == built  # a given .net.xml is used as it is
    short = load_scenario(overrides=[*ALL_IDM, "duration=301", "sumo.road_ahead_margin=0"])  # road for 1 s
    with SumoSimulator(build_scene(short, IDM_DRIVERS), short) as sumo, pytest.raises(SumoError, match="left SUMO"):
        for _ in range(100):
            sumo.advance()
    with pytest.raises(ConfigError, match="upstream_joiner"):
        load_scenario(overrides=[*ALL_IDM, "fault.kind=upstream_joiner"])
    with pytest.raises(ConfigError, match="stage1_leader"):
        load_scenario(overrides=[*ALL_IDM, "lane_change.stage1_leader=target_leader"])


def test_more_lane_changers_are_checked_and_each_runs_its_own_protocol():
    """lane_change.more_lane_changers: refused off SUMO, out of order, too close, with receding
    replans; on SUMO each further lane changer asks at t0 beside AV_LC and waits for its own plan."""
    from vehicle_sim.lockstep import Lockstep, Timing
    from vehicle_sim.scenario import ROLE_AV_LC, scenario_file

    from lc_msgs.msg import LaneChangePlan

    two = "lane_change.more_lane_changers=[30.0]"
    for overrides, message in (
        ([two], "needs backend 'sumo'"),
        (["backend=sumo", "lane_change.more_lane_changers=[30.0, 35.0]"], r"\[1\]: 35 m is 5 m behind"),
        (["backend=sumo", "lane_change.more_lane_changers=['x']"], "a list of distances"),
    ):
        with pytest.raises(ConfigError, match=message):
            load_scenario(overrides=overrides)
    config = load_scenario(scenario_file("sumo_two_lane_changers"))
    timing = Timing(publish_lead=0.0, tail=0.5, infeasible_hold=1.0, replan_interval=0.4, step_timeout=2.0,
                    wheelbase=2.8)  # fmt: skip
    with pytest.raises(ConfigError, match="replans one lane changer"):
        Lockstep(config, IDM_DRIVERS, Timing(**{**timing.__dict__, "receding_interval": 0.5}), 1 << 16, print, print)
    run = Lockstep(config, IDM_DRIVERS, timing, 1 << 16, print, print)
    try:
        out = run.outbox()
        assert [(r.vehicle_id, r.request_id) for r in out.requests] == [(0, (1 << 16) + 1), (1500, (1 << 16) + 2)]
        roles = dict(zip(out.columns["id"].tolist(), out.columns["role"].tolist(), strict=True))
        assert roles[0] == roles[1500] == ROLE_AV_LC
        answer = LaneChangePlan(status=LaneChangePlan.STATUS_INFEASIBLE, request_id=run.request_id, vehicle_id=0,
                                t0=run.t_ns / 1e9, reason="test")  # fmt: skip
        run.on_plan(answer)
        assert run.waiting_for() == f"plan on /rsu/plan for request {(1 << 16) + 2} (vehicle 1500)"
        answer.request_id, answer.vehicle_id = (1 << 16) + 2, 1500
        run.on_plan(answer)
        assert run.waiting_for() is None and run.advance()
    finally:
        run.close()


def test_sumo_is_driven_by_the_names_sumo_backend_defines():
    """SUMO's variable ids and modes are named once, in sumo_backend, from SUMO's own
    traci.constants: every subscription and mode set anywhere passes those names, never a
    number written again (a second copy of the codes drifted from the first before)."""
    import ast

    from conftest import REPO_ROOT
    from traci import constants

    from vehicle_sim import sumo_backend

    ids = ("POSITION", "SPEED", "ACCELERATION", "ANGLE", "LANE_INDEX")
    assert [getattr(sumo_backend, name) for name in ids] == [getattr(constants, f"VAR_{name}") for name in ids]
    written_again, callers = [], set()
    for path in (REPO_ROOT / "src").glob("*/*/**/*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            name = getattr(getattr(node, "func", None), "attr", None)
            if isinstance(node, ast.Call) and name in ("subscribe", "setSpeedMode", "setLaneChangeMode"):
                callers.add(path.name)
                if any(
                    isinstance(n, ast.Constant) and isinstance(n.value, int) for a in node.args for n in ast.walk(a)
                ):
                    written_again.append(f"{path.relative_to(REPO_ROOT)}:{node.lineno}")
    assert written_again == [] and {"sumo_backend.py", "workzone_run.py"} <= callers


@pytest.mark.parametrize(("v_next", "bound"), [(10.0, 1.67), (9.833, 1.67), (9.832, 9.0), (9.0, 9.0), (12.0, 1.67)])
def test_the_braking_bound_is_raised_only_for_a_step_that_brakes_harder_than_decel(v_next, bound):
    """From 10 m/s in 0.1 s: up to 1.67 m/s^2 of braking (to 9.833 m/s) SUMO keeps the type's decel;
    harder, the bound is the layer's 9 m/s^2 (what the command needs is then let through)."""
    from vehicle_sim.sumo_backend import braking_bound

    assert braking_bound(10.0, v_next, 0.1, 1.67, 9.0) == bound

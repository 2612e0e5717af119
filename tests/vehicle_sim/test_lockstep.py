"""The simulator's lockstep protocol without DDS (vehicle_sim.lockstep): what it publishes, what it
waits for, when it times out, which plans and commands it takes, when the run ends."""

from __future__ import annotations

import math

import pytest
from vehicle_sim.lockstep import Lockstep, MissingInputError, Timing
from vehicle_sim.parameters import load_drivers
from vehicle_sim.scenario import load_scenario

from lc_msgs.msg import ControlCommand, LaneChangePlan
from lc_ros import messages

PREFIX = 5 << 16
TIMING = Timing(publish_lead=0.3, tail=0.5, infeasible_hold=1.0, replan_interval=0.4, step_timeout=2.0, wheelbase=2.8)
CONFIG, DRIVERS = load_scenario(), load_drivers()


def lockstep(**timing) -> tuple[Lockstep, list[str]]:
    lines: list[str] = []
    t = Timing(**{**TIMING.__dict__, **timing})
    return Lockstep(CONFIG, DRIVERS, t, PREFIX, lines.append, lines.append), lines


def plan_for(run: Lockstep, status=LaneChangePlan.STATUS_OK, **fields):
    msg = LaneChangePlan(status=status, request_id=run.request_id, vehicle_id=0, t0=run.t_ns / 1e9, reason="r")
    msg.t_start, msg.t_end = msg.t0, msg.t0 + 1.0
    x0 = float(run.sim.state.x[run.scene.av_lc])
    msg.x_coeffs, msg.y_coeffs = [x0, 20.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 35.0, -52.5, 21.0]
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def command_for(run: Lockstep, t_ns: int | None = None, **fields):
    msg = ControlCommand(vehicle_id=0, acceleration=0.5, steering_angle=0.01)
    msg.header.stamp = messages.stamp(run.t_ns if t_ns is None else t_ns)
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def test_the_warm_up_end_then_the_request_at_t0():
    run, _ = lockstep()
    first = run.outbox()  # 0.3 s before t0: the target lane only, no request
    assert (
        first.t_ns == messages.ns_from_seconds(299.7)
        and first.requests == []
        and set(first.columns["id"]) == set(range(1, 21))
    )
    assert run.waiting_for() is None and run.advance() and run.advance() and run.advance()
    at_t0 = run.outbox()
    assert at_t0.t_ns == messages.ns_from_seconds(300.0) and 0 in at_t0.columns["id"]  # AV_LC has entered
    [request] = at_t0.requests
    assert request.request_id == PREFIX + 1 and request.vehicle_id == 0
    assert run.waiting_for() == "plan on /rsu/plan for request 327681 at t0 = 300.00 s"
    with pytest.raises(RuntimeError, match="while waiting"):
        run.advance()


def at_t0(**timing) -> tuple[Lockstep, list[str]]:
    run, lines = lockstep(publish_lead=0.0, **timing)
    run.outbox()
    return run, lines


def test_a_missing_plan_times_out_naming_it():
    run, _ = at_t0()
    run.timed_out(10.0)
    run.timed_out(11.9)
    with pytest.raises(MissingInputError, match=r"no plan on /rsu/plan for request \d+ at t0 = 300.00 s within 2 s"):
        run.timed_out(12.1)


def test_only_the_answer_to_the_outstanding_request_for_av_lc_is_taken():
    run, _ = at_t0()
    run.on_plan(plan_for(run, request_id=run.request_id - 1))  # an earlier request's (a latched leftover)
    run.on_plan(plan_for(run, vehicle_id=9))
    run.on_plan(plan_for(run, t_start=math.nan))
    assert run.plan is None and set(run.rejections.counts) == {
        "plan for another request",
        "plan for another vehicle",
        "plan: non-finite t_start",
    }
    run.on_plan(plan_for(run))
    assert run.plan is not None and run.sim.t_start == pytest.approx(300.0)
    assert run.waiting_for() == "control command on /av_lc/control for t = 300.00 s"  # stage 2 from t0


def test_commands_drive_av_lc_and_the_run_ends_tail_after_t_end():
    run, lines = at_t0()
    run.on_plan(plan_for(run))
    run.on_command(command_for(run, t_ns=run.t_ns - messages.ns_from_seconds(0.1)))  # a past step's
    run.on_command(command_for(run, acceleration=math.inf))
    run.on_command(command_for(run, vehicle_id=4))
    assert run.waiting_for() is not None and run.rejections.total == 3
    steps = 0
    while True:
        run.outbox()
        if run.waiting_for() is not None:
            run.on_command(command_for(run))
        if not run.advance():
            break
        steps += 1
    assert steps == 15 and run.t_ns == messages.ns_from_seconds(301.5)  # t_end 301 + tail 0.5
    assert any("plan: t_start 300.0 s, t_end 301.0 s" in line for line in lines)
    assert run.vehicle[1] > 0.1 and run.sim.y_av_lc == run.vehicle[1]  # the steering moved AV_LC over


def test_infeasible_keeps_the_lane_asks_again_and_ends_after_the_hold():
    run, lines = at_t0()
    first = run.request_id
    run.on_plan(plan_for(run, status=LaneChangePlan.STATUS_INFEASIBLE))
    requests = []
    while run.advance():
        out = run.outbox()
        for r in out.requests:
            requests.append((out.t_ns, r.request_id))
            run.on_plan(plan_for(run, status=LaneChangePlan.STATUS_INFEASIBLE))
        assert run.waiting_for() is None  # AV_LC keeps its lane: no command is ever needed
    assert requests == [(messages.ns_from_seconds(300.4), first + 1), (messages.ns_from_seconds(300.8), first + 2)]
    assert run.t_ns == messages.ns_from_seconds(301.0) and run.sim.t_start is None  # infeasible_hold 1 s
    assert any("no feasible plan at t = 300.0 s: r; AV_LC keeps its lane" in line for line in lines)


def test_an_upstream_joiner_is_published_on_the_ramp_then_in_the_target_lane():
    """The joiner (fault upstream_joiner) is in every state, on the ramp (lane 2, y = 2 lane widths)
    until its join, from the step after it in the target lane."""
    config = load_scenario(overrides=["fault.kind=upstream_joiner", "fault.join_after=0.5"])
    run = Lockstep(config, DRIVERS, Timing(**{**TIMING.__dict__, "publish_lead": 0.0}), PREFIX, print, print)
    width = config["lane_change"]["lane_width"]
    lanes = []
    outbox = run.outbox()
    run.on_plan(plan_for(run))
    while run.t_ns <= messages.ns_from_seconds(300.8):
        columns = outbox.columns
        k = list(columns["id"]).index(2000)
        lanes.append((round(outbox.t_ns / 1e9, 1), int(columns["lane"][k]), float(columns["y"][k])))
        if run.waiting_for() is not None:
            run.on_command(command_for(run))
        assert run.advance()
        outbox = run.outbox()
    ramp, target = [(t, 2, 2 * width) for t in (300.0, 300.1, 300.2, 300.3, 300.4, 300.5)], [(300.6, 0, width)]
    assert lanes[:7] == ramp + target and all(entry[1:] == (0, width) for entry in lanes[6:])


def test_a_watchdog_needs_the_fallbacks_settings_and_acts_only_below_the_step_timeout():
    from lc_ros.config_io import ConfigError

    with pytest.raises(ConfigError, match="watchdog: 1 s needs the fallback's settings"):
        lockstep(watchdog=1.0)  # no FallbackSettings given
    run, _ = at_t0()
    run.timing = Timing(**{**TIMING.__dict__, "watchdog": 5.0})  # at or above step_timeout 2 s: never acts
    run.timed_out(10.0)
    with pytest.raises(MissingInputError, match="within 2 s"):
        run.timed_out(12.1)


def test_a_silent_rsu_lets_the_run_go_on_with_av_lc_in_its_lane():
    from vehicle_sim.fallback import FallbackSettings
    from vehicle_sim.onboard_guard import GuardSettings

    fallback = FallbackSettings(2.0, 1.0, 0.5, 0.1, GuardSettings(True, 6.0, 6.0, 2.0, 9.0, 0.1))
    lines: list[str] = []
    t = Timing(**{**TIMING.__dict__, "publish_lead": 0.0, "watchdog": 1.0})
    run = Lockstep(CONFIG, DRIVERS, t, PREFIX, lines.append, lines.append, None, fallback)
    run.outbox()
    run.timed_out(10.0)
    run.timed_out(10.9)  # within the watchdog: still waiting
    assert run.waiting_for() is not None and run.events == []
    run.timed_out(11.1)
    assert run.waiting_for() is None and run.rsu_silent
    assert run.events == ["t = 300.00 s: no plan within the 1 s watchdog: the RSU is silent; AV_LC keeps its lane "
                          "and asks no more"]  # fmt: skip
    while run.advance():
        assert run.outbox().requests == []  # it asks no more
    assert run.t_ns == messages.ns_from_seconds(301.0)  # the infeasible hold, then the end

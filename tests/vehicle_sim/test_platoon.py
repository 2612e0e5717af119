"""Platoon stepping: reaction delay, equilibria, braking, collisions, batch = single, reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from vehicle_sim.numba_threads import threads as numba_threads
from vehicle_sim.parameters import AV, EXTERNAL, HV, driver_params, idm_params, lcm_params, load_drivers
from vehicle_sim.platoon import PlatoonState, ReactionHistory, collisions, start_history, step
from vehicle_sim.scalar_platoon import ScalarPlatoon

from vehicle_sim import car_following as cf

DT = 0.1


def platoon_at_equilibrium(models, v=25.0, drivers=None):
    drivers = load_drivers() if drivers is None else drivers
    params = driver_params(models, drivers)
    idm, lcm = idm_params(drivers), lcm_params(drivers)
    spacing = [
        cf.idm_equilibrium_gap(v, idm) + 5.0 if m == AV else cf.lcm_equilibrium_spacing(v, 5.0, lcm) for m in models
    ]
    x = -np.concatenate([[0.0], np.cumsum(spacing[1:])])
    n = len(models)
    params.model = params.model.copy()
    params.model[0] = EXTERNAL
    return (
        PlatoonState(0.0, x, np.full(n, v), np.zeros(n), np.zeros(n)),
        params,
        np.arange(-1, n - 1),
    )


def test_reaction_history_interpolates_between_steps():
    # tau = 0.25 s with dt = 0.1: the response 2.5 steps ago, halfway between 2 and 3 back
    history = ReactionHistory.filled(DT, np.array([0.25]), np.array([0.0]), np.array([0.0]))
    for k in range(1, 6):
        history.push(np.array([float(k)]), np.array([0.0]))
    response, _ = history.delayed()
    assert response[0] == pytest.approx(5 - 2.5)
    exact = ReactionHistory.filled(DT, np.array([0.3]), np.array([0.0]), np.array([0.0]))
    for k in range(1, 6):
        exact.push(np.array([float(k)]), np.array([0.0]))
    assert exact.delayed()[0][0] == pytest.approx(2.0)


def test_equilibrium_platoon_stays_there():
    state, params, leader = platoon_at_equilibrium([AV, HV] * 5)
    x0 = state.x.copy()
    history = start_history(state, params, leader, DT)
    for _ in range(1000):
        state, hit = step(state, params, leader, history, DT)
        assert not hit.any()
    assert np.allclose(state.v, 25.0, atol=1e-9)
    assert np.allclose(np.diff(state.x), np.diff(x0), atol=1e-6)


@pytest.mark.parametrize("models", [[AV, HV, AV, HV, AV, HV, HV, AV], [HV, AV, HV, HV, AV, HV, AV, AV]])
def test_emergency_brake_no_collision(models):
    state, params, leader = platoon_at_equilibrium(models)
    history = start_history(state, params, leader, DT)
    external = np.zeros(state.x.shape)
    external[0] = -8.0  # the leader brakes at 8 m/s^2 to a stop
    min_gap = np.inf
    for _ in range(800):
        state, hit = step(state, params, leader, history, DT, external)
        assert not hit.any(), "collision under an emergency brake with default parameters"
        assert (state.v >= 0).all()
        min_gap = min(min_gap, float(np.min(state.x[:-1] - state.x[1:] - params.length[:-1])))
    assert np.allclose(state.v, 0.0, atol=1e-6)
    print(f"emergency brake: minimum net gap {min_gap:.2f} m")
    assert min_gap > 0


def test_collision_detected_not_clamped():
    state, params, leader = platoon_at_equilibrium([AV, HV])
    state.x[1] = state.x[0] - 4.0  # spacing 4 m < length 5 m
    assert collisions(state.x, params, leader).tolist() == [False, True]


def test_batch_equals_single_platoons():
    state, params, leader = platoon_at_equilibrium([AV, HV, AV, HV, HV])
    external = np.zeros((3, 5))
    external[:, 0] = [-3.0, 0.0, 1.0]
    batch = PlatoonState(0.0, *(np.repeat(a[None], 3, axis=0) for a in (state.x, state.v, state.a, state.jerk)))
    history = start_history(batch, params, leader, DT)
    singles = [state.copy() for _ in range(3)]
    single_histories = [start_history(s, params, leader, DT) for s in singles]
    for _ in range(200):
        batch, _ = step(batch, params, leader, history, DT, external)
        for c in range(3):
            singles[c], _ = step(singles[c], params, leader, single_histories[c], DT, external[c])
    for c in range(3):
        assert np.array_equal(batch.x[c], singles[c].x) and np.array_equal(batch.jerk[c], singles[c].jerk)


@pytest.mark.parametrize("reaction_time", [0.05, 0.25, 0.75, 1.0])
def test_prescribed_leader_run_equals_the_simulators_steps(reaction_time):
    """platoon.run_with_prescribed_leader (the planner's whole horizon in one call) gives the
    positions, speeds, accelerations and jerks of platoon.step, step after step, bit for bit."""
    from vehicle_sim.platoon import run_with_prescribed_leader

    drivers = load_drivers(overrides=[f"hv.reaction_time={reaction_time}"])
    # an ACC vehicle right behind the prescribed leader: it reads the leader's latest acceleration
    state, params, leader = platoon_at_equilibrium([AV, AV, HV, AV, HV], drivers=drivers)
    batch = PlatoonState(0.0, *(np.repeat(a[None], 3, axis=0) for a in (state.x, state.v, state.a, state.jerk)))
    batch.a[:, 0] = [0.5, -1.0, -4.0]  # the leaders' accelerations at t_0 differ from the steady start
    steps = 80
    lead_a = np.where(np.arange(steps + 1)[None, :] < 30, batch.a[:, :1], [[0.0], [1.0], [0.0]])
    lead_v = batch.v[:, :1] + DT * np.concatenate([np.zeros((3, 1)), np.cumsum(lead_a[:, :-1], axis=1)], axis=1)
    lead_x = batch.x[:, :1] + DT * np.concatenate([np.zeros((3, 1)), np.cumsum(lead_v[:, :-1], axis=1)], axis=1)
    stepped, history = batch, start_history(batch, params, leader, DT)
    xs, vs, accels, jerks = [stepped.x], [stepped.v], [], []
    for k in range(steps):
        external = np.zeros((3, 5))
        external[:, 0] = lead_a[:, k]
        stepped, _ = step(stepped, params, leader, history, DT, external)
        accels.append(stepped.a.copy())
        jerks.append(stepped.jerk)
        # as the simulator sets AV_LC's: position, speed and acceleration at the end of the step
        stepped.x[:, 0], stepped.v[:, 0], stepped.a[:, 0] = lead_x[:, k + 1], lead_v[:, k + 1], lead_a[:, k + 1]
        xs.append(stepped.x)
        vs.append(stepped.v)
    run = run_with_prescribed_leader(batch, params, leader, DT, lead_x, lead_v, lead_a)
    for got, want in zip(run, (xs, vs, accels, jerks), strict=True):
        assert np.array_equal(got, np.stack(want, axis=1))
    assert np.abs(run[3][:, :, 1:]).max() > 0.1  # the followers do react
    # its platoons run in parallel threads: one thread gives the same bits
    with numba_threads(1):
        alone = run_with_prescribed_leader(batch, params, leader, DT, lead_x, lead_v, lead_a)
    assert all(np.array_equal(a, b) for a, b in zip(run, alone, strict=True))


def test_prescribed_leader_runs_set_up_once_equal_runs_set_up_afresh():
    """`PrescribedLeaderRuns` (the planner's set-up, made once per state): each run from it equals
    a run set up afresh, also after other runs wrote their histories (every run starts from
    the steady past), and `hold_last` adds t_K's a and jerk as the last step's."""
    from vehicle_sim.platoon import PrescribedLeaderRuns, run_with_prescribed_leader

    state, params, leader = platoon_at_equilibrium([AV, HV, AV, HV])
    batch = PlatoonState(0.0, *(np.repeat(a[None], 2, axis=0) for a in (state.x, state.v, state.a, state.jerk)))
    runs = PrescribedLeaderRuns(batch, params, leader, DT, batch.x.shape)
    steps = 60
    for braking in (-3.0, 1.0, -6.0):
        lead_a = np.where(np.arange(steps + 1)[None, :] < 20, [[braking], [0.5 * braking]], 0.0)
        lead_v = batch.v[:, :1] + DT * np.concatenate([np.zeros((2, 1)), np.cumsum(lead_a[:, :-1], axis=1)], axis=1)
        lead_x = batch.x[:, :1] + DT * np.concatenate([np.zeros((2, 1)), np.cumsum(lead_v[:, :-1], axis=1)], axis=1)
        fresh = run_with_prescribed_leader(batch, params, leader, DT, lead_x, lead_v, lead_a)
        assert all(np.array_equal(a, b) for a, b in zip(runs(batch, lead_x, lead_v, lead_a), fresh, strict=True))
        x, v, a, jerk = runs(batch, lead_x, lead_v, lead_a, hold_last=True)
        assert np.array_equal(x, fresh[0]) and np.array_equal(v, fresh[1])
        for held, plain in ((a, fresh[2]), (jerk, fresh[3])):
            assert held.shape == (2, steps + 1, 4)
            assert np.array_equal(held[:, :-1], plain) and np.array_equal(held[:, -1], plain[:, -1])


def test_the_simulators_step_keeps_every_vehicles_reaction_history():
    """A vehicle may change model (a joiner, AV_LC): the simulator's step writes every
    vehicle's LCM response and rate, an AV's and the prescribed one's included."""
    from vehicle_sim.platoon import Leaders, lcm_response_and_rate

    state, params, leader = platoon_at_equilibrium([AV, AV, HV, AV])
    state.v[1] -= 2.0  # a disturbance: the responses differ from the steady start
    history = start_history(state, params, leader, DT)
    written = (history.newest + 1) % history.response.shape[0]  # the entry this step writes
    history.response[written], history.response_rate[written] = np.nan, np.nan
    response, _ = lcm_response_and_rate(state, params, Leaders(leader, params, state.x.shape))
    step(state, params, leader, history, DT)
    assert np.allclose(history.response[history.newest], response, rtol=0, atol=1e-12)
    assert np.isfinite(history.response_rate[history.newest]).all()  # (its rate uses the applied a at t)


def test_vectorised_step_equals_scalar_reference():
    # tau not a multiple of dt; b, B and s1 apart from each other and from the defaults, so that a
    # parameter read from another row of the kernel's table shows
    drivers = load_drivers(overrides=["hv.reaction_time=0.75", "hv.decel=3.5", "hv.leader_decel=4.5", "av.s1=1.0"])
    state, params, leader = platoon_at_equilibrium([AV, HV, HV, AV, HV, AV], drivers=drivers)
    state.v[2] -= 3.0  # a disturbance to propagate
    reference = ScalarPlatoon(state.x, state.v, state.a, params, leader, DT)
    history = start_history(state, params, leader, DT)
    external = np.zeros(6)
    for k in range(400):
        external[0] = -2.0 if 50 <= k < 80 else 0.0
        state, _ = step(state, params, leader, history, DT, external)
        reference.step(external)
    assert np.allclose(state.x, reference.x, rtol=0, atol=1e-9)
    assert np.allclose(state.v, reference.v, rtol=0, atol=1e-9)
    assert np.allclose(state.a, reference.a, rtol=0, atol=1e-9)
    assert np.allclose(state.jerk, reference.jerk, rtol=0, atol=1e-9)


@pytest.mark.parametrize("av_model", ["idm", "acc"])
def test_step_equals_scalar_reference_at_every_step_through_noise_bounds_and_standstill(av_model):
    """Every step of the kernel against the reference, with every driver's noise, followers
    held at a bound, vehicles stopping within a step and creeping below 1 m/s: the leader
    brakes at 8.5 m/s^2 to a standstill, waits, and creeps off at 0.3 m/s^2."""
    overrides = ["hv.reaction_time=0.75", "hv.decel=3.5", "hv.leader_decel=4.5", "av.s1=1.0", f"av.model={av_model}"]
    overrides.append("hv.max_accel=0.8")  # the humans' noise reaches their bound
    drivers = load_drivers(overrides=overrides)
    # an AV right behind the leader: its ACC reads the leader's acceleration when it brakes
    state, params, leader = platoon_at_equilibrium([AV, AV, HV, HV, AV, HV], v=15.0, drivers=drivers)
    reference = ScalarPlatoon(state.x, state.v, state.a, params, leader, DT)
    history = start_history(state, params, leader, DT)
    noise = np.random.default_rng(5).normal(0.0, 0.3, (300, 6))  # every driver's, as AccelerationNoise adds it
    stopped = held = creeping = 0
    for k in range(300):
        external = noise[k].copy()
        external[0] = -8.5 if 10 <= k < 80 else (0.3 if k >= 80 else 0.0)
        before = state.v.copy()
        state, _ = step(state, params, leader, history, DT, external)
        reference.step(external)
        for name in ("x", "v", "a", "jerk"):
            assert np.allclose(getattr(state, name), getattr(reference, name), rtol=0, atol=1e-9), (k, name)
        stopped += int(np.sum((before > 0) & (state.v == 0)))
        held += int(np.sum((state.a != state.demand) & (params.model == HV)))
        creeping += int(np.sum((state.v > 0) & (state.v < 1.0)))
    assert stopped >= 6 and held > 0 and creeping > 10  # the branches this test is for were taken


@settings(max_examples=40, deadline=None)
@given(
    tau=st.floats(0.0, 2.0),
    headway=st.floats(0.8, 2.5),
    s1=st.floats(0.0, 15.0),
    brake=st.floats(-8.0, 0.0),
    v=st.floats(5.0, 30.0),
)
def test_random_parameters_give_finite_nonnegative_speeds(tau, headway, s1, brake, v):
    drivers = load_drivers(overrides=[f"hv.reaction_time={tau}", f"av.time_headway={headway}", f"av.s1={s1}"])
    state, params, leader = platoon_at_equilibrium([HV, AV, HV, AV], v=v, drivers=drivers)
    history = start_history(state, params, leader, DT)
    external = np.array([brake, 0.0, 0.0, 0.0])
    for _ in range(150):
        state, _ = step(state, params, leader, history, DT, external)
        assert np.all(np.isfinite(state.x)) and np.all(np.isfinite(state.a)) and np.all(np.isfinite(state.jerk))
        assert np.all(state.v >= 0.0)


@pytest.mark.parametrize("av_model", ["idm", "acc"])
def test_cut_in_bounded_at_emergency_decel_and_logged(av_model):
    """The demo's cut-in on its own: an AV at 25 m/s gets a 20 m/s leader 15 m ahead (net).
    IDM demands -31.12 m/s^2 and is clipped to -9 (jerk 0 while clipped), an emergency and a
    hard braking event; ACC brakes by 2.79 m/s^2, no event. The scalar reference agrees."""
    from vehicle_sim.metrics.braking import EMERGENCY, HARD, BrakingMonitor

    drivers = load_drivers(overrides=[f"av.model={av_model}"])
    params = driver_params([EXTERNAL, AV], drivers)
    state = PlatoonState(0.0, np.array([20.0, 0.0]), np.array([20.0, 25.0]), np.zeros(2), np.zeros(2))
    leader = np.array([-1, 0])
    history = start_history(state, params, leader, DT)
    reference = ScalarPlatoon(state.x, state.v, state.a, params, leader, DT)
    monitor = BrakingMonitor([10, 11], [False, True], params.hard_braking_decel, params.emergency_decel)
    external = np.array([0.0, 0.0])
    first = None
    for _ in range(30):
        state, _ = step(state, params, leader, history, DT, external)
        reference.step(external)
        monitor.update(state.t, state.a, state.demand)
        first = state.copy() if first is None else first
        assert state.a[1] == pytest.approx(reference.a[1], abs=1e-9) and state.v[1] == pytest.approx(reference.v[1])
        assert state.jerk[1] == pytest.approx(reference.jerk[1], abs=1e-9)
        assert state.a[1] >= -9.0
    if av_model == "idm":
        assert first.demand[1] == pytest.approx(-31.1248, abs=1e-4) and first.a[1] == -9.0 and first.jerk[1] == 0.0
        assert monitor.count(EMERGENCY) == 1 and monitor.count(HARD) == 1
        assert monitor.events[0].vehicle_id == 11 and monitor.events[0].peak_demand == pytest.approx(-31.1248, 1e-4)
    else:
        assert first.a[1] == first.demand[1] == pytest.approx(-2.7895, abs=1e-4)
        assert monitor.events == []


def test_braking_monitor_episodes():
    """One event per episode and kind; demand known: emergency by demand, else by the bound."""
    from vehicle_sim.metrics.braking import BrakingMonitor, events_from_arrays

    monitor = BrakingMonitor([1, 2], [True, True], [4.5, 4.5], [9.0, 9.0])
    for t, applied, demand in ((0.1, [-5, 0], [-5, 0]), (0.2, [-9, 0], [-12, 0]), (0.3, [-1, -5], [-1, -5])):
        monitor.update(t, np.array(applied, float), np.array(demand, float))
    described = [(e.kind, e.vehicle_id, e.t_start, e.t_end, e.peak_demand) for e in monitor.events]
    assert described == [("hard", 1, 0.1, 0.2, -12.0), ("emergency", 1, 0.2, 0.2, -12.0), ("hard", 2, 0.3, 0.3, -5.0)]
    from_log = events_from_arrays(
        np.array([0.1, 0.2]), np.array([[-9.0, -4.0], [-3.0, -4.6]]), [1, 2], [True, False], [4.5, 4.5], [9.0, 9.0]
    )
    assert [(e.kind, e.vehicle_id) for e in from_log] == [("hard", 1), ("emergency", 1)]
    assert (
        from_log[1].describe()
        == "emergency braking of vehicle 1 at t = 0.1-0.1 s: applied (a log holds no demand) -9.00 m/s^2"
    )
    assert monitor.events[1].describe() == "emergency braking of vehicle 1 at t = 0.2-0.2 s: demanded -12.00 m/s^2"


@pytest.mark.parametrize("share", [0.6, 1.2])  # of the desired speed: accelerating, braking
def test_a_vehicle_without_a_leader_drives_on_a_free_road(share):
    """NO_LEADER (the stopped vehicles, AV_LC with nothing ahead): IDM's free-road acceleration
    and its rate, however close another vehicle is ahead in the arrays; ACC anticipates nothing."""
    from vehicle_sim.platoon import NO_LEADER

    drivers = load_drivers()
    params = driver_params(np.array([AV, AV]), drivers)
    params.model = np.array([EXTERNAL, AV], dtype=params.model.dtype)
    idm = idm_params(drivers)
    speed = share * idm.desired_speed
    state = PlatoonState(0.0, np.array([10.0, 0.0]), np.array([0.0, speed]), np.zeros(2), np.zeros(2))
    leader = np.array([NO_LEADER, NO_LEADER])  # vehicle 1 ignores the standing vehicle 10 m ahead
    history = start_history(state, params, leader, DT)
    nxt, _ = step(state, params, leader, history, DT)
    free = idm.max_accel * (1 - (speed / idm.desired_speed) ** idm.delta)
    assert params.coolness[1] > 0 and nxt.a[1] == pytest.approx(free)  # ACC on a free road: IDM's free term
    rate = -idm.max_accel * idm.delta * speed ** (idm.delta - 1) / idm.desired_speed**idm.delta * free
    assert nxt.jerk[1] == pytest.approx(rate)  # d/dt along its own motion


def test_reaction_history_reads_response_and_rate_after_the_ring_wraps():
    """Twelve pushes into a five-deep ring: the response and its rate 2.3 steps back, interpolated
    (an asymmetric fraction: a ring read the wrong way round gives 9.3, not 9.7)."""
    history = ReactionHistory.filled(DT, np.array([0.23]), np.array([0.0]), np.array([0.0]))
    assert history.response.shape[0] == 5  # ceil(2.3) + 2: the ring wraps below
    for k in range(1, 13):
        history.push(np.array([float(k)]), np.array([10.0 * k]))
    response, rate = history.delayed()
    assert response[0] == pytest.approx(12 - 2.3) and rate[0] == pytest.approx(10 * (12 - 2.3))
    history.push(np.array([13.0]))  # without a rate: only the response moves on
    assert history.delayed()[0][0] == pytest.approx(13 - 2.3)


def test_step_time_and_touching_bumpers():
    """`step` returns the state at t + dt; vehicles exactly bumper to bumper count as collided."""
    state, params, leader = platoon_at_equilibrium([AV, HV])
    history = start_history(state, params, leader, DT)
    nxt, _ = step(state, params, leader, history, DT)
    assert nxt.t == pytest.approx(state.t + DT)
    touching = np.array([10.0, 10.0 - params.length[0]])  # the follower's front at the leader's rear
    assert collisions(touching, params, leader).tolist() == [False, True]


def test_one_leader_topology_for_every_row():
    """A leader array per row is refused by name (every caller has one topology, shape (n,))."""
    state, params, leader = platoon_at_equilibrium([AV, HV])
    batch = np.broadcast_to(state.x, (3, 2))
    assert collisions(batch, params, leader).shape == (3, 2)
    with pytest.raises(ValueError, match=r"leader must be one index per vehicle, shape \(n,\); got \(3, 2\)"):
        collisions(batch, params, np.broadcast_to(leader, (3, 2)))


def test_kernel_warm_up_runs():
    """The start-up call that compiles the step and the prescribed-leader run (rsu_planner's
    node and evaluation workers) runs through on its own small inputs."""
    from vehicle_sim import kernels

    assert kernels.warm_up() is None

"""PhaseTimer: the simulator's account of where its wall time goes (on a clock the test drives)."""

from __future__ import annotations

from vehicle_sim.wall_clock import PhaseTimer


class FakeClock:
    """A clock that moves only when told: the timer's arithmetic, not the machine's timing."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_laps_charge_the_time_since_the_previous_lap_to_their_phase():
    clock = FakeClock()
    timer = PhaseTimer(clock=clock)
    clock.now += 0.2
    timer.restart()  # the 0.2 s before it is not charged to anything
    clock.now += 0.01
    timer.lap("waiting")
    clock.now += 0.003
    timer.lap("publishing")
    clock.now += 0.02
    timer.lap("waiting")
    assert list(timer.seconds) == ["waiting", "publishing"]  # the order they first occurred
    assert timer.laps == {"waiting": 2, "publishing": 1}
    assert abs(timer.seconds["waiting"] - 0.03) < 1e-12 and abs(timer.seconds["publishing"] - 0.003) < 1e-12
    assert abs(timer.total - 0.033) < 1e-12 and abs(timer.elapsed() - 0.033) < 1e-12  # restart forgot 0.2 s
    clock.now += 0.5
    assert abs(timer.elapsed() - 0.533) < 1e-12 and abs(timer.total - 0.033) < 1e-12  # unlapped time: elapsed only
    assert timer.as_dict() == {"seconds": timer.seconds, "laps": timer.laps}
    assert timer.summary() == "waiting 0.030 s (15.00 ms x 2), publishing 0.003 s"

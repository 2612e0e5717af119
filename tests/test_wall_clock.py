"""PhaseTimer: the simulator's account of where its wall time goes."""

from __future__ import annotations

import time

from vehicle_sim.wall_clock import PhaseTimer


def test_laps_charge_the_time_since_the_previous_lap_to_their_phase():
    timer = PhaseTimer()
    time.sleep(0.2)
    timer.restart()  # the sleep before it is not charged to anything
    time.sleep(0.01)
    timer.lap("waiting")
    timer.lap("publishing")
    time.sleep(0.01)
    timer.lap("waiting")
    assert list(timer.seconds) == ["waiting", "publishing"]  # the order they first occurred
    assert timer.laps == {"waiting": 2, "publishing": 1}
    assert timer.seconds["waiting"] >= 0.02 > timer.seconds["publishing"]
    assert timer.total < 0.2  # restart forgot the first sleep
    assert timer.as_dict() == {"seconds": timer.seconds, "laps": timer.laps}
    summary = timer.summary()
    assert summary.startswith("waiting ") and " ms x 2)" in summary and "publishing " in summary

"""The receding and plan-once loops over a late and lossy link (paretolane.offline.v2x_link):
the vehicle's rules for what arrives, and safety over a sweep of the link's faults."""

import argparse
import subprocess
import sys

import pytest
from lc_ros.v2x_channel import ChannelSettings
from mpc_tracker.settings import load_mpc_settings
from paretolane.config.inputs import add_input_arguments, inputs_from_args
from paretolane.experiments.fault_case import fault_case
from paretolane.experiments.fault_link import link_case
from paretolane.offline.closed_loop import receding_run
from paretolane.offline.v2x_link import StepLink


@pytest.fixture(scope="module")
def base():
    parser = argparse.ArgumentParser()
    add_input_arguments(parser)
    inputs = inputs_from_args(parser.parse_args([]))
    return {"config": inputs.scenario, "drivers": inputs.drivers, "settings": inputs.planner,
            "mpc": load_mpc_settings()}  # fmt: skip


def _plan_once(base, link):
    config, scene, state, result, t_end, arm = fault_case("none", base["config"], base["drivers"], base["settings"])
    settings = {**base["settings"], "replan": {**base["settings"]["replan"], "interval": 0.0}}
    log, _ = receding_run(scene, config, settings, base["mpc"], t_end, arm, result, link)
    return log, state


def test_a_late_first_plan_starts_late_within_the_budget_and_is_refused_beyond(base):
    """100 ms each way: the plan (to start at t0) comes 0.2 s later. Allowed 0.3 s late it is
    started then and driven; allowed 0.1 s it is refused, asked for again, and every later plan on
    the paper's scene is infeasible: AV_LC stays in its lane, nothing collides."""
    dt, compute = base["config"]["dt"], base["settings"]["replan"]["latency"]
    slow = ChannelSettings(latency=0.1)
    started = StepLink(dt, compute, slow, retry=1.0, late_start=0.3)
    log, state = _plan_once(base, started)
    c = started.counts
    assert c.first_plan_at == pytest.approx(state.t0 + 0.2) and c.started_late == pytest.approx(0.2)
    assert c.requests == 1 and c.stale == 0 and log.plan is not None and log.plan.t_start == state.t0
    av_lc = log.column(0)
    assert log.lanes[-1, av_lc] != log.lanes[0, av_lc]  # it changed lane
    refused = StepLink(dt, compute, slow, retry=1.0, late_start=0.1)
    log, _ = _plan_once(base, refused)
    assert refused.counts.stale == 1 and refused.counts.first_plan_at is None and refused.counts.requests > 5
    assert log.plan is None and (log.lanes[:, av_lc] == log.lanes[0, av_lc]).all()


@pytest.mark.slow
@pytest.mark.parametrize("fault", ["leader_brakes", "stopped_ahead"])
def test_over_a_sweep_of_latency_loss_and_seeds_nothing_collides_and_no_car_brakes_beyond_it(base, fault):
    """Latency 50-100 ms, 10-30 % lost (independently and in bursts), four seeds, both arms: AV_LC
    in no collision and no more collisions than on the ideal link (the standing car appears in
    front of vehicle 10, a human who cannot stop: on every link), no braking past 9 m/s^2; answers
    were lost and the lane change still happened in most; the same seed gives the same run."""
    ideal = {r[3]: r[4] for r in link_case({**base, "fault": fault, "channel": ChannelSettings(), "seed": 1})["rows"]}
    rows = []
    for channel in (ChannelSettings(0.05, 0.01, 0.1), ChannelSettings(0.1, 0.01, 0.3),
                    ChannelSettings(0.1, 0.01, 0.3, 5.0)):  # fmt: skip
        for seed in (1, 2, 3, 4):
            rows += link_case({**base, "fault": fault, "channel": channel, "seed": seed})["rows"]
    assert all(r[5] == 0 and r[4] <= ideal[r[3]] for r in rows), [r for r in rows if r[4] > ideal[r[3]] or r[5]]
    assert min(float(r[7]) for r in rows) >= -9.0 - 1e-9
    assert sum(r[14] for r in rows) > 0 and sum(r[9] for r in rows) > len(rows) // 2
    again = link_case({**base, "fault": fault, "channel": ChannelSettings(0.1, 0.01, 0.3), "seed": 2})["rows"]
    assert again == [r for r in rows if r[1] == ChannelSettings(0.1, 0.01, 0.3).label() and r[2] == 2]


@pytest.mark.slow
def test_the_link_campaign_is_the_same_for_any_jobs_and_names_its_losing_runs(tmp_path):
    def cli(*args):
        command = [sys.executable, "-m", "paretolane.cli", *args]
        return subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)

    tables = []
    for jobs in ("1", "2"):
        out = tmp_path / f"jobs{jobs}"
        result = cli("experiment", "faults", "--link", "--quick", "--jobs", jobs, "--out", str(out))
        assert result.returncode == 0, result.stderr
        tables.append((out / "faults" / "link.csv").read_text())
    assert tables[0] == tables[1] and len(tables[0].splitlines()) == 1 + 3 * 6 * 2  # 3 links, 6 faults, 2 arms
    summary = (tmp_path / "jobs1" / "faults" / "link_summary.md").read_text()
    assert "| 100 ms + exp(10 ms), 30% lost | receding | 6 |" in summary and "Runs with a collision:" in summary
    both = cli("experiment", "faults", "--link", "--sweep", "--quick", "--out", str(tmp_path))
    assert both.returncode == 2 and "--sweep and --link are two campaigns" in both.stderr, both.stderr
    drawn = cli("experiment", "mismatch", "--link", "--quick", "--out", str(tmp_path / "drawn"))
    assert drawn.returncode == 0, drawn.stderr
    rows = (tmp_path / "drawn" / "mismatch" / "link.csv").read_text().splitlines()
    assert len(rows) > 1 and all(row.startswith("draw") for row in rows[1:])


def test_channels_replace_the_grid_beside_the_ideal_link_and_bad_ones_are_one_line(tmp_path):
    from paretolane.experiments.fault_link import link_cells

    named = ChannelSettings.parse("latency=0.05,loss=0.2")
    assert link_cells(False, [named, named, ChannelSettings()]) == [ChannelSettings(), named]
    assert len(link_cells(False)) == 10 and len(link_cells(True)) == 3
    for argv, said in ((["--channel", "latency=0.05"], "--channel needs --link"),
                       (["--link", "--channel", "loss=1.5"], "argument --channel: channel.loss: 1.5 is outside"),
                       (["--link", "--channel", "delay=1"], "'delay=1' is not name=value")):  # fmt: skip
        command = [sys.executable, "-m", "paretolane.cli", "experiment", "faults", *argv, "--out", str(tmp_path)]
        done = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=tmp_path)
        assert done.returncode == 2 and said in done.stderr and "Traceback" not in done.stderr, done.stderr

"""The work zone over the real node graph (`paretolane run --scenario workzone`): recorder, rsu_planner
with merge sequencing and gap advice, workzone_sim on SUMO; its figures equal to the offline run's,
its recording checked plan by plan and advice by advice, a tampered one refused."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from test_graph import assert_none_left, domain_args, mcap_summary

pytestmark = [pytest.mark.ros, pytest.mark.slow]

SHORT = ["--duration", "150", "--seed", "1"]  # 1800 veh/h, AV share 0.5: plans, held requests, advice


def paretolane(*args, env, timeout=900) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "paretolane.cli", *args], env=env, capture_output=True, text=True,
                          timeout=timeout)  # fmt: skip


def test_the_work_zone_over_the_graph_equals_the_offline_run_and_its_recording_checks(ros_env, tmp_path):
    result = paretolane("run", "--scenario", "workzone", *SHORT, "--out", str(tmp_path), *domain_args(ros_env),
                        env=ros_env)  # fmt: skip
    assert result.returncode == 0, result.stdout + result.stderr
    assert "offline run: every figure equal to the graph's" in result.stdout
    assert "gap advice reproduced exactly" in result.stdout and "invariants hold" in result.stdout
    # signed by default: every kind it carries checked (no tracker here: no /av_lc/control)
    [signatures] = [line for line in result.stdout.splitlines() if line.startswith("signatures hold: ")]
    assert "rejected" not in signatures
    assert all(topic in signatures for topic in ("/traffic/state", "/rsu/lane_change_request", "/rsu/plan",
                                                  "/rsu/merge_advice"))  # fmt: skip
    [mcap] = tmp_path.glob("*/run.mcap")
    _, schemas, counts = mcap_summary(mcap)
    assert schemas["/rsu/merge_advice"] == "lc_msgs/msg/MergeAdvice"
    assert counts["/traffic/state"] == 1500  # every step's state: 150 s at 0.1 s
    assert counts["/rsu/merge_advice"] >= 1 and counts["/rsu/plan"] >= counts["/rsu/merge_advice"]
    assert_none_left(ros_env["ROS_DOMAIN_ID"])
    # the recording alone is checked again (its metadata names the run), and a changed plan is found
    check = paretolane("replay", "--check", str(mcap), env=ros_env)
    assert check.returncode == 0 and "reproduced exactly" in check.stdout, check.stdout + check.stderr
    tampered = tmp_path / "tampered.mcap"
    request_id = tamper_first_ok_plan(mcap, tampered)
    check = paretolane("replay", "--check", str(tampered), env=ros_env)
    assert check.returncode == 1, check.stdout
    assert f"plan for request {request_id}: t_end" in check.stdout


def tamper_first_ok_plan(source: Path, out: Path) -> int:
    """`source` copied to `out` with its first OK plan ending 0.1 s later; that plan's request id."""
    from mcap.reader import make_reader
    from mcap.writer import Writer
    from rclpy.serialization import deserialize_message, serialize_message

    from lc_msgs.msg import LaneChangePlan

    changed = None
    with source.open("rb") as stream, out.open("wb") as sink:
        reader = make_reader(stream)
        writer = Writer(sink)
        writer.start(profile="ros2", library="test")
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        summary, channels = reader.get_summary(), {}
        for schema in summary.schemas.values():
            writer.register_schema(schema.name, schema.encoding, schema.data)  # (ids from 1, in the same order)
        for channel_id, channel in sorted(summary.channels.items()):
            channels[channel_id] = writer.register_channel(channel.topic, channel.message_encoding, channel.schema_id)
        for _, channel, message in reader.iter_messages(log_time_order=False):
            data = message.data
            if channel.topic == "/rsu/plan" and changed is None:
                plan = deserialize_message(data, LaneChangePlan)
                if plan.status == LaneChangePlan.STATUS_OK:
                    plan.t_end += 0.1
                    data, changed = serialize_message(plan), plan.request_id
            writer.add_message(channels[channel.id], message.log_time, data, message.publish_time, message.sequence)
        writer.finish()
    assert changed is not None
    return changed


@pytest.mark.parametrize(
    ("options", "named"),
    [
        (["--duration", "10"], "--duration"),
        (["--set", "demand.flow=-5"], "demand.flow"),
        (["--set", "closure.start=5000.0"], "closure.start"),
        (["--arm", "sumo"], "--arm"),
    ],
)
def test_bad_work_zone_options_exit_2_naming_them_before_anything_starts(ros_env, tmp_path, options, named):
    result = paretolane("run", "--scenario", "workzone", *options, "--out", str(tmp_path), *domain_args(ros_env),
                        env=ros_env, timeout=120)  # fmt: skip
    assert result.returncode == 2, result.stdout + result.stderr
    assert named in result.stderr and "Traceback" not in result.stderr
    assert list(tmp_path.iterdir()) == []  # no run folder, no process
    assert_none_left(ros_env["ROS_DOMAIN_ID"])

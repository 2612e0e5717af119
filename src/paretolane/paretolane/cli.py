"""`paretolane`: the project's command line (demo, smoke graph, and the tools to come)."""

from __future__ import annotations

import argparse
import sys


def build_parser() -> argparse.ArgumentParser:
    from paretolane import bench, convergence, demo, experiments, plan_cli, recorder, replay, scenario_cli, smoke, topic

    parser = argparse.ArgumentParser(
        prog="paretolane",
        description="ParetoLane: cooperative, Pareto-optimal lane-change planning on ROS 2 Jazzy.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    p_demo = sub.add_parser("demo", help="the main job: the paper's scenario in closed loop, selected vs baseline")
    demo.add_arguments(p_demo)
    p_demo.set_defaults(handler=demo.main)
    p_smoke = sub.add_parser("smoke", help="two processes exchange a TrafficState over DDS")
    smoke.add_arguments(p_smoke)
    p_smoke.set_defaults(handler=smoke.main)
    p_scenario = sub.add_parser("scenario", help="validate a scenario, warm it up, print the scene at t0")
    scenario_cli.add_arguments(p_scenario)
    p_scenario.set_defaults(handler=scenario_cli.main)
    p_plan = sub.add_parser("plan", help="plan the lane change offline: NSGA-II front, selected and baseline")
    plan_cli.add_arguments(p_plan)
    p_plan.set_defaults(handler=plan_cli.main)
    p_topic = sub.add_parser("topic", help="inspect a live graph: list, info, echo, hz (like ros2 topic)")
    topic.add_arguments(p_topic)
    p_topic.set_defaults(handler=topic.main)
    p_record = sub.add_parser("record", help="record every project topic to a rosbag2-compatible MCAP file")
    recorder.add_arguments(p_record)
    p_record.set_defaults(handler=recorder.main)
    p_replay = sub.add_parser("replay", help="republish a recorded MCAP, or --check it against the planner core")
    replay.add_arguments(p_replay)
    p_replay.set_defaults(handler=replay.main)
    p_experiment = sub.add_parser("experiment", help="the paper's experiments, offline (CSV, markdown, PNG)")
    experiments.add_arguments(p_experiment)
    p_experiment.set_defaults(handler=experiments.main)
    p_study = sub.add_parser("study", help="solver studies (writes CSV and PNG under runs/studies/)")
    study_sub = p_study.add_subparsers(dest="study_command", required=True)
    p_conv = study_sub.add_parser("convergence", help="NSGA-II hypervolume vs generations against the exhaustive front")
    convergence.add_arguments(p_conv)
    p_conv.set_defaults(handler=convergence.main)
    p_bench = sub.add_parser("bench", help="benchmarks that print their figures")
    bench.add_arguments(p_bench)
    p_bench.set_defaults(handler=bench.main)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.handler(args)
    except KeyboardInterrupt:
        print("paretolane: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

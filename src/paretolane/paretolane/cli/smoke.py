"""`paretolane smoke run | talk | listen`: two OS processes exchange a TrafficState over DDS."""

from __future__ import annotations

import argparse
from pathlib import Path

from paretolane.config.options import at_least
from paretolane.graph.smoke import LISTEN_TIMEOUT, listen, run, talk


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="smoke_command", required=True)
    p_run = sub.add_parser("run", help="start talker and listener processes and check the content")
    p_run.add_argument("--domain-id", type=int, help="ROS_DOMAIN_ID (default: private, from the pid)")
    p_run.add_argument("--log-dir", type=Path, help="where process logs go (default: a temp dir)")
    p_talk = sub.add_parser("talk", help="publish the known TrafficState repeatedly")
    p_talk.add_argument("--duration", type=at_least(float, 0.1), default=LISTEN_TIMEOUT, help="seconds to publish")
    p_listen = sub.add_parser("listen", help="receive one TrafficState and write it as JSON")
    p_listen.add_argument("--out", type=Path, required=True, help="JSON output file")
    p_listen.add_argument("--timeout", type=at_least(float, 0.1), default=LISTEN_TIMEOUT, help="seconds to wait")


def main(args: argparse.Namespace) -> int:
    if args.smoke_command == "talk":
        return talk(args.duration)
    if args.smoke_command == "listen":
        return listen(args.out, args.timeout)
    return run(args.domain_id, args.log_dir)

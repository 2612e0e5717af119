"""`paretolane topic list | info | echo | hz`: inspect a live graph with the rclpy graph API.

ros2cli is not among the PyPI wheels; on a full ROS 2 install `ros2 topic` works on the
same graph. Use the graph's ROS_DOMAIN_ID (the demo prints its own; `paretolane demo
--domain-id N` picks one).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time

from lc_ros.config_io import EXIT_INTERRUPTED

from paretolane.config.options import at_least
from paretolane.recording.msg_convert import field_value, message_to_dict, to_yaml

DISCOVERY_WAIT = 1.5  # s to let discovery settle before reading the graph


def _node():
    import rclpy

    rclpy.init()
    return rclpy.create_node("paretolane_topic")


def _spin(node, seconds: float) -> None:
    import rclpy

    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)


def _type_of(node, topic: str, wait: float):
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        types = dict(node.get_topic_names_and_types()).get(topic)
        if types:
            package, _, name = types[0].split("/")
            return types[0], getattr(importlib.import_module(f"{package}.msg"), name)
        _spin(node, 0.1)
    raise LookupError(f"topic {topic} not found on ROS_DOMAIN_ID's graph (is the graph running?)")


def _qos_for(node, topic: str):
    """Match the publishers' durability so latched topics (the plan) are received too."""
    from rclpy.qos import DurabilityPolicy

    from lc_ros import qos

    infos = node.get_publishers_info_by_topic(topic)
    latched = any(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return qos.reliable(qos.LOCKSTEP_DEPTH, transient_local=latched)


def main(args: argparse.Namespace) -> int:
    import rclpy

    node = _node()
    try:
        if args.topic_command == "list":
            _spin(node, DISCOVERY_WAIT)
            for name, types in sorted(node.get_topic_names_and_types()):
                print(f"{name} [{', '.join(types)}]" if args.show_types else name)
            return 0
        type_name, msg_type = _type_of(node, args.topic, DISCOVERY_WAIT + args.wait)
        if args.topic_command == "info":
            print(f"Type: {type_name}")
            for kind, infos in (
                ("Publisher", node.get_publishers_info_by_topic(args.topic)),
                ("Subscription", node.get_subscriptions_info_by_topic(args.topic)),
            ):
                print(f"{kind} count: {len(infos)}")
                for info in infos:
                    q = info.qos_profile
                    qos_text = f"{q.reliability.name.lower()}, {q.durability.name.lower()}, depth {q.depth}"
                    print(f"  {info.node_name}: {qos_text}")
            return 0
        received: list = []
        node.create_subscription(msg_type, args.topic, received.append, _qos_for(node, args.topic))
        if args.topic_command == "echo":
            deadline = time.monotonic() + args.timeout if args.timeout else None
            while deadline is None or time.monotonic() < deadline:
                rclpy.spin_once(node, timeout_sec=0.05)
                while received:
                    data = message_to_dict(received.pop(0))
                    print(
                        to_yaml(field_value(data, args.field) if args.field else data).rstrip("\n") + "\n---",
                        flush=True,
                    )
                    if args.once:
                        return 0
            print(f"paretolane topic echo: no message on {args.topic} within {args.timeout:g} s", file=sys.stderr)
            return 1
        # hz
        window_start, count, reported = time.monotonic(), 0, 0
        while reported < args.reports:
            rclpy.spin_once(node, timeout_sec=0.05)
            count += len(received)
            received.clear()
            elapsed = time.monotonic() - window_start
            if elapsed >= args.window:
                print(f"average rate: {count / elapsed:.2f} Hz over {elapsed:.2f} s ({count} messages)", flush=True)
                window_start, count, reported = time.monotonic(), 0, reported + 1
        return 0
    except LookupError as error:
        print(f"paretolane topic: {error}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="topic_command", required=True)
    p_list = sub.add_parser("list", help="topics on the graph")
    p_list.add_argument("-t", "--show-types", action="store_true", help="also print each topic's type")
    for name, text in (
        ("info", "type, publishers and subscriptions with their QoS"),
        ("echo", "print messages as YAML, like ros2 topic echo"),
        ("hz", "message rate"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("topic")
        p.add_argument("--wait", type=at_least(float, 0.0), default=5.0, help="s to wait for the topic to appear")
        if name == "echo":
            p.add_argument("--once", action="store_true", help="print one message and exit")
            p.add_argument("--field", help="print only this field, e.g. vehicles.0.v")
            p.add_argument(
                "--timeout", type=at_least(float, 0.0), default=0.0, help="give up after this many seconds (0: never)"
            )
        if name == "hz":
            p.add_argument("--window", type=at_least(float, 0.01), default=1.0, help="s per rate report")
            p.add_argument("--reports", type=at_least(int, 1), default=5, help="reports before exiting")

"""Whether a publisher's readers are there: the named nodes among them, and every reader matched.

A count of matched subscriptions alone cannot tell who they are: any other participant in the
domain that reads the topic (a monitor, a `ros2 topic echo`, a forger) makes the count while a
reader the run needs (the recorder) is not yet matched, and that reader misses the first
messages of a volatile topic. So the expected readers are named: each must be seen on the topic
(the ROS graph names every subscription's node), and the matched count must reach the number of
subscriptions seen, so that none of those seen, the named ones included, is still unmatched.
rclpy tells neither which readers are matched nor any reader's identity beyond the graph's node
name; this is as tight as its API allows.
"""

from __future__ import annotations

from collections.abc import Sequence


def node_names(text: str) -> tuple[str, ...]:
    """The node names of a comma-separated parameter ('' = none)."""
    return tuple(name.strip() for name in text.split(",") if name.strip())


def readers_ready(matched: int, readers_seen: Sequence[str], count: int, names: Sequence[str]) -> bool:
    """`matched` subscriptions (the publisher's count) reach `count`, every name in `names` is among
    `readers_seen` (the node names the graph lists on the topic) and every reader seen is matched."""
    return matched >= count and all(name in readers_seen for name in names) and matched >= len(readers_seen)


def publisher_ready(node, publisher, count: int, names: Sequence[str]) -> bool:
    """`readers_ready` for one of `node`'s publishers, from its matched count and the ROS graph."""
    seen = [info.node_name for info in node.get_subscriptions_info_by_topic(publisher.topic_name)]
    return readers_ready(publisher.get_subscription_count(), seen, count, names)

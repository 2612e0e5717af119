"""lc_ros.discovery: the expected readers are named; a count made by any other reader is not enough."""

from lc_ros.discovery import node_names, readers_ready


def test_node_names_of_a_comma_separated_parameter():
    assert node_names("") == () and node_names(" a, b ,,c") == ("a", "b", "c")


def test_readers_ready_needs_each_named_reader_seen_and_every_reader_matched():
    names = ("paretolane_recorder", "rsu_planner", "mpc_tracker")
    needed = ["paretolane_recorder", "rsu_planner", "mpc_tracker"]
    assert readers_ready(3, needed, 3, names)
    assert not readers_ready(3, ["forger", "rsu_planner", "mpc_tracker"], 3, names)  # the count, not the recorder
    assert not readers_ready(3, ["forger", *needed], 3, names)  # four seen, three matched: one may be the recorder
    assert readers_ready(4, ["forger", *needed], 3, names)
    assert not readers_ready(2, needed[:2], 3, ())  # unnamed: the count alone
    assert readers_ready(3, ["forger", *needed[:2]], 3, ())

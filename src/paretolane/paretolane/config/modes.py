"""The two modes every command runs in: `realistic` (the default) and `paper`.

realistic: the shipped parameter files as they are: AVs on ACC (IDM + constant-acceleration
    heuristic), so that a cut-in does not make them brake at tens of m/s^2, and the
    planner's constraint on the followers' predicted deceleration
    (constraints.follower_decel_max).
paper: the paper's reproduction: AVs on IDM as eq. 5-6 print it and no follower
    constraint. Every vehicle is still bounded at its physical limit
    (emergency_decel), in both modes.

A mode is a list of overrides applied before the user's own --set (which win).
"""

from __future__ import annotations

MODES = {
    "realistic": {"drivers": [], "planner": []},
    "paper": {"drivers": ["av.model=idm"], "planner": ["constraints.follower_decel_max=inf"]},
}
DEFAULT_MODE = "realistic"


def mode_overrides(mode: str) -> tuple[list[str], list[str]]:
    """(driver overrides, planner overrides) of a mode."""
    preset = MODES[mode]
    return list(preset["drivers"]), list(preset["planner"])


def add_mode_argument(parser) -> None:
    """The `--mode` option every command that plans or runs the graph takes."""
    parser.add_argument(
        "--mode",
        choices=sorted(MODES),
        default=DEFAULT_MODE,
        help="realistic (default): AVs on ACC, follower-deceleration constraint; "
        "paper: IDM as printed, no follower constraint (both bounded at emergency_decel)",
    )

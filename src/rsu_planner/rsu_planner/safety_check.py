"""RSS-style longitudinal safety check of AV_LC against its target-lane neighbours.

The rule is Autoware's lane-change safety check (`path_safety_checker::calcRssDistance`
and `calcMinimumLongitudinalLength`, after RSS, Shalev-Shwartz et al. 2017, Def. 1): a rear
vehicle at v_r and a front vehicle at v_f are safe when their net gap s is at least

    max(d_rss, d_min),  d_rss = v_r (rho + margin) + v_r^2 / (2 b_r) - v_f^2 / (2 b_f),
                        d_min = longitudinal_distance_min + delta_time max(v_r, v_f),

rho the rear vehicle's reaction time, b_r and b_f the decelerations each is expected to
brake with. Parameters come per phase (`prepare`, `execution`, `cancel`) as in Autoware's
`lane_change.param.yaml`; a vehicle counts only while it overlaps AV_LC laterally within
`lateral_distance_max`. Pure functions of arrays: the same check runs on an observed state
and on a plan's predicted samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RssParams:
    rear_reaction_time: float  # rho (s)
    rear_safety_time_margin: float  # added to rho (s)
    rear_decel: float  # b_r > 0 (m/s^2): what the rear vehicle is expected to brake with
    front_decel: float  # b_f > 0 (m/s^2): what the front vehicle may brake with
    longitudinal_distance_min: float  # (m)
    longitudinal_velocity_delta_time: float  # (s)
    lateral_distance_max: float  # (m): farther apart laterally, no longitudinal check

    @classmethod
    def of(cls, section: dict) -> RssParams:
        return cls(**section)


def rss_distance(v_front, v_rear, p: RssParams):
    """The net gap (m) the rear vehicle needs behind the front one (may be negative)."""
    v_front, v_rear = np.asarray(v_front, float), np.asarray(v_rear, float)
    reaction = p.rear_reaction_time + p.rear_safety_time_margin
    return v_rear * reaction + v_rear**2 / (2 * p.rear_decel) - v_front**2 / (2 * p.front_decel)


def required_gap(v_front, v_rear, p: RssParams):
    """max(d_rss, d_min): the smallest safe net gap (m)."""
    d_min = p.longitudinal_distance_min + p.longitudinal_velocity_delta_time * np.maximum(v_front, v_rear)
    return np.maximum(rss_distance(v_front, v_rear, p), d_min)


@dataclass
class GapCheck:
    safe: bool
    margin: float  # smallest (gap - required - floor) over the checked pairs and samples (m); inf: none checked
    reason: str  # which pair, when unsafe


def gap_margins(y_lc, x_lc, v_lc, length_lc, neighbours: dict, target_y: float, p: RssParams):
    """(names, margins, gaps, needs): per pair of AV_LC (front bumper x_lc, speed v_lc, lateral
    y_lc; arrays of samples) with each of `neighbours` (name -> (x front bumper, v, length)
    arrays of the same samples) on the lane at `target_y`, arrays (pairs, samples) of the net
    gap - required gap (inf where they do not overlap laterally), the net gap and the required
    one. The vehicle behind AV_LC is the rear one of its pair, the one ahead the front."""
    x_lc, v_lc, y_lc = (np.atleast_1d(np.asarray(q, float)) for q in (x_lc, v_lc, y_lc))
    overlapping = np.abs(target_y - y_lc) <= p.lateral_distance_max
    gaps, needs = [], []
    for x, v, length in neighbours.values():
        x, v = np.atleast_1d(np.asarray(x, float)), np.atleast_1d(np.asarray(v, float))
        behind = x < x_lc
        gaps.append(np.where(behind, x_lc - length_lc - x, x - length - x_lc))
        needs.append(np.where(behind, required_gap(v_lc, v, p), required_gap(v, v_lc, p)))
    gaps, needs = (np.array(q).reshape(len(neighbours), x_lc.size) for q in (gaps, needs))
    return list(neighbours), np.where(overlapping, gaps - needs, np.inf), gaps, needs


def check_gaps(y_lc, x_lc, v_lc, length_lc, neighbours: dict, target_y: float, p: RssParams, floor=0.0) -> GapCheck:
    """Whether every sample's margin (`gap_margins`) is at least `floor` (m; per sample or one
    value): 0 is the RSS rule itself; a negative floor tolerates what a plan was made with."""
    names, per_pair, gaps, needs = gap_margins(y_lc, x_lc, v_lc, length_lc, neighbours, target_y, p)
    margins = per_pair.min(axis=0, initial=np.inf)
    floor = np.broadcast_to(np.asarray(floor, float), margins.shape)
    below = margins - floor
    k = int(np.argmin(below))
    if below[k] >= 0:
        return GapCheck(True, float(below[k]), "")
    j = int(np.argmin(per_pair[:, k]))
    name, gap, need = names[j], gaps[j, k], needs[j, k]
    reason = f"{name}: net gap {gap:.1f} m below the {need:.1f} m the RSS check asks"
    if floor[k] < 0:  # the plan was made with less than the rule asks
        reason += ", worse than the plan was made with by more than the tolerance"
    return GapCheck(False, float(below[k]), reason)

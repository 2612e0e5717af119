"""Campaign intervals (experiments.intervals): Wilson's score interval against published values,
the bootstrap's percentile interval deterministic and around the statistic, Student-t of
replications and of paired differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from paretolane.experiments.intervals import bootstrap, paired_t_interval, t_interval, wilson


def test_wilson_matches_published_values():
    # Brown, Cai & DasGupta (2001) / Newcombe (1998) tables: 0/10, 5/10, 1/50, 10/10
    assert wilson(0, 10) == (0.0, pytest.approx(0.2775, abs=1e-4))
    assert wilson(5, 10) == (pytest.approx(0.2366, abs=1e-4), pytest.approx(0.7634, abs=1e-4))
    assert wilson(1, 50) == (pytest.approx(0.0035, abs=1e-4), pytest.approx(0.1050, abs=1e-4))
    assert wilson(10, 10) == (pytest.approx(0.7225, abs=1e-4), 1.0)
    assert all(math.isnan(v) for v in wilson(0, 0))


def test_bootstrap_is_deterministic_and_brackets_the_statistic():
    values = np.random.default_rng(1).normal(5.0, 1.0, 200)
    low, high = bootstrap(values, np.median, seed=7)
    assert (low, high) == bootstrap(values, np.median, seed=7)
    assert low < np.median(values) < high and high - low < 0.6  # about 2 x 1.96 x 1.25 / sqrt(200)
    assert bootstrap(np.full(20, 3.0), np.median, seed=1) == (3.0, 3.0)
    assert all(math.isnan(v) for v in bootstrap([], np.median, seed=1))


def test_t_interval_is_the_textbook_one_and_needs_two_values():
    low, high = t_interval([1.0, 2.0, 3.0, 4.0, 5.0])
    half = 2.7764451051977987 * math.sqrt(2.5) / math.sqrt(5)  # t(0.975, 4) s / sqrt(n)
    assert (low, high) == pytest.approx((3.0 - half, 3.0 + half), rel=1e-12)
    assert t_interval([7.0, 7.0, 7.0]) == (7.0, 7.0)
    assert all(math.isnan(v) for v in t_interval([1.0]))


def test_pairing_removes_what_the_seeds_share():
    """Two arms whose figures move together with the seed: their paired interval is narrow and
    excludes zero where the unpaired intervals overlap."""
    seed_effect = np.array([900.0, 1300.0, 1100.0, 1500.0, 1000.0])
    reference = seed_effect
    arm = seed_effect + np.array([48.0, 52.0, 50.0, 49.0, 51.0])
    low_a, high_a = t_interval(arm)
    low_r, high_r = t_interval(reference)
    assert low_a < high_r and low_r < high_a  # unpaired: cannot tell them apart
    mean, low, high = paired_t_interval(arm, reference)
    assert mean == pytest.approx(50.0) and 45.0 < low < 50.0 < high < 55.0
    assert all(math.isnan(v) for v in paired_t_interval([], []))

"""Campaign intervals (experiments.intervals): Wilson's score interval against published values,
the bootstrap's percentile interval deterministic and around the statistic."""

from __future__ import annotations

import math

import numpy as np
import pytest
from paretolane.experiments.intervals import bootstrap, wilson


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

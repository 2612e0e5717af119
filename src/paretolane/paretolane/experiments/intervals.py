"""Confidence intervals for campaign figures: a rate (Wilson score), any statistic (bootstrap),
and the mean of independent replications and of paired differences (Student's t).

Both are deterministic: the bootstrap draws from a generator seeded by the caller, so that a
campaign's summary is the same on every run.
"""

from __future__ import annotations

import math

import numpy as np

Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile
BOOTSTRAP_RESAMPLES = 2000


def wilson(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """Wilson's score interval for a binomial rate (Wilson 1927; Brown, Cai, DasGupta 2001);
    (nan, nan) without trials. It stays within [0, 1] and is not empty at 0 or n successes."""
    if trials == 0:
        return math.nan, math.nan
    p = successes / trials
    denominator = 1.0 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)  # exactly, where rounding would leave 1e-17
    high = 1.0 if successes == trials else min(1.0, centre + half)
    return low, high


def bootstrap(values, statistic, seed: int, resamples: int = BOOTSTRAP_RESAMPLES) -> tuple[float, float]:
    """Percentile bootstrap 95 % interval of statistic(values) (Efron & Tibshirani 1993, §13.3),
    resampling the values with replacement; (nan, nan) without values."""
    values = np.asarray(values, float)
    if values.size == 0:
        return math.nan, math.nan
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, values.size, size=(resamples, values.size))
    estimates = np.array([statistic(values[row]) for row in picks])
    low, high = np.percentile(estimates, [2.5, 97.5])
    return float(low), float(high)


def t_interval(values, level: float = 0.95) -> tuple[float, float]:
    """Student-t interval of the mean of independent replications (seeds): mean +- t(n-1) s / sqrt(n)
    (Law 2015, Simulation Modeling and Analysis, eq. 4.12); (nan, nan) with fewer than two values.
    Equal values give the point itself."""
    from scipy import stats

    values = np.asarray(values, float)
    if values.size < 2:
        return math.nan, math.nan
    mean = float(values.mean())
    half = float(stats.t.ppf(0.5 + 0.5 * level, values.size - 1) * values.std(ddof=1) / math.sqrt(values.size))
    return mean - half, mean + half


def paired_t_interval(values, reference, level: float = 0.95) -> tuple[float, float, float]:
    """Mean difference values - reference over paired replications (the same seeds: common random
    numbers) and its Student-t interval (Law 2015, §10.2.1, the paired-t confidence interval);
    (nan, nan, nan) without pairs."""
    differences = np.asarray(values, float) - np.asarray(reference, float)
    if differences.size == 0:
        return math.nan, math.nan, math.nan
    return (float(differences.mean()), *t_interval(differences, level))

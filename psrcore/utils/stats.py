"""Confidence intervals for the summaries: the papers report single runs, we add intervals."""

import numpy as np
from scipy import stats


def mean_interval(values, confidence=0.95):
    """Student t interval of the mean; a point for fewer than 2 values or no spread."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2 or np.all(values == values[0]):
        return values.mean(), values.mean()
    return stats.t.interval(confidence, len(values) - 1, loc=values.mean(), scale=stats.sem(values))


def wilson_interval(successes, n, confidence=0.95):
    """Wilson score interval of a binomial proportion ``successes / n``."""
    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / n
    centre = (p + z**2 / (2 * n)) / (1 + z**2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / (1 + z**2 / n)
    return centre - half, centre + half

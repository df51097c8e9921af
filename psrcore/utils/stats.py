"""Confidence intervals for the summaries: the papers report single runs, we add intervals."""

import numpy as np
import pandas as pd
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


def group_intervals(rows, keys, value="value", confidence=0.95, proportion=False):
    """Per group of ``keys``: count, mean and 95% interval of the column ``value``.

    The interval is Student's t of the mean, or with ``proportion=True`` (``value`` holds 0/1
    outcomes) the Wilson score interval, which stays inside [0, 1].

    Returns a DataFrame with columns ``[*keys, "n", "mean", "ci95_low", "ci95_high"]``,
    one row per group in sorted key order.
    """
    records = []
    for key, group in rows.groupby(keys, sort=True):
        if proportion:
            low, high = wilson_interval(group[value].sum(), len(group), confidence)
        else:
            low, high = mean_interval(group[value], confidence)
        records.append((*key, len(group), group[value].mean(), low, high))
    return pd.DataFrame(records, columns=[*keys, "n", "mean", "ci95_low", "ci95_high"])

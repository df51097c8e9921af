"""Confidence intervals for the summaries: the papers report single runs, we add intervals.

Every interval comes from scipy: Student's t for a mean (``scipy.stats.t``) and the Wilson
score interval of ``scipy.stats.binomtest`` for a proportion. A mean of one value has no
interval (NaN, not a zero-width one). A mean whose values live in a known range (a count of
steps, an error in degrees, a score in [0, 1]) gets its t interval intersected with that
range: the true mean lies inside the range, so the intersection covers it as often as the t
interval does, and a table never shows pushes per goal in [-43.7, 70.7].
"""

import numpy as np
import pandas as pd
from scipy import stats


def _within(low, high, bounds):
    lower, upper = bounds
    if lower is not None:
        low, high = max(low, lower), max(high, lower)
    if upper is not None:
        low, high = min(low, upper), min(high, upper)
    return low, high


def mean_interval(values, confidence=0.95, bounds=(None, None)):
    """Student t interval of the mean of ``values``, inside ``bounds``.

    Parameters
    ----------
    values : array_like of shape (n,)
    confidence : float, default=0.95
    bounds : (float or None, float or None), default=(None, None)
        The range the values (hence their mean) live in; None leaves a side open.

    Returns
    -------
    (float, float)
        ``(nan, nan)`` for fewer than 2 values; ``(mean, mean)`` when every value is equal
        (the sample has no spread, so ``scipy.stats.t`` has zero scale).
    """
    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        return np.nan, np.nan
    mean, sem = values.mean(), stats.sem(values)
    if not sem > 0:
        return _within(mean, mean, bounds)
    low, high = stats.t.interval(confidence, len(values) - 1, loc=mean, scale=sem)
    return _within(float(low), float(high), bounds)


def wilson_interval(successes, n, confidence=0.95):
    """Wilson score interval of the proportion ``successes / n`` (scipy's ``binomtest``).

    ``(nan, nan)`` for ``n = 0``; always inside [0, 1].
    """
    if n == 0:
        return np.nan, np.nan
    if successes != int(successes) or not 0 <= successes <= n:
        raise ValueError(f"successes={successes} must be an integer in [0, n={n}]")
    interval = stats.binomtest(int(successes), int(n)).proportion_ci(confidence, method="wilson")
    return float(interval.low), float(interval.high)


def group_intervals(
    rows, keys, value="value", confidence=0.95, proportion=False, bounds=(None, None)
):
    """Per group of ``keys``: count, mean and 95% interval of the column ``value``.

    The interval is Student's t of the mean inside ``bounds`` (:func:`mean_interval`), or with
    ``proportion=True`` (``value`` holds 0/1 outcomes) the Wilson score interval
    (:func:`wilson_interval`), which stays inside [0, 1].

    Returns a DataFrame with columns ``[*keys, "n", "mean", "ci95_low", "ci95_high"]``,
    one row per group in sorted key order.
    """
    records = []
    for key, group in rows.groupby(keys, sort=True):
        if proportion:
            outcomes = group[value].to_numpy(dtype=float)
            if not np.isin(outcomes, (0.0, 1.0)).all():
                raise ValueError(f"proportion=True needs 0/1 outcomes in column {value!r}")
            low, high = wilson_interval(outcomes.sum(), len(outcomes), confidence)
        else:
            low, high = mean_interval(group[value], confidence, bounds)
        records.append((*key, len(group), group[value].mean(), low, high))
    return pd.DataFrame(records, columns=[*keys, "n", "mean", "ci95_low", "ci95_high"])

"""Seeded random number generators derived from config values."""

import numbers

import numpy as np


def make_rng(seed, *keys):
    """Return a ``numpy.random.Generator`` for ``seed`` and an optional key path.

    The same ``(seed, *keys)`` always yields the same stream, and different keys
    yield statistically independent streams (``numpy.random.SeedSequence`` with
    the keys as spawn entropy). Use keys to give each trial, chunk or component
    its own stream, e.g. ``make_rng(seed, n_objects, trial)``.

    Parameters
    ----------
    seed : int
        Non-negative base seed, usually straight from the config.
    *keys : int
        Non-negative integers that name the sub-stream.

    Returns
    -------
    numpy.random.Generator
    """
    entropy = [seed, *keys]
    for position, value in enumerate(entropy):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral):
            name = "seed" if position == 0 else f"keys[{position - 1}]"
            raise TypeError(f"{name}={value!r} must be an integer")
        if value < 0:
            name = "seed" if position == 0 else f"keys[{position - 1}]"
            raise ValueError(f"{name}={value} must be >= 0")
    return np.random.default_rng(np.random.SeedSequence([int(v) for v in entropy]))

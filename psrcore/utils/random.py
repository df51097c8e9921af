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


def check_random_state(random_state, *keys):
    """The ``numpy.random.Generator`` an estimator's ``random_state`` stands for.

    Every psrcore estimator and metric reads its ``random_state`` through this function,
    so each accepts the same three kinds, as scikit-learn's estimators do:

    * None: a generator seeded from fresh OS entropy (results differ between calls);
    * an int >= 0: ``make_rng(random_state, *keys)``, the same stream on every call;
    * a ``numpy.random.Generator``: used as is (without ``keys``, so successive draws
      continue its stream), or a child spawned from it (with ``keys``).

    ``keys`` name independent sub-streams of one seed, as in :func:`make_rng`.

    Raises
    ------
    TypeError
        For anything else (a float, a string, a bool, a legacy ``RandomState``).
    ValueError
        For a negative int.
    """
    if random_state is None:
        return np.random.default_rng()
    if isinstance(random_state, np.random.Generator):
        return random_state.spawn(1)[0] if keys else random_state
    if isinstance(random_state, bool) or not isinstance(random_state, numbers.Integral):
        raise TypeError(
            f"random_state={random_state!r} must be None, an int >= 0 or a numpy.random.Generator"
        )
    if random_state < 0:
        raise ValueError(f"random_state={random_state} must be >= 0")
    return make_rng(int(random_state), *keys)


def sklearn_random_state(random_state, rng):
    """The ``random_state`` to hand a scikit-learn estimator inside a psrcore one.

    scikit-learn takes None, an int or a legacy ``RandomState``, not a ``Generator``: an
    int is passed on unchanged (the same numbers as a direct call), None stays None, and a
    Generator gives an int drawn from ``rng`` (the estimator's :func:`check_random_state`).
    """
    if random_state is None or not isinstance(random_state, np.random.Generator):
        return random_state
    return int(rng.integers(2**31 - 1))

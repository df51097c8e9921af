"""Symbolizer and RBF features; scikit-learn's estimator checks."""

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from psrcore.features import (
    IndicatorFeatures,
    PrefixIndicatorFeatures,
    RBFFeatures,
    Symbolizer,
    gaussian_kernel,
    median_bandwidth,
)


def test_median_bandwidth_hand_computed():
    # points 0, 1, 3 on a line: distances 1, 3, 2 -> median 2
    assert median_bandwidth(np.array([[0.0], [1.0], [3.0]])) == pytest.approx(2.0)
    with pytest.raises(ValueError, match="median distance is 0"):
        median_bandwidth(np.zeros((4, 2)))


def test_rbf_features_hand_computed():
    centres = np.array([[0.0, 0.0], [1.0, 1.0]])
    features = RBFFeatures(bandwidth=1.0).fit(centres)
    values = features.transform(np.array([[1.0, 0.0]]))
    np.testing.assert_allclose(values, [[np.exp(-0.5), np.exp(-0.5)]])
    np.testing.assert_allclose(gaussian_kernel(centres, centres, 2.0)[0, 1], np.exp(-2 / 8))
    assert RBFFeatures().fit(centres).bandwidth_ == pytest.approx(np.sqrt(2))
    with pytest.raises(ValueError, match="bandwidth=-1"):
        RBFFeatures(bandwidth=-1).fit(centres)
    with pytest.raises(ValueError, match="X has 3 features, but RBFFeatures is expecting 2"):
        features.transform(np.zeros((1, 3)))


def test_symbolizer_recovers_separated_clusters():
    rng = np.random.default_rng(0)
    centres = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    truth = rng.integers(3, size=300)
    X = centres[truth] + rng.normal(0, 0.5, (300, 2))
    symbols = Symbolizer(n_symbols=3, random_state=1).fit(X).predict(X)
    # the same partition up to a relabelling
    assert len({(t, s) for t, s in zip(truth, symbols, strict=True)}) == 3
    again = Symbolizer(n_symbols=3, random_state=1).fit(X).predict(X)
    np.testing.assert_array_equal(symbols, again)
    with pytest.raises(ValueError, match=r"n_symbols=400 must be in \[1, n_samples=300\]"):
        Symbolizer(n_symbols=400).fit(X)


@parametrize_with_checks([RBFFeatures(bandwidth=1.0), Symbolizer(n_symbols=2, n_init=1)])
def test_sklearn_compatible(estimator, check):
    check(estimator)


def test_indicator_features_keep_the_most_frequent_strings():
    X = np.array([[0, 1], [2, 3], [0, 1], [4, 5], [0, 1], [2, 3]])
    features = IndicatorFeatures(n_centers=2).fit(X)
    np.testing.assert_array_equal(features.centers_, [[0, 1], [2, 3]])
    np.testing.assert_array_equal(features.center_counts_, [3, 2])
    phi = features.transform(np.array([[2, 3], [4, 5], [0, 1]])).toarray()
    np.testing.assert_array_equal(phi, [[0, 1], [0, 0], [1, 0]])  # unseen [4, 5]: zeros
    with pytest.raises(ValueError, match="n_centers=0 must be None"):
        IndicatorFeatures(n_centers=0).fit(X)
    with pytest.raises(TypeError, match="2-D integer array"):
        IndicatorFeatures().fit(X.astype(float))


def test_prefix_indicators_keep_each_lengths_most_frequent_prefixes():
    X = np.array([[0, 1, 2, 3], [0, 1, 4, 5], [0, 1, 2, 3], [6, 7, 2, 3]])
    features = PrefixIndicatorFeatures(n_centers=1, step=2).fit(X)
    # one prefix kept per length: (0, 1) of 3, then (0, 1, 2, 3) of 2
    np.testing.assert_array_equal(features.lengths_[0].centers_, [[0, 1]])
    np.testing.assert_array_equal(features.lengths_[1].centers_, [[0, 1, 2, 3]])
    phi = features.transform(np.array([[0, 1, 4, 5], [6, 7, 2, 3], [0, 1, 2, 3]])).toarray()
    # a rare whole string ([0, 1, 4, 5]) keeps the feature of its frequent first step
    np.testing.assert_array_equal(phi, [[1, 0], [0, 0], [1, 1]])
    assert PrefixIndicatorFeatures(step=2).fit(X).transform(X).shape == (4, 2 + 3)
    with pytest.raises(ValueError, match=r"step=3 must be an integer >= 1 dividing"):
        PrefixIndicatorFeatures(step=3).fit(X)
    with pytest.raises(ValueError, match=r"X must have shape \(n, 4\)"):
        features.transform(X[:, :2])


def test_distinct_rows_are_numpys_unique_rows():
    from psrcore.features.indicator import _distinct_rows

    X = np.random.default_rng(0).integers(-3, 4, size=(5000, 3))
    distinct, ids = _distinct_rows(X)
    expected, inverse = np.unique(X, axis=0, return_inverse=True)
    np.testing.assert_array_equal(distinct, expected)
    np.testing.assert_array_equal(ids, inverse.ravel())

"""Regression baselines of paper 001: hand-computed values and scikit-learn's checks."""

import numpy as np
import pytest
from sklearn.utils.estimator_checks import parametrize_with_checks

from psrcore.baselines import KernelRegression, NearestNeighbor


def test_kernel_regression_hand_computed():
    X, y = np.array([[0.0], [1.0], [3.0]]), np.array([0.0, 1.0, 2.0])
    model = KernelRegression(bandwidth=1.0).fit(X, y)
    weights = np.exp(-np.array([0.25, 0.25, 6.25]) / 2)  # query 0.5
    assert model.predict([[0.5]])[0] == pytest.approx(weights @ y / weights.sum())
    assert KernelRegression().fit(X, y).bandwidth_ == pytest.approx(2.0)  # median distance
    # far from the data every weight would underflow: the nearest output, not NaN
    assert model.predict([[1e4]])[0] == pytest.approx(2.0)
    two_outputs = KernelRegression(bandwidth=1.0).fit(X, np.c_[y, -y]).predict([[0.5]])
    np.testing.assert_allclose(
        two_outputs[0], [model.predict([[0.5]])[0], -model.predict([[0.5]])[0]]
    )
    with pytest.raises(ValueError, match="bandwidth=0 must be 'median' or a positive number"):
        KernelRegression(bandwidth=0).fit(X, y)


def test_nearest_neighbor_hand_computed():
    X, y = np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([[1.0, 5.0], [3.0, 7.0]])
    model = NearestNeighbor().fit(X, y)
    np.testing.assert_array_equal(model.predict([[0.4, 1.0], [1.6, -1.0]]), y)


def test_kernel_regression_tends_to_the_regression_function():
    rng = np.random.default_rng(0)
    X = rng.uniform(-2, 2, (3000, 1))
    y = np.sin(2 * X[:, 0]) + rng.normal(0, 0.1, 3000)
    grid = np.linspace(-1.5, 1.5, 50)[:, None]
    error = np.abs(KernelRegression(bandwidth=0.1).fit(X, y).predict(grid) - np.sin(2 * grid[:, 0]))
    assert error.max() < 0.1


@parametrize_with_checks([KernelRegression(), NearestNeighbor()])
def test_sklearn_compatible(estimator, check):
    check(estimator)

"""Lazy Gaussian kernels and pivoted incomplete Cholesky against exact kernel matrices."""

import numpy as np
import pytest

from psrcore.features.rbf import gaussian_kernel, median_bandwidth
from psrcore.kernels import GaussianKernel, incomplete_cholesky, subsample_median_bandwidth


def _points(n=80, dim=3, seed=0):
    return np.random.default_rng(seed).normal(size=(n, dim))


class _Recording(GaussianKernel):
    """Records every request, so tests can check no n x n matrix is ever asked for."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.requests = []

    def columns(self, index):
        self.requests.append(len(index))
        return super().columns(index)


def test_gaussian_kernel_columns_are_exact_window_products():
    rng = np.random.default_rng(1)
    actions, observations = rng.normal(size=(30, 2)), rng.normal(size=(30, 4))
    starts = np.arange(0, 28, 2)
    kernel = GaussianKernel([actions / 0.7, observations / 1.3], starts, length=2)
    # the same windows concatenated, with one product Gaussian per variable and step
    windows = np.hstack(
        [np.hstack([actions / 0.7, observations / 1.3])[starts + s] for s in (0, 1)]
    )
    exact = gaussian_kernel(windows, windows, 1.0)
    np.testing.assert_allclose(kernel.columns(np.arange(len(starts))), exact, atol=1e-12)
    np.testing.assert_allclose(kernel.columns([3, 0]), exact[:, [3, 0]], atol=1e-12)
    np.testing.assert_array_equal(kernel.diagonal(), np.ones(len(starts)))


@pytest.mark.parametrize("pivoting", ["random", "greedy"])
@pytest.mark.parametrize("block_size", [1, 16])
def test_full_rank_reproduces_the_exact_kernel_matrix(pivoting, block_size):
    X = _points()
    exact = gaussian_kernel(X, X, 0.5)  # narrow: numerically full rank
    assert np.linalg.eigvalsh(exact).min() > 1e-6
    kernel = _Recording([X / 0.5])
    result = incomplete_cholesky(kernel, rank=len(X), block_size=block_size, pivoting=pivoting)
    assert result.factor.shape == (len(X), len(X))
    assert len(set(result.pivots)) == len(X)
    np.testing.assert_allclose(result.factor @ result.factor.T, exact, atol=1e-9)
    assert result.residual_trace == pytest.approx(0.0, abs=1e-8)
    np.testing.assert_allclose(np.triu(result.factor[result.pivots], 1), 0.0, atol=1e-9)
    assert max(kernel.requests) <= block_size  # columns only, never the n x n matrix


@pytest.mark.parametrize("pivoting", ["random", "greedy"])
def test_error_falls_as_rank_grows(pivoting):
    X = _points(n=150)
    exact = gaussian_kernel(X, X, 1.5)
    traces, norms = [], []
    for rank in (2, 5, 10, 20, 40, 80):
        result = incomplete_cholesky(exact, rank, pivoting=pivoting, block_size=8)
        residual = exact - result.factor @ result.factor.T
        assert result.residual_trace == pytest.approx(np.trace(residual), abs=1e-9)
        assert np.linalg.eigvalsh(residual).min() > -1e-9  # the residual stays PSD
        traces.append(result.residual_trace)
        norms.append(np.linalg.norm(residual))
    assert all(np.diff(traces) < 0) and all(np.diff(norms) < 0)
    assert traces[-1] < 1e-3 * np.trace(exact) < traces[0]


def test_blocked_greedy_pivots_are_the_classic_greedy_order():
    X = _points(n=120)
    exact = gaussian_kernel(X, X, 1.0)
    classic = incomplete_cholesky(exact, 30, pivoting="greedy", block_size=1)
    blocked = incomplete_cholesky(exact, 30, pivoting="greedy", block_size=16)
    np.testing.assert_array_equal(blocked.pivots, classic.pivots)
    residual = np.diag(exact).copy()  # first pivot: the largest diagonal (all 1: index 0)
    assert classic.pivots[0] == np.argmax(residual)


def test_tolerance_stops_early_and_seed_is_reproducible():
    X = _points(n=200)
    exact = gaussian_kernel(X, X, 2.0)
    result = incomplete_cholesky(exact, rank=200, tol=1e-3, random_state=3)
    assert result.factor.shape[1] < 200
    assert result.residual_trace <= 1e-3 * result.trace
    again = incomplete_cholesky(exact, rank=200, tol=1e-3, random_state=3)
    np.testing.assert_array_equal(result.pivots, again.pivots)


def test_nearest_pivot_and_nystrom_features():
    X = _points(n=100)
    kernel = GaussianKernel([X])
    result = incomplete_cholesky(kernel, rank=25, return_nearest=True)
    values = kernel.columns(result.pivots)  # K[:, pivots]
    np.testing.assert_array_equal(result.nearest, values.argmax(axis=1))
    np.testing.assert_array_equal(result.nearest[result.pivots], np.arange(25))
    # Nystrom coordinates of training rows are their factor rows
    np.testing.assert_allclose(result.features(values.T), result.factor, atol=1e-8)
    np.testing.assert_allclose(result.pivot_inverse() @ values.T, result.factor.T, atol=1e-8)


def test_subsample_median_bandwidth():
    X = _points(n=300)
    assert subsample_median_bandwidth(X, max_samples=500) == pytest.approx(median_bandwidth(X))
    big = _points(n=3000, dim=2).astype(np.float32)
    first = subsample_median_bandwidth(big, random_state=1)
    assert first == subsample_median_bandwidth(big, random_state=1)
    assert first == pytest.approx(median_bandwidth(big, max_samples=3000), rel=0.05)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"rank": 0}, ValueError, "rank=0 must be >= 1"),
        ({"rank": 2.5}, TypeError, "rank=2.5 must be an integer"),
        ({"rank": 3, "tol": 1.5}, ValueError, r"tol=1.5 must be a number in \[0, 1\)"),
        ({"rank": 3, "block_size": 0}, ValueError, "block_size=0 must be >= 1"),
        ({"rank": 3, "pivoting": "best"}, ValueError, "pivoting='best' must be one of"),
    ],
)
def test_invalid_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        incomplete_cholesky(np.eye(4), **kwargs)

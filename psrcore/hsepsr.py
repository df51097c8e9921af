"""Hilbert space embedding of a PSR at tens of thousands of frames (paper 001, §IV, §V-B).

The dense model (eqs. 13-20) keeps a weight on each of the T training samples
``(a_i, o_i, h_i)``; a sample's test is the window of ``test_length`` steps
starting at i (paper: 1-step tests ``(a_i, o_i)``) and its shifted test starts
at i + 1. A filter step costs O(T^3) (paper 001: "an intractable 30000^3").

Low-rank model
--------------
Every kernel is a product of Gaussians (one per step and variable, the median
trick for each bandwidth) and is factored by pivoted incomplete Cholesky
(:mod:`psrcore.kernels`): ``G_OO ~ L_O L_O^T``, ``G_AA ~ L_A L_A^T`` and tests
``G_TT ~ L_T L_T^T``, ``G_TT' ~ L_T L_T'^T``. With T x r factors alone the
diagonal weightings of eqs. 19-20 still cost O(T r^2) per step, because
``L_O^T diag(alpha) L_O`` changes with the state. So the samples are also
grouped into at most ``r`` clusters: one per pivot of the test factor, each
sample joining the pivot whose test is nearest (largest kernel value; the
incomplete Cholesky records it while it evaluates the pivot columns). Weights
are then constant within a cluster and every sample's features are replaced by
their cluster means ``Lbar = mean of L over the cluster``. (Clustering on the
extended tests, ``test_length + 1`` steps, costs one more factorisation and was
no more accurate on the linear-Gaussian test system, nor on the benchmark.)
Writing ``m_c`` for the mass of cluster c (the sum of its samples' weights),
``N = diag(cluster sizes)``, ``Gbar_X = Lbar_X Lbar_X^T``, ``mu = ridge * T`` and
``mu_O = observation_ridge * T`` (the same unless set),
eqs. 18-20 with every sample replaced by its cluster mean are, exactly::

    (18)  m~   = (Gbar_TT + mu N^-1)^-1 Gbar_TT' m
    (19)  m^a  = m~ o (N^-1 (Gbar_AA + mu N^-1)^-1 kbar_A(a))
    (20)  m^ao = (diag(m^a) Gbar_OO + mu_O I)^-1 diag(m^a) kbar_O(o)

with ``kbar_X(x) = Lbar_X z_X(x)`` from the Nystrom coordinates ``z_X`` of a new
point (kernel values against the r pivots). All operators are r x r and
precomputed; a step costs O(r^2) per conjugate-gradient iteration plus
O(r n_features) for the kernel of the new observation and the prediction, and
never touches T. With rank >= T every sample is its own
cluster, the factors are exact, and the model is the dense one
(:mod:`psrcore._reference.dense_hsepsr`).

Predictions (eq. 21, §V-B.3) from ``mu_O = sum_c m^a_c mean_O(c)``:
``"expected"`` is the weighted average ``sum_c m^a_c obar_c`` of the
training observations (cluster means precomputed as an r x n_features matrix);
``"map"`` is the training observation ``o_j`` maximising
``<mu_O, phi(o_j)> ~ sum_c m^a_c (Lbar_O L_O^T)[c, j]``, with the r x T matrix
precomputed (float32, 120 MB at T = 30000) and only the rows of clusters with
non-zero weight read: an O(|support| T) product per step (at most 30 Mflop at
T = 30000, r = 1000), the only per-step cost that grows with T.

Negative and vanishing weights
------------------------------
The ridge regressions of eqs. 18-19 and KBR (eq. 20) can return negative
weights, and far from the data all weights can vanish. After each of eqs.
18, 19 and 20 the weights are clipped at zero and renormalised to sum to one
(a state is a probability measure over clusters; this also fixes the scale at
which ``mu`` acts in eq. 20, which the paper leaves open). If the positive mass
is zero or below 1e-12 of the absolute mass, the step is skipped and the
previous weights kept: eq. 18 falls back to the stationary state (eq. 17),
eq. 19 to the extended state (an action unlike any training action carries no
information), eq. 20 to the action-conditioned state (likewise for an
observation). Clipped weights are exactly zero, so eq. 20 is solved on the
support only, in the symmetric form ``D (D Gbar D + mu_O I)^-1 D kbar`` with
``D = diag(m^a)^(1/2)`` by conjugate gradients: its condition number is at
most ``1 + 1/mu_O`` because ``trace(D Gbar D) <= 1``.

Batched evaluation
------------------
``filter_predictors_many``, ``predict_sequence_many`` and ``filter_many`` advance n
sequences (start points) one step at a time, so each of eqs. 18-21 becomes a product
of an (n, r) block instead of n matrix-vector products: eq. 20 runs one conjugate-gradient
iteration for all n systems at once, on the full index set (``D`` is zero off each
support, so that is each support's system), and MAP regroups the scores as
``u . l_j`` with ``u = Lbar_O^T m^a`` and ``l_j`` the row of L_O of frame j: one
product of all n priors against the first 256 columns of every frame, a Cauchy-Schwarz
bound on the rest, and an exact rescoring of the frames the bound cannot rule out; a
prior that leaves more than T / 32 of them (near-ties, as runs of nearly equal depth
frames give) takes the full product with every frame instead
(``HSEPSR._map_frames``). Only summation order differs from the per-step path.
"""

import contextlib
import numbers
from collections.abc import Callable, Iterable, Mapping, Sequence
from contextlib import AbstractContextManager
from typing import Any, Self

import numpy as np
import scipy.sparse
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import cho_factor, cho_solve
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import ThreadpoolController

from psrcore._hsepsr_batched import conjugate_gradient_many, map_argmax
from psrcore.base import BatchedSequenceModel
from psrcore.data import Trajectory, as_trajectory_list, stack_padded
from psrcore.exceptions import InvalidStateError, UnseenActionError
from psrcore.kernels import (
    GaussianKernel,
    IncompleteCholesky,
    incomplete_cholesky,
    subsample_median_bandwidth,
)
from psrcore.utils.random import check_random_state
from psrcore.utils.validation import check_int

__all__ = ["HSEPSR"]

MODES = ("expected", "map")
_VANISHING = 1e-12
_MAP_HEAD = 256  # columns of L_O in the batched MAP search (HSEPSR._map_frames)
_MAP_DENSE_FRACTION = 32  # a row with over T / 32 MAP candidates takes the full product
_BLAS: dict[str, Any] = {}


def _one_blas_thread() -> AbstractContextManager[Any]:
    """Context: BLAS in one thread for the per-step products.

    A step is a handful of matrix-vector products (memory bound, ~10 Mflop):
    extra BLAS threads do not speed them up, and on shared cores each product
    waits for a descheduled partner thread (measured: 6-8x slower with 2 threads
    on 2 busy cores). Fitting keeps the caller's thread limit.
    """
    if "controller" not in _BLAS:
        _BLAS["controller"] = ThreadpoolController()
    return _BLAS["controller"].limit(limits=1, user_api="blas")


def _batch_blas_threads(n_sequences: int) -> AbstractContextManager[Any]:
    """Context of a batched step over ``n_sequences``: the caller's BLAS threads from 16 on.

    From about 16 rows the batched products are matrix-matrix and compute bound, so more
    threads do speed them up (the caller caps them, as a Snakemake job caps them to its
    ``threads``); smaller batches are matrix-vector products like a single step's and run
    in one thread (:func:`_one_blas_thread`).
    """
    return contextlib.nullcontext() if n_sequences >= 16 else _one_blas_thread()


def _check_positive(name: str, value: float, allow_zero: bool = False) -> None:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not np.isfinite(value):
        raise TypeError(f"{name}={value!r} must be a number")
    if value < 0 or (value == 0 and not allow_zero):
        raise ValueError(f"{name}={value} must be {'>= 0' if allow_zero else '> 0'}")


def _bandwidth_pair(
    bandwidth: str | float | Sequence[str | float],
) -> Sequence[str | float]:
    """(action, observation) bandwidth specs from "median", a number or a pair."""
    pair = bandwidth if isinstance(bandwidth, tuple | list) else (bandwidth, bandwidth)
    if len(pair) != 2:
        raise ValueError(f"bandwidth={bandwidth!r} must be 'median', a number or a pair")
    for value in pair:
        if isinstance(value, str):
            if value != "median":
                raise ValueError(f"bandwidth={bandwidth!r}: {value!r} must be 'median'")
        else:
            _check_positive("bandwidth", value)
    return pair


def positive_weights(
    weights: NDArray[np.float64], fallback: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Clip ``weights`` at zero and normalise to sum 1; ``fallback`` if they vanish.

    Vanishing means no positive mass, or less than 1e-12 of the absolute mass
    (see the module docstring). Rows of a 2-D ``weights`` are treated separately,
    each falling back to its row of ``fallback`` (broadcast).
    """
    positive = np.maximum(weights, 0.0)
    total = positive.sum(axis=-1, keepdims=True)
    vanished = (
        ~np.isfinite(total)
        | (total <= _VANISHING * np.abs(weights).sum(axis=-1, keepdims=True))
        | (total <= 0)
    )
    if weights.ndim == 1:
        return fallback if vanished[0] else positive / total
    return np.where(vanished, fallback, positive / np.where(vanished, 1.0, total))


# ------------------------------------------------------------------ data preparation
def training_steps(
    trajectories: Trajectory | Iterable[Trajectory], test_length: int
) -> tuple[NDArray[Any], NDArray[Any], NDArray[np.intp], bool]:
    """Stacked per-step arrays and the steps that are training samples.

    Returns ``(actions, observations, samples, discrete_actions)``: a step i is a
    sample if its test (``test_length`` steps from i) and its shifted test (from
    i + 1) lie in its trajectory.
    """
    trajectories = as_trajectory_list(trajectories)
    if trajectories[0].discrete:
        raise TypeError(
            "HSEPSR needs continuous observations of shape (n_steps, n_features); "
            "one-hot encode discrete symbols"
        )
    discrete_actions = trajectories[0].discrete_actions
    pieces, offset = [], 0
    for trajectory in trajectories:
        pieces.append(offset + np.arange(max(len(trajectory) - test_length, 0)))
        offset += len(trajectory)
    samples = np.concatenate(pieces)
    if len(samples) < 2:
        longest = max(len(t) for t in trajectories)
        raise ValueError(
            f"test_length={test_length} leaves fewer than 2 training samples "
            f"(a trajectory needs > test_length steps; longest: {longest})"
        )
    actions = np.concatenate([t.actions for t in trajectories])
    observations = np.concatenate([t.observations for t in trajectories])
    return actions, observations, samples, discrete_actions


def scale_block(
    values: ArrayLike, center: ArrayLike, bandwidth: float, dtype: type[np.floating[Any]]
) -> NDArray[np.floating[Any]]:
    """(values - center) / bandwidth in ``dtype``, so the Gaussian kernel has unit bandwidth."""
    scaled = np.asarray(values, dtype=dtype) - np.asarray(center, dtype=dtype)
    scaled *= dtype(1.0 / bandwidth)
    return scaled


class _Pivots:
    """Pivot rows with their squared norms, for the kernel column of a new point."""

    def __init__(self, rows: NDArray[np.floating[Any]]) -> None:
        self.rows = rows
        self.norms = np.einsum("ij,ij->i", rows, rows, dtype=np.float64)

    def kernel(self, point: NDArray[np.floating[Any]]) -> NDArray[np.float64]:
        """exp(-||p_j - x||^2 / 2) for every pivot p_j: one matrix-vector product.

        ``point`` of shape (n_features,), or (n_features, n_points) for a block of
        columns, one per point.
        """
        cross = self.rows @ point.astype(self.rows.dtype, copy=False)
        if point.ndim == 1:
            squared = self.norms + point @ point - 2.0 * cross
        else:
            squared = self.norms[:, None] + np.einsum("ij,ij->j", point, point) - 2.0 * cross
        return np.exp(-0.5 * np.maximum(squared, 0.0))


def _mean_rows(
    values: NDArray[Any], rows: NDArray[np.intp], chunk: int = 4096
) -> NDArray[np.float64]:
    """Mean of ``values[rows]`` in float64 without copying all the rows at once."""
    total = np.zeros(values.shape[1])
    for start in range(0, len(rows), chunk):
        total += values[rows[start : start + chunk]].sum(axis=0, dtype=np.float64)
    return total / len(rows)


def _conjugate_gradient(
    matvec: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    rhs: NDArray[np.float64],
    tol: float = 1e-10,
    max_iter: int = 1000,
) -> NDArray[np.float64]:
    """Solve an SPD system; the iteration count is bounded by the size of ``rhs``."""
    solution = np.zeros_like(rhs)
    residual = rhs.copy()
    direction = residual.copy()
    norm = residual @ residual
    threshold = tol**2 * norm
    for _ in range(min(max_iter, len(rhs))):
        if norm <= threshold:
            break
        product = matvec(direction)
        step = norm / (direction @ product)
        solution += step * direction
        residual -= step * product
        norm, previous = residual @ residual, norm
        direction = residual + (norm / previous) * direction
    return solution


class HSEPSR(BatchedSequenceModel, BaseEstimator):
    """Hilbert space embedding of a predictive state representation (paper 001).

    A model of the protocol of :mod:`psrcore.base`, split as filterpy splits a Kalman
    step: ``prior = propagate(state, action)`` is eqs. 18-19 (the masses m^a),
    ``predict_from_prior(prior, mode)`` is eq. 21 in ``mode`` "expected" (the weighted
    average of training observations) or "map" (the most probable training observation),
    and ``condition(prior, observation)`` is eq. 20; ``update`` and ``predict(state,
    action, mode=...)`` compose them. The ``*_many`` forms batch all of it over sequences.

    Parameters
    ----------
    rank : int, default=1000
        Incomplete-Cholesky rank of every Gram matrix and number of sample
        clusters (the state dimension). Capped at the number of samples; at that
        cap the model equals the dense one.
    ridge : float, default=1e-3
        lambda of eqs. 18-19 (and of eq. 20 unless ``observation_ridge`` is set); the
        regularisers are ``lambda * T``.
    observation_ridge : float or None, default=None
        lambda of the kernel Bayes rule, eq. 20. The paper uses one lambda throughout; KBR
        itself has two regularisers, one for the prior's operator and one for the
        posterior's (Fukumizu, Song & Gretton 2013, eps and delta), and the two play
        different parts here: eqs. 18-19 carry the state forward and a small lambda there
        makes long-range predictions over-confident, while eq. 20 conditions on the
        observation and a small lambda there sharpens the filter. None: ``ridge``.
    bandwidth : "median", float or (action, observation) pair, default="median"
        Gaussian kernel widths; "median" is the median trick [paper 001, §V-B.2]
        on a seeded subsample of 2000 rows.
    test_length : int, default=1
        Steps per test (paper: 1).
    tol : float, default=1e-10
        Relative residual trace at which an incomplete Cholesky stops early.
    block_size : int, default=64
        Kernel columns evaluated together in the incomplete Cholesky.
    random_state : None, int or numpy.random.Generator, default=0
        Seed of the bandwidth subsamples and the pivot draws
        (:func:`psrcore.utils.random.check_random_state`).

    Attributes
    ----------
    rank_ : int
        Number of clusters (state dimension).
    n_samples_ : int
        T, the number of training samples.
    bandwidth_action_, bandwidth_observation_ : float
    factor_ranks_ : dict of str to int
        Ranks reached by the factors of "observations", "actions", "tests" and
        "clusters".
    cluster_sizes_ : ndarray of shape (rank_,)
        Samples per cluster (the diagonal of N).
    cluster_observations_ : ndarray of shape (rank_, n_features)
        Mean training observation of each cluster (for ``mode="expected"``).
    initial_state_ : ndarray of shape (rank_,)
        Stationary state (eq. 17): cluster sizes / T.
    """

    # fitted attributes (set by ``fit``)
    rank_: int
    n_samples_: int
    discrete_actions_: bool
    n_actions_: int
    n_features_: int
    n_action_features_: int
    bandwidth_action_: float
    bandwidth_observation_: float
    factor_ranks_: dict[str, int]
    cluster_sizes_: NDArray[np.float64]
    cluster_observations_: NDArray[np.float64]
    initial_state_: NDArray[np.float64]
    _observation_mu: float
    _action_center: NDArray[np.float64]
    _observation_center: NDArray[np.float64]
    _dtype: type[np.floating[Any]]
    _cluster_mean: Any  # scipy.sparse.csr_matrix, (rank_, T)
    _transition: NDArray[np.float64]
    _action_operator: NDArray[np.float64]
    _action_pivots: _Pivots
    _observation_gram: NDArray[np.float64]
    _observation_operator: NDArray[np.float64]
    _observation_pivots: _Pivots
    _expected_operator: NDArray[Any]
    _map_scores: NDArray[np.float32]
    _map_observations: NDArray[Any]
    _map_rows: NDArray[np.intp]
    _observation_means: NDArray[np.float64]
    _map_factor: NDArray[np.float32]
    _map_head: NDArray[np.float32]
    _map_tail_norms: NDArray[np.float64]

    def __init__(
        self,
        rank: int = 1000,
        ridge: float = 1e-3,
        observation_ridge: float | None = None,
        bandwidth: str | float | Sequence[str | float] = "median",
        test_length: int = 1,
        tol: float = 1e-10,
        block_size: int = 64,
        random_state: int | np.random.Generator | None = 0,
    ) -> None:
        self.rank = rank
        self.ridge = ridge
        self.observation_ridge = observation_ridge
        self.bandwidth = bandwidth
        self.test_length = test_length
        self.tol = tol
        self.block_size = block_size
        self.random_state = random_state

    # ------------------------------------------------------------------ fit
    def _validate_params(self) -> Sequence[str | float]:
        check_int("rank", self.rank, 1)
        _check_positive("ridge", self.ridge)
        if self.observation_ridge is not None:
            _check_positive("observation_ridge", self.observation_ridge)
        check_int("test_length", self.test_length, 1)
        check_int("block_size", self.block_size, 1)
        check_random_state(self.random_state)
        if isinstance(self.tol, bool) or not isinstance(self.tol, numbers.Real):
            raise TypeError(f"tol={self.tol!r} must be a number")
        if not 0 <= self.tol < 1:
            raise ValueError(f"tol={self.tol} must be in [0, 1)")
        return _bandwidth_pair(self.bandwidth)

    def fit(self, trajectories: Trajectory | Iterable[Trajectory], y: object = None) -> Self:
        """Gram factors, clusters and the operators of eqs. 18-20 (eqs. 13-17).

        Parameters
        ----------
        trajectories : Trajectory or list of Trajectory
            Continuous observations; discrete actions are one-hot encoded.

        Returns
        -------
        self
        """
        bandwidths = self._validate_params()
        actions, observations, samples = self._fit_steps(trajectories)
        blocks = self._fit_scaling(actions, observations, samples, bandwidths)
        self.n_samples_ = len(samples)
        self._observation_mu = self.observation_lambda() * self.n_samples_
        factors = self._fit_factors(blocks, samples)
        self._fit_clusters(factors, samples)
        self._fit_operators(factors, blocks, observations, samples)
        return self

    def observation_lambda(self) -> float:
        """lambda of eq. 20: ``observation_ridge``, or ``ridge`` when that is None."""
        return self.ridge if self.observation_ridge is None else self.observation_ridge

    def _fit_steps(
        self, trajectories: Trajectory | Iterable[Trajectory]
    ) -> tuple[NDArray[Any], NDArray[Any], NDArray[np.intp]]:
        """Per-step arrays and samples (:func:`training_steps`); discrete actions one-hot."""
        actions, observations, samples, discrete = training_steps(trajectories, self.test_length)
        self.discrete_actions_ = discrete
        if discrete:
            self.n_actions_ = int(actions.max()) + 1
            actions = np.eye(self.n_actions_)[actions]
        return actions, observations, samples

    def _fit_scaling(
        self,
        actions: NDArray[Any],
        observations: NDArray[Any],
        samples: NDArray[np.intp],
        bandwidths: Sequence[str | float],
    ) -> tuple[NDArray[np.floating[Any]], NDArray[np.floating[Any]]]:
        """Median-trick bandwidths and unit-bandwidth copies of the steps."""
        rng = check_random_state(self.random_state, 0)
        sigma = []
        for spec, values in zip(bandwidths, (actions, observations), strict=True):
            # the median trick on a seeded subsample of the samples (never a copy of all)
            rows = np.sort(rng.choice(samples, min(len(samples), 2000), replace=False))
            sigma.append(
                subsample_median_bandwidth(values[rows]) if spec == "median" else float(spec)
            )
        self.bandwidth_action_, self.bandwidth_observation_ = sigma
        self.n_features_ = observations.shape[1]
        self.n_action_features_ = actions.shape[1]
        self._action_center = actions[samples].mean(axis=0)
        # float32 observations stay float32 (30000 x 3072 is 370 MB)
        self._dtype = np.float32 if observations.dtype == np.float32 else np.float64
        self._observation_center = _mean_rows(observations, samples)
        scaled_actions = scale_block(actions, self._action_center, sigma[0], np.float64)
        scaled_observations = scale_block(
            observations, self._observation_center, sigma[1], self._dtype
        )
        return scaled_actions, scaled_observations

    def _factor(
        self,
        blocks: Sequence[NDArray[np.floating[Any]]],
        starts: NDArray[np.intp],
        length: int,
        key: int,
        nearest: bool = False,
    ) -> IncompleteCholesky:
        return incomplete_cholesky(
            GaussianKernel(blocks, starts, length),
            self.rank,
            tol=self.tol,
            block_size=self.block_size,
            random_state=check_random_state(self.random_state, key),
            return_nearest=nearest,
        )

    def _fit_factors(
        self, blocks: Sequence[NDArray[np.floating[Any]]], samples: NDArray[np.intp]
    ) -> dict[str, Any]:
        """Incomplete Cholesky of G_OO, G_AA and the tests (eqs. 13-16)."""
        scaled_actions, scaled_observations = blocks
        test_starts = np.union1d(samples, samples + 1)  # rows of Upsilon_T and Upsilon_T'
        factors: dict[str, Any] = {
            "observations": self._factor([scaled_observations], samples, 1, 1),
            "actions": self._factor([scaled_actions], samples, 1, 2),
            "tests": self._factor(blocks, test_starts, self.test_length, 3, nearest=True),
        }
        self.factor_ranks_ = {name: f.factor.shape[1] for name, f in factors.items()}
        tests = factors.pop("tests")
        rows, shifted = (
            np.searchsorted(test_starts, samples),
            np.searchsorted(test_starts, samples + 1),
        )
        factors["tests"], factors["shifted_tests"] = tests.factor[rows], tests.factor[shifted]
        factors["nearest_test_pivot"] = tests.nearest[rows]
        return factors

    def _fit_clusters(self, factors: dict[str, Any], samples: NDArray[np.intp]) -> None:
        """Samples grouped by their nearest test pivot; empty groups dropped."""
        _, assignment = np.unique(factors["nearest_test_pivot"], return_inverse=True)
        self.rank_ = int(assignment.max()) + 1
        self.cluster_sizes_ = np.bincount(assignment, minlength=self.rank_).astype(float)
        # mean over each cluster as a sparse (rank_, T) matrix
        self._cluster_mean = scipy.sparse.csr_matrix(
            (1.0 / self.cluster_sizes_[assignment], (assignment, np.arange(len(samples)))),
            shape=(self.rank_, len(samples)),
        )
        self.initial_state_ = self.cluster_sizes_ / len(samples)  # eq. 17

    def _fit_operators(
        self,
        factors: dict[str, Any],
        blocks: Sequence[NDArray[np.floating[Any]]],
        observations: NDArray[Any],
        samples: NDArray[np.intp],
    ) -> None:
        mu = self.ridge * self.n_samples_
        actions, obs = factors["actions"], factors["observations"]
        mean = {  # Lbar: cluster means of the factor rows
            "tests": self._cluster_mean @ factors["tests"],
            "shifted_tests": self._cluster_mean @ factors["shifted_tests"],
            "actions": self._cluster_mean @ actions.factor,
            "observations": self._cluster_mean @ obs.factor,
        }
        ridge = np.diag(mu / self.cluster_sizes_)
        # eq. 18: (Gbar_TT + mu N^-1)^-1 Gbar_TT'
        gram_tests = cho_factor(mean["tests"] @ mean["tests"].T + ridge, lower=True)
        self._transition = cho_solve(gram_tests, mean["tests"] @ mean["shifted_tests"].T)
        # eq. 19: N^-1 (Gbar_AA + mu N^-1)^-1 Lbar_A L_P^-1, applied to k(pivots, a)
        gram_actions = cho_factor(mean["actions"] @ mean["actions"].T + ridge, lower=True)
        regression = cho_solve(gram_actions, mean["actions"]) / self.cluster_sizes_[:, None]
        self._action_operator = regression @ actions.pivot_inverse()
        self._action_pivots = _Pivots(blocks[0][samples[actions.pivots]])
        # eq. 20: Gbar_OO, and kbar_O(o) = Lbar_O L_P^-1 k(pivots, o)
        self._observation_gram = mean["observations"] @ mean["observations"].T
        self._observation_operator = mean["observations"] @ obs.pivot_inverse()
        self._observation_pivots = _Pivots(blocks[1][samples[obs.pivots]])
        # eq. 21: cluster-mean observations; MAP scores L_O (Lbar_O^T m^a)
        # samples are the steps minus the last test_length of each trajectory
        step_mean = scipy.sparse.csr_matrix(
            (
                self._cluster_mean.data.astype(observations.dtype),
                samples[self._cluster_mean.indices],
                self._cluster_mean.indptr,
            ),
            shape=(self.rank_, len(observations)),
        )
        self.cluster_observations_ = np.asarray(step_mean @ observations, dtype=np.float64)
        self._expected_operator = self.cluster_observations_.T.astype(self._dtype)
        # MAP: scores_j = <mu_O, phi(o_j)> = sum_c m^a_c (Lbar_O L_O^T)[c, j]
        self._map_scores = np.asarray(mean["observations"] @ obs.factor.T, dtype=np.float32)
        self._map_observations, self._map_rows = observations, samples
        # batched MAP (_map_frames): the same scores as u . l_j, u = Lbar_O^T m^a
        head = min(_MAP_HEAD, obs.factor.shape[1])
        self._observation_means = mean["observations"]
        self._map_factor = obs.factor.astype(np.float32)
        self._map_head = np.ascontiguousarray(self._map_factor[:, :head].T)
        self._map_tail_norms = np.linalg.norm(obs.factor[:, head:], axis=1)

    # -------------------------------------------------------------- filter
    def initial_state(self) -> NDArray[np.float64]:
        """Stationary state, eq. 17: the mass of each cluster is its share of T."""
        check_is_fitted(self, "initial_state_")
        return self.initial_state_.copy()

    def _step_context(self) -> AbstractContextManager[Any]:
        return _one_blas_thread()

    def _check_state(self, state: ArrayLike) -> NDArray[np.float64]:
        if not hasattr(self, "initial_state_"):
            check_is_fitted(self, "initial_state_")
        checked = np.asarray(state, dtype=np.float64)
        if checked.shape != (self.rank_,) or not np.isfinite(checked).all():
            raise InvalidStateError(f"state must be a finite vector of shape ({self.rank_},)")
        return checked

    def _action_vector(self, action: Any) -> NDArray[np.float64]:
        if self.discrete_actions_:
            if isinstance(action, bool) or not isinstance(action, numbers.Integral | np.integer):
                raise TypeError(f"action={action!r} must be an integer index")
            if not 0 <= int(action) < self.n_actions_:
                raise UnseenActionError(f"action={action} must be in [0, {self.n_actions_})")
            return np.eye(self.n_actions_)[int(action)]
        vector = np.asarray(action, dtype=np.float64)
        if vector.shape != (self.n_action_features_,) or not np.isfinite(vector).all():
            raise ValueError(
                f"action must be a finite vector of shape ({self.n_action_features_},)"
            )
        return vector

    def _scaled_action(self, action: Any) -> NDArray[np.float64]:
        return (self._action_vector(action) - self._action_center) / self.bandwidth_action_

    def _scaled_observation(self, observation: ArrayLike) -> NDArray[np.float64]:
        vector = np.asarray(observation, dtype=np.float64)
        if vector.shape != (self.n_features_,) or not np.isfinite(vector).all():
            raise ValueError(f"observation must be a finite vector of shape ({self.n_features_},)")
        return (vector - self._observation_center) / self.bandwidth_observation_

    def _propagate(self, state: NDArray[np.float64], action: Any) -> NDArray[np.float64]:
        """Eqs. 18-19: the state extended and conditioned on ``action`` (masses m^a)."""
        extended = positive_weights(self._transition @ state, self.initial_state_)  # eq. 18
        kernel = self._action_pivots.kernel(self._scaled_action(action))
        gamma = self._action_operator @ kernel
        return positive_weights(extended * gamma, extended)  # eq. 19

    def _predict_from_prior(  # type: ignore[override]  # the one option is mode
        self, prior: NDArray[np.float64], mode: str = "expected"
    ) -> NDArray[np.float64]:
        """Eq. 21 from the masses m^a of ``prior``, in ``mode`` "expected" or "map"."""
        if mode == "expected":  # eq. 21: weighted average of training observations
            return (self._expected_operator @ prior.astype(self._dtype)).astype(np.float64)
        if mode != "map":
            raise ValueError(f"mode={mode!r} must be one of {MODES}")
        # MAP over the training observations: argmax_j <mu_O|h,a, phi(o_j)>, reading
        # only the rows of clusters with weight (the support is typically < half)
        support = np.flatnonzero(prior)
        if 2 * len(support) > len(prior):
            scores = prior.astype(np.float32) @ self._map_scores
        else:
            scores = prior[support].astype(np.float32) @ self._map_scores[support]
        best = self._map_rows[int(np.argmax(scores))]
        return np.asarray(self._map_observations[best], dtype=np.float64)

    def _condition(self, prior: NDArray[np.float64], observation: ArrayLike) -> NDArray[np.float64]:
        """Eq. 20 on the support of ``prior`` in the symmetric form (module docstring)."""
        kernel = self._observation_pivots.kernel(self._scaled_observation(observation))
        kbar = self._observation_operator @ kernel
        nonzero = np.flatnonzero(prior)
        support: NDArray[np.intp] | slice = nonzero
        if 2 * len(nonzero) > len(prior):  # copying the sub-Gram would cost more
            support = slice(None)
            gram = self._observation_gram
        else:
            gram = self._observation_gram[np.ix_(nonzero, nonzero)]
        root = np.sqrt(prior[support])
        mu = self._observation_mu
        # (D Gbar D + mu_O I) y = D kbar, m^ao = D y
        solution = _conjugate_gradient(
            lambda v: root * (gram @ (root * v)) + mu * v, root * kbar[support]
        )
        posterior = np.zeros_like(prior)
        posterior[support] = root * solution
        return positive_weights(posterior, prior)

    def _marginalise(self, prior: NDArray[np.float64]) -> NDArray[np.float64]:
        """With no observation the action-conditioned masses are the next state (§VI-B)."""
        return prior

    # ------------------------------------------------------------ batches
    def predict_sequence_many(
        self,
        states: ArrayLike | None,
        actions: Sequence[Sequence[Any] | NDArray[Any]],
        predictors: Mapping[Any, Mapping[str, Any]],
    ) -> dict[Any, list[NDArray[Any]]]:
        """:meth:`predict_sequence` from each state, all advancing one step at a time.

        Each step is eqs. 18-19 for all sequences still running and one prediction per
        predictor from that one prior (:meth:`_predict_many`); the next state is the prior
        (:meth:`_marginalise`). Differences from the per-sequence loop are bounded as in
        :meth:`_filter_batch`.

        Returns
        -------
        dict of name to list of ndarray of shape (n_actions_i, n_features)
        """
        lengths = np.array([len(sequence) for sequence in actions])
        current = self._start_states(states, len(actions))
        padded = stack_padded(actions)
        shape = (len(actions), lengths.max(initial=0), self.n_features_)
        predictions = {name: np.empty(shape) for name in predictors}
        with _batch_blas_threads(len(actions)):
            for t in range(shape[1]):
                active = np.flatnonzero(lengths > t)
                priors, _ = self._propagate_many(current[active], padded[active, t], False)
                for name, options in predictors.items():
                    predictions[name][active, t] = self._predict_many(priors, **options)
                current[active] = priors  # _marginalise
        return {
            name: [values[i, :n] for i, n in enumerate(lengths)]
            for name, values in predictions.items()
        }

    def _filter_batch(
        self,
        trajectories: list[Trajectory],
        starts: NDArray[np.float64],
        predictors: Mapping[Any, Mapping[str, Any]],
        restart: bool,
        keep_states: bool,
    ) -> tuple[dict[Any, NDArray[Any]], NDArray[np.float64], Any, NDArray[np.bool_]]:
        """All sequences one step at a time (:class:`~psrcore.base.BatchedSequenceModel`).

        A step of the n sequences still running is a few matrix products: eqs. 18-19 one
        (n, rank_) x (rank_, rank_) product and one kernel block of the actions against the
        pivots; one prior per step serves every predictor (eq. 21, :meth:`_predict_many`:
        "expected" one product with the cluster-mean observations, "map" one product of
        all n priors against the training frames); eq. 20 one kernel block of the
        observations and one conjugate-gradient iteration for all n systems at a time
        (each on its own support, stopping as the per-step solve does).

        From 16 sequences on, the products use the caller's BLAS threads (the per-step
        path pins one).

        Only the summation order differs from per-sequence :meth:`filter_predictors`; the
        tests bound the difference. States: within 1e-9 (absolute; a state sums to 1) for
        float64 observations; float32 observations (depth images) meet the pivots in
        float32 kernels on both paths, whose different round-off leaves states within
        1e-6 (2.7e-8 measured at T = 30,000, rank 1000, ``benchmarks/bench_hsepsr.py``).
        Expected predictions: within 1e-6 of their scale (float64), 1e-5 relative
        (float32). MAP: the same training frame, or one whose score is within 1e-5
        (relative) of the per-step frame's, the round-off of the per-step float32 scores
        (0.05% of the frames at T = 30,000).
        """
        lengths = np.array([len(t) for t in trajectories])
        actions = stack_padded([t.actions for t in trajectories])
        observations = stack_padded([t.observations for t in trajectories])
        n_steps = lengths.max(initial=0)
        shape = (len(trajectories), n_steps)
        predictions = {name: np.full((*shape, self.n_features_), np.nan) for name in predictors}
        states = np.empty((*shape, self.rank_)) if keep_states else None
        restarts = np.zeros(shape, dtype=bool)
        current = starts.copy()
        with _batch_blas_threads(len(trajectories)):
            for t in range(n_steps):
                active = np.flatnonzero(lengths > t)
                priors, unseen = self._propagate_many(current[active], actions[active, t], restart)
                seen, priors = active[~unseen], priors[~unseen]
                for name, options in predictors.items():
                    predictions[name][seen, t] = self._predict_many(priors, **options)
                current[seen] = self._condition_many(priors, observations[seen, t])
                current[active[unseen]] = self.initial_state_
                restarts[active[unseen], t] = True
                if states is not None:  # keep_states
                    states[active, t] = current[active]
        return predictions, current, states, restarts

    def _action_vectors(
        self, actions: ArrayLike, restart: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """A batch of actions as vectors (one-hot if discrete) and the unseen-action mask."""
        if not self.discrete_actions_:
            vectors = np.asarray(actions, dtype=np.float64)
            if vectors.shape[1:] != (self.n_action_features_,) or not np.isfinite(vectors).all():
                raise ValueError(
                    f"actions must be finite vectors of shape ({self.n_action_features_},)"
                )
            return vectors, np.zeros(len(vectors), dtype=bool)
        indices = np.asarray(actions)
        if indices.dtype.kind not in "iu":
            raise TypeError(f"actions of dtype {indices.dtype} must be integer indices")
        unseen = (indices < 0) | (indices >= self.n_actions_)
        if unseen.any() and not restart:
            bad = indices[unseen][0]
            raise UnseenActionError(f"action={bad} must be in [0, {self.n_actions_})")
        return np.eye(self.n_actions_)[np.where(unseen, 0, indices)], unseen

    def _propagate_many(
        self, states: NDArray[np.float64], actions: ArrayLike, restart: bool
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Eqs. 18-19 for a batch of states and actions; also the unseen-action mask."""
        extended = positive_weights(states @ self._transition.T, self.initial_state_)  # eq. 18
        vectors, unseen = self._action_vectors(actions, restart)
        scaled = (vectors - self._action_center) / self.bandwidth_action_
        gamma = self._action_pivots.kernel(scaled.T).T @ self._action_operator.T
        return positive_weights(extended * gamma, extended), unseen  # eq. 19

    def _predict_many(
        self, priors: NDArray[np.float64], mode: str = "expected"
    ) -> NDArray[np.float64]:
        """Eq. 21 for a batch of priors (rows), in ``mode`` "expected" or "map"."""
        if mode == "expected":
            return (priors.astype(self._dtype) @ self._expected_operator.T).astype(np.float64)
        if mode != "map":
            raise ValueError(f"mode={mode!r} must be one of {MODES}")
        best = self._map_frames(priors)
        return np.asarray(self._map_observations[self._map_rows[best]], dtype=np.float64)

    def _map_frames(self, priors: NDArray[np.float64]) -> NDArray[np.intp]:
        """Eq. 21 "map" for a batch: the training frame j maximising <mu_O, phi(o_j)>.

        :func:`psrcore._hsepsr_batched.map_argmax` on ``u = Lbar_O^T m^a`` (the per-step
        scores ``m^a Lbar_O L_O^T`` regrouped as ``u . l_j``), from one product of all
        priors against the first ``_MAP_HEAD`` columns of every frame; a prior with more
        than T / ``_MAP_DENSE_FRACTION`` candidate frames takes the full product.
        """
        return map_argmax(
            priors @ self._observation_means,
            self._map_head,
            self._map_tail_norms,
            self._map_factor,
            max_candidates=len(self._map_factor) // _MAP_DENSE_FRACTION,
        )

    def _condition_many(
        self, priors: NDArray[np.float64], observations: ArrayLike
    ) -> NDArray[np.float64]:
        """Eq. 20 for a batch of priors, as :meth:`_condition` on each support.

        With ``D = diag(m^a)^(1/2)`` zero off the support, the full system ``(D Gbar D +
        mu_O I) y = D kbar`` is the support's system and ``y = 0`` off it, so all rows are
        solved together on the full index set (:func:`conjugate_gradient_many`), each
        with the iteration cap of the per-step solve.
        """
        block = np.asarray(observations, dtype=np.float64)
        if block.shape[1:] != (self.n_features_,) or not np.isfinite(block).all():
            raise ValueError(f"observations must be finite vectors of shape ({self.n_features_},)")
        scaled = (block - self._observation_center) / self.bandwidth_observation_
        kbar = self._observation_pivots.kernel(scaled.T).T @ self._observation_operator.T
        root = np.sqrt(priors)
        support = np.count_nonzero(priors, axis=1)
        max_iters = np.minimum(np.where(2 * support > self.rank_, self.rank_, support), 1000)
        gram, mu = self._observation_gram, self._observation_mu

        def matmat(
            vectors: NDArray[np.float64], rows: NDArray[np.intp]
        ) -> NDArray[np.float64]:  # rows of (D Gbar D + mu_O I) v; Gbar is symmetric
            return root[rows] * ((root[rows] * vectors) @ gram) + mu * vectors

        solution = conjugate_gradient_many(matmat, root * kbar, max_iters)
        return positive_weights(root * solution, priors)

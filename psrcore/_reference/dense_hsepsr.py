"""Plain dense HSE-PSR (paper 001, eqs. 13-21): the reference for tests and benchmarks.

Full T x T Gram matrices and the equations exactly as printed, one weight per
training sample, with ``numpy.linalg.solve`` at every step: O(T^2) memory and
O(T^3) per step. It shares with :class:`psrcore.hsepsr.HSEPSR` only the data
preparation (samples, bandwidths, scaling) and the documented handling of
negative and vanishing weights, so that the two agree exactly when the
low-rank model runs at full rank.
"""

import numpy as np
from sklearn.base import BaseEstimator

from psrcore.features.rbf import gaussian_kernel
from psrcore.hsepsr import HSEPSR, MODES, positive_weights


def _windows(scaled_actions, scaled_observations, starts, length):
    """Each row: the concatenated (action, observation) vectors of ``length`` steps."""
    steps = np.hstack([scaled_actions, scaled_observations.astype(np.float64)])
    return np.hstack([steps[starts + s] for s in range(length)])


class DenseHSEPSR(BaseEstimator):
    """Dense exact HSE-PSR with the parameters of :class:`psrcore.hsepsr.HSEPSR`."""

    def __init__(
        self, ridge=1e-3, observation_ridge=None, bandwidth="median", test_length=1, random_state=0
    ):
        self.ridge = ridge
        self.observation_ridge = observation_ridge
        self.bandwidth = bandwidth
        self.test_length = test_length
        self.random_state = random_state

    def fit(self, trajectories, y=None):
        """Gram matrices G_AA, G_OO, G_TT, G_TT' (eqs. 13-16) and the state of eq. 17."""
        # the same bandwidths and scaling as the low-rank model
        scaling = HSEPSR(
            ridge=self.ridge,
            observation_ridge=self.observation_ridge,
            bandwidth=self.bandwidth,
            test_length=self.test_length,
            random_state=self.random_state,
        )
        bandwidths = scaling._validate_params()
        actions, observations, samples = scaling._fit_steps(trajectories)
        scaled_actions, scaled_observations = scaling._fit_scaling(
            actions, observations, samples, bandwidths
        )
        self.scaling_ = scaling
        k = self.test_length
        tests = _windows(scaled_actions, scaled_observations, samples, k)
        shifted = _windows(scaled_actions, scaled_observations, samples + 1, k)
        self.actions_ = scaled_actions[samples]
        self.observation_vectors_ = scaled_observations[samples].astype(np.float64)
        self.observations_ = np.asarray(observations[samples], dtype=np.float64)
        n = len(samples)
        self.mu_ = self.ridge * n
        self.observation_mu_ = scaling.observation_lambda() * n
        self.G_TT_ = gaussian_kernel(tests, tests, 1.0)
        self.G_TTp_ = gaussian_kernel(tests, shifted, 1.0)
        self.G_AA_ = gaussian_kernel(self.actions_, self.actions_, 1.0)
        self.G_OO_ = gaussian_kernel(self.observation_vectors_, self.observation_vectors_, 1.0)
        self.alpha_star_ = np.full(n, 1.0 / n)  # eq. 17
        return self

    def initial_state(self):
        return self.alpha_star_.copy()

    def _predictive_weights(self, alpha, action):
        eye = np.eye(len(alpha))
        # eq. 18: (G_TT + lambda T I)^-1 G_TT' alpha
        extended = np.linalg.solve(self.G_TT_ + self.mu_ * eye, self.G_TTp_ @ alpha)
        extended = positive_weights(extended, self.alpha_star_)
        # eq. 19: Lambda_t (G_AA + lambda T I)^-1 Upsilon_A^* phi(a)
        a = self.scaling_._scaled_action(action)
        k_a = gaussian_kernel(self.actions_, a[None, :], 1.0)[:, 0]
        gamma = np.linalg.solve(self.G_AA_ + self.mu_ * eye, k_a)
        return positive_weights(extended * gamma, extended)

    def _predict_from(self, weights, mode):
        if mode == "expected":
            return weights @ self.observations_  # eq. 21
        return self.observations_[int(np.argmax(self.G_OO_ @ weights))]

    def predict(self, alpha, action, mode="expected"):
        if mode not in MODES:
            raise ValueError(f"mode={mode!r} must be one of {MODES}")
        return self._predict_from(self._predictive_weights(alpha, action), mode)

    def _kernel_bayes_rule(self, weights, observation):
        # eq. 20: (Lambda^a G_OO + lambda T I)^-1 Lambda^a Upsilon_O^* phi(o)
        o = self.scaling_._scaled_observation(observation)
        k_o = gaussian_kernel(self.observation_vectors_, o[None, :], 1.0)[:, 0]
        Lambda = np.diag(weights)
        posterior = np.linalg.solve(
            Lambda @ self.G_OO_ + self.observation_mu_ * np.eye(len(weights)), Lambda @ k_o
        )
        return positive_weights(posterior, weights)

    def update(self, alpha, action, observation):
        return self._kernel_bayes_rule(self._predictive_weights(alpha, action), observation)

    def predict_sequence(self, alpha, actions, mode="expected"):
        predictions = []
        for action in actions:
            alpha = self._predictive_weights(alpha, action)
            predictions.append(self._predict_from(alpha, mode))
        return np.array(predictions)

    def filter_predict(self, trajectory, mode="expected", state=None):
        alpha = self.initial_state() if state is None else state
        predictions = []
        for action, observation in zip(trajectory.actions, trajectory.observations, strict=True):
            weights = self._predictive_weights(alpha, action)
            predictions.append(self._predict_from(weights, mode))
            alpha = self._kernel_bayes_rule(weights, observation)
        return np.array(predictions), alpha

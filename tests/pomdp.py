"""A small random POMDP with an exact Bayes filter, the ground truth for learned PSRs."""

import numpy as np

from psrcore.data import Trajectory


class RandomPOMDP:
    """Discrete POMDP: actions drive the (sticky) dynamics, observations are noisy states.

    ``T[a, s, s']`` = P(s' | s, a) and ``O[a, s', o]`` = P(o | s', a); the
    observation law is the same for every action, so windows of observations
    alone (RBF features) carry the state as well as strings with actions do.
    """

    def __init__(self, n_states=3, n_actions=2, n_observations=3, seed=0):
        rng = np.random.default_rng(seed)
        stay = np.eye(n_states)
        self.T = 0.7 * stay + 0.3 * rng.dirichlet(np.ones(n_states), size=(n_actions, n_states))
        # every observation keeps probability >= 0.4 / (2 n_observations) in every state
        noise = 0.5 / n_observations + 0.5 * rng.dirichlet(np.ones(n_observations), size=n_states)
        emission = 0.6 * np.eye(n_states, n_observations) + 0.4 * noise
        self.O = np.repeat(emission[None], n_actions, axis=0)
        self.n_actions = n_actions
        # stationary state distribution under the blind uniform policy
        mean_T = self.T.mean(axis=0)
        values, vectors = np.linalg.eig(mean_T.T)
        stationary = np.real(vectors[:, np.argmin(np.abs(values - 1))])
        self.initial = stationary / stationary.sum()

    def sample(self, n_steps, rng):
        """A trajectory under the blind uniform policy; labels are the hidden states."""
        state = rng.choice(len(self.initial), p=self.initial)
        actions = rng.integers(self.n_actions, size=n_steps)
        observations, states = np.empty(n_steps, dtype=int), np.empty(n_steps, dtype=int)
        for t, action in enumerate(actions):
            state = rng.choice(self.T.shape[1], p=self.T[action, state])
            observations[t] = rng.choice(self.O.shape[2], p=self.O[action, state])
            states[t] = state
        return Trajectory(actions, observations, labels=states)

    def predictions(self, trajectory, next_actions):
        """Exact P(o | a_{t+1}, h_t) after each prefix h_t (rows), for the given next actions."""
        belief = self.initial.copy()
        rows = []
        for action, observation, next_action in zip(
            trajectory.actions, trajectory.observations, next_actions, strict=True
        ):
            belief = (belief @ self.T[action]) * self.O[action][:, observation]
            belief /= belief.sum()
            rows.append((belief @ self.T[next_action]) @ self.O[next_action])
        return np.array(rows)

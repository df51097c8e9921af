"""Belief-space planning with mutual information (paper 003, Sen & Grupen, §III).

The belief is a joint distribution over objects and aspects. After each action
the planner fuses the observed control-program status with Bayes' rule (eq. 7),
and it chooses actions that maximise the mutual information between the object
and the next status (eqs. 5, 6, 8, 9) -- or, looking further ahead than the
paper, that minimise the expected object entropy after several steps (the
multi-step planning the paper names as future work, §V).

Departure from the paper: eq. 9 conditions on the maximum-likelihood aspect
``x_ML``; here the aspect is marginalised exactly under the joint belief, which
costs no more with the vectorised likelihoods of the domain.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from psrcore.utils.random import make_rng

POLICIES = ("greedy_mi", "lookahead_mi", "random")
_LN2 = np.log(2.0)


def _check_distribution(p, name, axis=None):
    p = np.asarray(p, dtype=float)
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite")
    if np.any(p < 0):
        raise ValueError(f"{name} must be non-negative, got min {p.min():.3g}")
    total = p.sum(axis=axis)
    if not np.allclose(total, 1.0, atol=1e-8):
        bad = np.atleast_1d(total)[~np.isclose(np.atleast_1d(total), 1.0, atol=1e-8)]
        raise ValueError(f"{name} must sum to 1 (got {bad[0]:.6g})")
    return p


def _entropy_bits(p, axis=None):
    """H(p) = -sum p log2 p without validation (the planner's hot path), 0 log 0 = 0."""
    log_p = np.zeros_like(p)
    np.log(p, out=log_p, where=p > 0)
    return -(p * log_p).sum(axis=axis) / _LN2


def bayes_update(prior, likelihood):
    """Posterior over states after one observation, eq. 7.

    ``Pr(s | z, a) = Pr(z | s, a) Pr(s) / Pr(z | a)`` with ``Pr(z | a)`` from eq. 3.

    Parameters
    ----------
    prior : array_like of shape (n_states,)
        Belief before the observation; sums to 1.
    likelihood : array_like of shape (n_states,)
        ``Pr(z | s, a)`` of the observation actually made.

    Returns
    -------
    ndarray of shape (n_states,)
    """
    prior = _check_distribution(prior, "prior")
    likelihood = np.asarray(likelihood, dtype=float)
    if likelihood.shape != prior.shape:
        raise ValueError(
            f"likelihood shape {likelihood.shape} must match prior shape {prior.shape}"
        )
    if not np.all(np.isfinite(likelihood)) or np.any(likelihood < 0):
        raise ValueError("likelihood must be finite and non-negative")
    unnormalised = prior * likelihood
    evidence = unnormalised.sum()  # eq. 3
    if evidence <= 0:
        raise ValueError("the observation has zero probability under the prior (eq. 3)")
    return unnormalised / evidence


def entropy(p):
    """Shannon entropy in bits, eq. 4: ``H(s) = -sum_s Pr(s) log2 Pr(s)``.

    The paper's Fig. 5 and 6 print entropies in log10 units; divide by
    ``log2(10)`` to compare.
    """
    p = _check_distribution(p, "p")
    if p.ndim != 1:
        raise ValueError(f"p must be 1-D, got shape {p.shape}")
    return float(_entropy_bits(p))


def _mutual_information_joint(joint):
    """I(s; z) = H(s) + H(z) - H(s, z) in bits from a joint table P(s, z)."""
    return (
        _entropy_bits(joint.sum(axis=-1), axis=-1)
        + _entropy_bits(joint.sum(axis=-2), axis=-1)
        - _entropy_bits(joint, axis=(-2, -1))
    )


def mutual_information(prior, likelihood):
    """Mutual information I(s; z | a) in bits for one action, eqs. 5, 9 and 10.

    ``I = sum_s sum_z Pr(s) Pr(z | s, a) log2(Pr(z | s, a) / Pr(z | a))``.

    Parameters
    ----------
    prior : array_like of shape (n_states,)
        ``Pr(s)``.
    likelihood : array_like of shape (n_states, n_outcomes)
        ``likelihood[s, z] = Pr(z | s, a)``; each row sums to 1.

    Returns
    -------
    float
    """
    prior = _check_distribution(prior, "prior")
    if prior.ndim != 1:
        raise ValueError(f"prior must be 1-D, got shape {prior.shape}")
    likelihood = np.asarray(likelihood, dtype=float)
    if likelihood.ndim != 2 or likelihood.shape[0] != prior.shape[0]:
        raise ValueError(
            f"likelihood shape {likelihood.shape} must be (n_states={prior.shape[0]}, n_outcomes)"
        )
    _check_distribution(likelihood, "each row of likelihood", axis=1)
    return float(max(_mutual_information_joint(prior[:, None] * likelihood), 0.0))


@dataclass
class PlannerRun:
    """What one recognition episode did: actions, statuses and beliefs after each."""

    actions: list = field(default_factory=list)
    outcomes: list = field(default_factory=list)
    object_posteriors: list = field(default_factory=list)  # initial belief first
    entropies: list = field(default_factory=list)  # bits, initial first
    planning_times: list = field(default_factory=list)  # seconds per action selection
    recognised_object: int = -1  # -1: the step cap came first

    @property
    def n_actions(self):
        return len(self.actions)


class MIPlanner:
    """Mutual-information planner over the joint belief on objects x aspects.

    Parameters
    ----------
    world : ARCubeWorld
        Domain giving ``next_aspect``, ``joint_outcome_probabilities``,
        ``state_likelihood`` and ``step``.
    policy : {"greedy_mi", "lookahead_mi", "random"}, default="greedy_mi"
        ``greedy_mi``: the paper's eq. 6/8, argmax of I(o; z | a).
        ``lookahead_mi``: argmin of the expected object entropy after
        ``lookahead_depth`` actions, each later action chosen after seeing the
        status before it (expectimax); its last step is the greedy MI.
        ``random``: a uniformly drawn action, as a baseline.
    entropy_threshold : float, default=0.05
        Stop once the object entropy (bits) falls below this.
    max_actions : int, default=30
        Step cap.
    lookahead_depth : int, default=2
        Horizon of ``lookahead_mi`` (>= 2).
    outcome_tolerance : float, default=1e-3
        ``lookahead_mi`` skips outcomes less likely than this when it expands
        the tree (the kept ones are renormalised).
    prune_tolerance : float, default=1e-4
        ``lookahead_mi`` drops cubes whose probability is below this times the
        most likely cube's from the beliefs inside the tree (never from the
        belief the planner keeps).
    """

    def __init__(
        self,
        world,
        policy="greedy_mi",
        entropy_threshold=0.05,
        max_actions=30,
        lookahead_depth=2,
        outcome_tolerance=1e-3,
        prune_tolerance=1e-4,
    ):
        if policy not in POLICIES:
            raise ValueError(f"policy={policy!r} must be one of {POLICIES}")
        if not entropy_threshold > 0:
            raise ValueError(f"entropy_threshold={entropy_threshold} must be > 0")
        if int(max_actions) < 1:
            raise ValueError(f"max_actions={max_actions} must be >= 1")
        if int(lookahead_depth) < 2:
            raise ValueError(f"lookahead_depth={lookahead_depth} must be >= 2")
        self.world = world
        self.policy = policy
        self.entropy_threshold = float(entropy_threshold)
        self.max_actions = int(max_actions)
        self.lookahead_depth = int(lookahead_depth)
        self.outcome_tolerance = float(outcome_tolerance)
        self.prune_tolerance = float(prune_tolerance)

    # --------------------------------------------------------------- beliefs
    def initial_belief(self):
        """Uniform joint belief over objects and aspects, ``Pr(s^0)`` of §III."""
        shape = (self.world.n_objects, self.world.n_aspects)
        return np.full(shape, 1.0 / np.prod(shape))

    def predict(self, belief, action):
        """Belief after the action's deterministic aspect transition."""
        predicted = np.empty_like(belief)
        predicted[:, self.world.next_aspect[action]] = belief
        return predicted

    def update(self, belief, action, outcome):
        """Transition, then Bayes' rule (eq. 7) with the observed status."""
        predicted = self.predict(belief, action)
        likelihood = self.world.state_likelihood(action, outcome)
        posterior = bayes_update(predicted.ravel(), likelihood.ravel())
        return posterior.reshape(belief.shape)

    # -------------------------------------------------------- action values
    def information_gains(self, belief, objects=None):
        """I(o; z | a) in bits for every action (eqs. 8-9), shape (n_actions,)."""
        gains = np.empty(self.world.n_actions)
        for action in range(self.world.n_actions):
            joint = self.world.joint_outcome_probabilities(
                action, self.predict(belief, action), objects
            )
            gains[action] = _mutual_information_joint(joint)
        return gains

    def _expected_entropies(self, belief, depth, objects):
        """E[H(o)] after ``depth`` actions for each first action (expectimax)."""
        if depth == 1:
            return _entropy_bits(belief.sum(axis=1)) - self.information_gains(belief, objects)
        values = np.empty(self.world.n_actions)
        for action in range(self.world.n_actions):
            predicted = self.predict(belief, action)
            joint = self.world.joint_outcome_probabilities(action, predicted, objects)
            outcome_probabilities = joint.sum(axis=0)
            likely = np.flatnonzero(outcome_probabilities >= self.outcome_tolerance)
            kept = outcome_probabilities[likely]
            value = 0.0
            for outcome, probability in zip(likely, kept):
                posterior = predicted * self.world.state_likelihood(action, outcome, objects)
                posterior /= posterior.sum()
                sub_belief, sub_objects = self._prune(posterior, objects)
                best = self._expected_entropies(sub_belief, depth - 1, sub_objects).min()
                value += probability * best
            values[action] = value / kept.sum()
        return values

    def _prune(self, belief, objects):
        """Drop cubes below ``prune_tolerance`` x the most likely one; renormalise."""
        marginal = belief.sum(axis=1)
        keep = np.flatnonzero(marginal >= self.prune_tolerance * marginal.max())
        indices = np.arange(belief.shape[0]) if objects is None else objects
        sub_belief = belief[keep]
        return sub_belief / sub_belief.sum(), indices[keep]

    def select_action(self, belief, rng):
        """The action the policy takes from ``belief``."""
        if self.policy == "random":
            return int(rng.integers(self.world.n_actions))
        if self.policy == "greedy_mi":
            return int(np.argmax(self.information_gains(belief)))
        values = self._expected_entropies(belief, self.lookahead_depth, None)
        # ties (e.g. every plan ends certain) go to the most informative next action
        tied = np.flatnonzero(values <= values.min() + 1e-12)
        return int(tied[np.argmax(self.information_gains(belief)[tied])])

    # ------------------------------------------------------------ episodes
    def run(self, true_object, true_aspect, rng):
        """Recognise ``true_object`` presented in ``true_aspect``; returns a PlannerRun.

        ``rng`` draws the detection noise (and the random policy's actions).
        """
        belief = self.initial_belief()
        record = PlannerRun()
        aspect = int(true_aspect)

        def observe(b):
            marginal = b.sum(axis=1)
            record.object_posteriors.append(marginal)
            record.entropies.append(float(_entropy_bits(marginal)))

        observe(belief)
        while record.entropies[-1] >= self.entropy_threshold:
            if record.n_actions == self.max_actions:
                return record
            start = time.perf_counter()
            action = self.select_action(belief, rng)
            record.planning_times.append(time.perf_counter() - start)
            aspect, outcome = self.world.step(true_object, aspect, action, rng)
            belief = self.update(belief, action, outcome)
            record.actions.append(action)
            record.outcomes.append(outcome)
            observe(belief)
        record.recognised_object = int(np.argmax(record.object_posteriors[-1]))
        return record


def run_trials(world, planner, n_trials, seed):
    """Present random cubes in random aspects ``n_trials`` times.

    Trial ``k`` draws its cube, aspect and noise from ``make_rng(seed, k)``, so
    every policy faces the same presentations for the same seed.

    Returns
    -------
    list of (true_object, PlannerRun)
    """
    results = []
    for trial in range(n_trials):
        rng = make_rng(seed, trial)
        true_object = int(rng.integers(world.n_objects))
        true_aspect = int(rng.integers(world.n_aspects))
        results.append((true_object, planner.run(true_object, true_aspect, rng)))
    return results

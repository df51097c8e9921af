"""Belief-space planning with mutual information (paper 003, Sen & Grupen, §III).

The belief is a joint distribution over objects and aspects. After each action
the planner fuses the observed control-program status with Bayes' rule (eq. 7),
and it chooses actions that maximise the mutual information between the object
and the next status (eqs. 5, 6, 8, 9) -- or, looking further ahead than the
paper, that minimise the expected number of actions until the stopping rule
(object entropy, eq. 4, below a threshold) is met, by expectimax over a short
horizon (the multi-step planning the paper names as future work, §V).

Departure from the paper: eq. 9 conditions on the maximum-likelihood aspect
``x_ML``; here the aspect is marginalised exactly under the joint belief, which
costs no more with the vectorised likelihoods of the domain.
"""

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from psrcore.planning import information
from psrcore.utils.random import make_rng

if TYPE_CHECKING:
    from psrcore.domains.arcube import ARCubeWorld

POLICIES = ("greedy_mi", "lookahead_mi", "random")
_LN2 = np.log(2.0)
_TINY = np.finfo(float).tiny
_PLAN_CACHE_SIZE = 16  # beliefs whose lookahead_mi action is memoised
_POSTERIOR_BLOCK_ROWS = 8192  # lookahead posteriors' rows per batch
_TIE_TOLERANCE = 1e-9  # bits or actions: closer values are ties (far above rounding, 1e-12)


def _first_best(values: NDArray[np.float64]) -> int:
    """Index of the first value within ``_TIE_TOLERANCE`` of the maximum.

    Equivalent actions (e.g. the four views from a belief uniform over aspects)
    have equal values up to rounding, and rounding depends on summation order;
    the tolerance makes the choice the first of them whatever the order.
    """
    return int(np.flatnonzero(values >= values.max() - _TIE_TOLERANCE)[0])


def _blocks(counts: NDArray[np.integer[Any]], size: int) -> list[slice]:
    """Consecutive slices of items with ``counts`` rows, each about ``size`` rows (>= 1 item)."""
    cuts = np.searchsorted(np.cumsum(counts), np.arange(size, np.sum(counts), size))
    bounds = np.unique(np.concatenate([[0], cuts, [len(counts)]]))
    return [slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)]


def _check_distribution(p: ArrayLike, name: str, axis: int | None = None) -> NDArray[np.float64]:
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


def _entropy_bits(p: NDArray[np.float64], axis: int | tuple[int, ...] | None = None) -> Any:
    """H(p) = -sum p log2 p without validation (the planner's hot path).

    Zeros are lifted to the smallest normal float inside the log, so 0 log 0 = 0.
    """
    p_log_p = np.maximum(p, _TINY)
    np.log(p_log_p, out=p_log_p)
    p_log_p *= p
    return -p_log_p.sum(axis=axis) / _LN2


def bayes_update(prior: ArrayLike, likelihood: ArrayLike) -> NDArray[np.float64]:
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


def entropy(p: ArrayLike) -> float:
    """Shannon entropy in bits, eq. 4: ``H(s) = -sum_s Pr(s) log2 Pr(s)``.

    The paper's Fig. 5 and 6 print entropies in log10 units; divide by
    ``log2(10)`` to compare.
    """
    p = _check_distribution(p, "p")
    if p.ndim != 1:
        raise ValueError(f"p must be 1-D, got shape {p.shape}")
    return float(_entropy_bits(p))


def _mutual_information_joint(joint: NDArray[np.float64]) -> Any:
    """I(s; z) = H(s) + H(z) - H(s, z) in bits from a joint table P(s, z)."""
    return (
        _entropy_bits(joint.sum(axis=-1), axis=-1)
        + _entropy_bits(joint.sum(axis=-2), axis=-1)
        - _entropy_bits(joint, axis=(-2, -1))
    )


def mutual_information(prior: ArrayLike, likelihood: ArrayLike) -> float:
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

    actions: list[int] = field(default_factory=list)
    outcomes: list[int] = field(default_factory=list)
    object_posteriors: list[NDArray[np.float64]] = field(
        default_factory=list
    )  # initial belief first
    entropies: list[float] = field(default_factory=list)  # bits, initial first
    planning_times: list[float] = field(default_factory=list)  # seconds per action selection
    recognised_object: int = -1  # -1: the step cap came first

    @property
    def n_actions(self) -> int:
        return len(self.actions)


class MIPlanner:
    """Mutual-information planner over the joint belief on objects x aspects.

    Parameters
    ----------
    world : ARCubeWorld
        Domain giving ``next_aspect``, ``outcome_statistics``, ``row_likelihoods``,
        ``state_likelihood``, ``is_view_action`` and ``step``.
    policy : {"greedy_mi", "lookahead_mi", "random"}, default="greedy_mi"
        ``greedy_mi``: the paper's eq. 6/8, argmax of I(o; z | a).
        ``lookahead_mi``: argmin of the expected number of actions until the
        object entropy (eq. 4) falls below ``entropy_threshold``, by
        expectimax over ``lookahead_depth`` actions with Bayes updates (eq. 7)
        and each later action chosen after seeing the status before it. The
        last level reads, for every action and status at once, the posterior
        entropy from the same joint table ``P(o, z | a)`` as eq. 9; a branch
        still unfinished there costs ``1 + H / information_rate``. Ties go to
        the larger I(o; z | a) (eqs. 8-9). Values within 1e-9 (bits or
        actions) of the best tie, and a tie goes to the lower action index,
        whatever the summation order.
        ``random``: a uniformly drawn action, as a baseline.
    entropy_threshold : float, default=0.05
        Stop once the object entropy (bits) falls below this.
    max_actions : int, default=30
        Step cap.
    lookahead_depth : int, default=2
        Horizon of ``lookahead_mi`` in actions (>= 1; 1 is the one-step,
        stopping-aware rule). Each extra level multiplies the planning time by
        roughly (number of likely statuses) x (number of actions).
    outcome_tolerance : float, default=1e-3
        ``lookahead_mi`` skips outcomes less likely than this when it expands
        the tree (the kept ones are renormalised).
    prune_tolerance : float, default=1e-4
        ``lookahead_mi`` drops cubes whose probability is below this times the
        most likely cube's from the beliefs inside the tree (never from the
        belief the planner keeps).
    information_rate : float, default=2.5
        Bits of object entropy that ``lookahead_mi`` assumes each action
        beyond its horizon removes (the leaf heuristic); about what a view
        action gains on the ARcube worlds of the paper.

    Notes
    -----
    ``lookahead_mi`` memoises the action it chose for the last few beliefs
    (keyed by their bytes), so the uniform initial belief, identical in every
    episode, is planned once per planner.
    """

    def __init__(
        self,
        world: "ARCubeWorld",
        policy: str = "greedy_mi",
        entropy_threshold: float = 0.05,
        max_actions: int = 30,
        lookahead_depth: int = 2,
        outcome_tolerance: float = 1e-3,
        prune_tolerance: float = 1e-4,
        information_rate: float = 2.5,
    ) -> None:
        if policy not in POLICIES:
            raise ValueError(f"policy={policy!r} must be one of {POLICIES}")
        if not entropy_threshold > 0:
            raise ValueError(f"entropy_threshold={entropy_threshold} must be > 0")
        if int(max_actions) < 1:
            raise ValueError(f"max_actions={max_actions} must be >= 1")
        if int(lookahead_depth) < 1:
            raise ValueError(f"lookahead_depth={lookahead_depth} must be >= 1")
        if not 0 <= outcome_tolerance < 1:
            raise ValueError(f"outcome_tolerance={outcome_tolerance} must be in [0, 1)")
        if not 0 <= prune_tolerance < 1:
            raise ValueError(f"prune_tolerance={prune_tolerance} must be in [0, 1)")
        try:
            rate = float(information_rate)
        except (TypeError, ValueError):
            raise ValueError(f"information_rate={information_rate!r} must be a number") from None
        if not (np.isfinite(rate) and rate > 0):
            raise ValueError(f"information_rate={information_rate} must be a finite number > 0")
        self.world = world
        self.policy = policy
        self.entropy_threshold = float(entropy_threshold)
        self.max_actions = int(max_actions)
        self.lookahead_depth = int(lookahead_depth)
        self.outcome_tolerance = float(outcome_tolerance)
        self.prune_tolerance = float(prune_tolerance)
        self.information_rate = information_rate
        self._plan_cache: dict[bytes, int] = {}  # bytes of a belief -> lookahead_mi action
        self._keeps_aspect = np.all(world.next_aspect == np.arange(world.n_aspects), axis=1)
        self._previous_aspect = np.argsort(world.next_aspect, axis=1)  # inverse permutations

    # --------------------------------------------------------------- beliefs
    def initial_belief(self) -> NDArray[np.float64]:
        """Uniform joint belief over objects and aspects, ``Pr(s^0)`` of §III."""
        shape = (self.world.n_objects, self.world.n_aspects)
        return np.full(shape, 1.0 / np.prod(shape))

    def predict(self, belief: NDArray[np.float64], action: int) -> NDArray[np.float64]:
        """Belief after the action's deterministic aspect transition (``belief`` if none)."""
        if self._keeps_aspect[action]:
            return belief
        predicted = np.empty_like(belief)
        predicted[:, self.world.next_aspect[action]] = belief
        return predicted

    def update(self, belief: NDArray[np.float64], action: int, outcome: int) -> NDArray[np.float64]:
        """Transition, then Bayes' rule (eq. 7) with the observed status."""
        predicted = self.predict(belief, action)
        likelihood = self.world.state_likelihood(action, outcome)
        posterior = bayes_update(predicted.ravel(), likelihood.ravel())
        return posterior.reshape(belief.shape)

    # -------------------------------------------------------- action values
    def information_gains(
        self, belief: NDArray[np.float64], objects: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """I(o; z | a) in bits for every action (eqs. 8-9), shape (n_actions,).

        From the outcome statistics of every action at once
        (:func:`psrcore.planning.information.information_gains`); equal to the
        per-action joint tables of eq. 9 up to rounding (within 1e-12 bits at
        1000 cubes, ``tests/unit/test_planner.py``).
        """
        object_entropy = _entropy_bits(belief.sum(axis=1))
        gains = np.empty(self.world.n_actions)
        for actions, probabilities, plogp_sums in self.world.outcome_statistics(
            belief, objects, per_outcome=False
        ):
            gains[actions] = information.information_gains(
                object_entropy, probabilities[0], plogp_sums[0]
            )
        return gains

    def _action_costs(
        self, belief: NDArray[np.float64], objects: ArrayLike | None, depth: int
    ) -> NDArray[np.float64]:
        """Expected number of actions until the object entropy (eq. 4) < threshold.

        Expectimax over ``depth`` actions: after action ``a`` and status ``z``
        the belief is the Bayes posterior of eq. 7, and a branch ends (cost 0)
        as soon as its object entropy is below ``entropy_threshold``. At the
        last level the posterior entropy of every status is read from the
        outcome statistics of eq. 9's joint table ``P(o, z | a)``, ``H(o | z, a)
        = (ln P(z | a) - S(z | a) / P(z | a)) / ln 2``, for all actions and
        statuses at once; an unfinished leaf costs the heuristic ``1 + H(o | z,
        a) / information_rate`` (at least one more action, then
        ``information_rate`` bits per action). Each level is one batch: every
        expanded posterior of the level above is a segment of it.

        Parameters
        ----------
        belief : ndarray of shape (n_rows, n_aspects)
            Normalised joint belief over the cubes ``objects`` and aspects.
        objects : ndarray of int or None
            Cubes the rows refer to (None: all).
        depth : int
            Remaining horizon, >= 1.

        Returns
        -------
        ndarray of shape (n_actions,)
            Expected cost of each first action; equal to the recursion one
            posterior at a time (``psrcore._reference.mi_planner``) up to rounding
            (within 1e-12 actions, ``tests/unit/test_planner.py``).
        """
        rows = np.arange(belief.shape[0]) if objects is None else np.asarray(objects)
        segments = np.zeros(belief.shape[0], dtype=np.intp)
        return self._batch_costs(belief, rows, segments, 1, depth)[0]

    def _batch_costs(
        self,
        rows: NDArray[np.float64],
        objects: NDArray[np.intp],
        segments: NDArray[np.intp],
        n_segments: int,
        depth: int,
    ) -> NDArray[np.float64]:
        """:meth:`_action_costs` of ``n_segments`` beliefs stacked by rows, (n_segments, n_actions).

        ``segments`` must be non-decreasing (each belief's rows contiguous).
        """
        groups = self.world.outcome_statistics(rows, objects, segments, n_segments)
        entropies = [information.posterior_entropies(p, s) for _, p, s in groups]
        costs = np.empty((n_segments, self.world.n_actions))
        if depth == 1:
            for (actions, probabilities, _), entropy in zip(groups, entropies, strict=True):
                unfinished = entropy >= self.entropy_threshold
                heuristic = 1.0 + entropy / self.information_rate
                costs[:, actions] = 1.0 + (probabilities * unfinished * heuristic).sum(axis=-1)
            return costs
        for actions, group_costs in self._expanded_costs(
            rows, objects, segments, groups, entropies, depth
        ):
            costs[:, actions] = group_costs
        return costs

    def _expanded_costs(
        self,
        rows: NDArray[np.float64],
        objects: NDArray[np.intp],
        segments: NDArray[np.intp],
        groups: Sequence[tuple[Any, NDArray[np.float64], NDArray[np.float64]]],
        entropies: Sequence[NDArray[np.float64]],
        depth: int,
    ) -> list[tuple[Any, NDArray[np.float64]]]:
        """1 + E_z[best cost after z] of every action of every group, (actions, costs) pairs.

        The expectation runs over the likely outcomes (renormalised); the
        unfinished ones are expanded, all posteriors of every group and segment
        forming the segments of one batch at ``depth - 1``.
        """
        n_segments = groups[0][1].shape[0]
        starts = np.searchsorted(segments, np.arange(n_segments))
        twins = [self._twin_actions(rows, starts, actions) for actions, _, _ in groups]
        expanded = [
            np.nonzero(
                (probabilities >= self.outcome_tolerance)
                & (entropy >= self.entropy_threshold)
                & (twin < 0)[:, :, None]
            )  # (parent, member, outcome)
            for (_, probabilities, _), entropy, twin in zip(groups, entropies, twins, strict=True)
        ]
        best = self._posterior_costs(
            rows,
            objects,
            starts,
            segments,
            np.concatenate([g[0][m] for g, (_, m, _) in zip(groups, expanded, strict=True)]),
            np.concatenate([z for _, _, z in expanded]),
            np.concatenate([parent for parent, _, _ in expanded]),
            depth,
        )
        offset, results = 0, []
        for (actions, probabilities, _), (parent, member, outcome), twin in zip(
            groups, expanded, twins, strict=True
        ):
            n_group = len(actions)
            value = np.bincount(
                parent * n_group + member,
                probabilities[parent, member, outcome] * best[offset : offset + len(parent)],
                minlength=n_segments * n_group,
            ).reshape(n_segments, n_group)
            offset += len(parent)
            likely = probabilities >= self.outcome_tolerance
            costs = 1.0 + value / (probabilities * likely).sum(axis=-1)
            twinned = np.nonzero(twin >= 0)
            costs[twinned] = costs[twinned[0], twin[twinned]]
            results.append((actions, costs))
        return results

    def _posterior_costs(
        self,
        rows: NDArray[np.float64],
        objects: NDArray[np.intp],
        starts: NDArray[np.intp],
        segments: NDArray[np.intp],
        action: NDArray[np.intp],
        outcome: NDArray[np.intp],
        parent: NDArray[np.intp],
        depth: int,
    ) -> NDArray[np.float64]:
        """Best cost at ``depth - 1`` of each posterior (eq. 7) after (action, outcome) of a parent.

        The posteriors are independent, so they go in blocks of about
        ``_POSTERIOR_BLOCK_ROWS`` rows: the temporaries stay a few MB (fresh
        arrays of tens of MB cost more in page faults than the arithmetic).
        """
        counts = np.diff(np.append(starts, len(segments)))[parent]
        best = np.zeros(len(parent))
        for block in _blocks(counts, _POSTERIOR_BLOCK_ROWS):
            best[block] = self._block_posterior_costs(
                rows,
                objects,
                starts,
                action[block],
                outcome[block],
                parent[block],
                counts[block],
                depth,
            )
        return best

    def _block_posterior_costs(
        self,
        rows: NDArray[np.float64],
        objects: NDArray[np.intp],
        starts: NDArray[np.intp],
        action: NDArray[np.intp],
        outcome: NDArray[np.intp],
        parent: NDArray[np.intp],
        counts: NDArray[np.intp],
        depth: int,
    ) -> NDArray[np.float64]:
        """:meth:`_posterior_costs` of one block of posteriors, each of ``counts`` parent rows.

        The rows of each posterior are its parent's rows moved by the action,
        times the likelihood of the outcome, pruned to the cubes above
        ``prune_tolerance`` x its most likely one and renormalised.
        """
        child = np.repeat(np.arange(len(parent)), counts)
        first = np.cumsum(counts) - counts
        row = starts[parent][child] + np.arange(len(child)) - first[child]
        n_aspects = rows.shape[1]  # flat take: a 2-D fancy index is several times slower
        posterior = rows.ravel().take(
            (row * n_aspects)[:, None] + self._previous_aspect[action[child]]
        )
        posterior *= self.world.row_likelihoods(action[child], outcome[child], objects[row])
        marginal = posterior.sum(axis=1)
        keep = marginal >= self.prune_tolerance * np.maximum.reduceat(marginal, first)[child]
        kept = np.bincount(child[keep], marginal[keep], minlength=len(parent))
        posterior = posterior[keep] / kept[child[keep], None]
        return self._batch_costs(
            posterior, objects[row[keep]], child[keep], len(parent), depth - 1
        ).min(axis=1)

    def _twin_actions(
        self, rows: NDArray[np.float64], starts: NDArray[np.intp], actions: Any
    ) -> NDArray[np.intp]:
        """(n_segments, k): an earlier view action of ``actions`` reaching the same belief, or -1.

        View actions share one observation model (the (front, top) tags of the
        aspect reached), so two of them that reach the same belief -- e.g. from
        a belief uniform over aspects -- have the same value.
        """
        twins = np.full((len(starts), len(actions)), -1)
        views = [k for k, action in enumerate(actions) if self.world.is_view_action(action)]
        if len(views) < 2:
            return twins
        ends = np.append(starts[1:], rows.shape[0])
        previous = self._previous_aspect
        for segment, (start, end) in enumerate(zip(starts, ends, strict=True)):
            predicted = [rows[start:end, previous[actions[k]]] for k in views]
            for i, k in enumerate(views):
                for j in range(i):
                    if twins[segment, views[j]] < 0 and np.array_equal(predicted[j], predicted[i]):
                        twins[segment, k] = views[j]
                        break
        return twins

    def _prune(
        self, belief: NDArray[np.float64], objects: NDArray[np.intp] | None
    ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Drop cubes below ``prune_tolerance`` x the most likely one; renormalise."""
        marginal = belief.sum(axis=1)
        keep = np.flatnonzero(marginal >= self.prune_tolerance * marginal.max())
        indices = np.arange(belief.shape[0]) if objects is None else objects
        sub_belief = belief[keep]
        return sub_belief / sub_belief.sum(), indices[keep]

    def select_action(self, belief: NDArray[np.float64], rng: np.random.Generator) -> int:
        """The action the policy takes from ``belief``."""
        if self.policy == "random":
            return int(rng.integers(self.world.n_actions))
        if self.policy == "greedy_mi":
            return _first_best(self.information_gains(belief))
        # the policy is deterministic, so a belief met before (every episode
        # starts from the same uniform one) reuses its plan
        key = belief.tobytes()
        if key in self._plan_cache:  # least recently used out: the uniform belief stays
            self._plan_cache[key] = self._plan_cache.pop(key)
            return self._plan_cache[key]
        sub_belief, sub_objects = self._prune(belief, None)
        costs = self._action_costs(sub_belief, sub_objects, self.lookahead_depth)
        # ties (e.g. equivalent views) go to the most informative next action
        tied = np.flatnonzero(costs <= costs.min() + _TIE_TOLERANCE)
        if len(tied) > 1:
            tied = tied[[_first_best(self.information_gains(belief)[tied])]]
        if len(self._plan_cache) >= _PLAN_CACHE_SIZE:
            self._plan_cache.pop(next(iter(self._plan_cache)))
        self._plan_cache[key] = int(tied[0])
        return int(tied[0])

    # ------------------------------------------------------------ episodes
    def run(self, true_object: int, true_aspect: int, rng: np.random.Generator) -> PlannerRun:
        """Recognise ``true_object`` presented in ``true_aspect``; returns a PlannerRun.

        ``rng`` draws the detection noise (and the random policy's actions).
        """
        belief = self.initial_belief()
        record = PlannerRun()
        aspect = int(true_aspect)

        def observe(b: NDArray[np.float64]) -> None:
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


def run_trials(
    world: "ARCubeWorld",
    planner: MIPlanner,
    n_trials: int,
    seed: Any,
    progress: Callable[[int, int], object] | None = None,
) -> list[tuple[int, PlannerRun]]:
    """Present random cubes in random aspects ``n_trials`` times.

    Trial ``k`` draws its cube, aspect and noise from ``make_rng(seed, k)``, so
    every policy faces the same presentations for the same seed. ``progress``, if
    given, is called as ``progress(k + 1, n_trials)`` after each trial.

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
        if progress is not None:
            progress(trial + 1, n_trials)
    return results

"""The dense value iteration of :meth:`psrcore.planning.embedded.BeliefSpace.plan`.

The code before the pooled transitions became samples of one ``bincount`` (issue 18): every
sweep forms the (A, n, k) mask of which neighbour slot took which action and sums the
successors' values under it. The tests check ``plan`` against it and
``benchmarks/bench_inhand.py`` times both on the pipeline's B-space in the same run.
"""

import numpy as np

__all__ = ["dense_value_iteration"]


def dense_value_iteration(space, goal, experience=None):
    """``(values, q_values)`` of ``space.plan(goal, experience)``, by the dense masked sum."""
    reward, terminal = space.rewards(goal)
    n_states, n_actions = len(reward), space.n_actions_
    neighbour_actions = np.where(space._lends, space.actions_[space._neighbors], -1)  # (n, k)
    neighbour_next = space.successors_[space._neighbors]  # (n, k)
    masks = neighbour_actions[None] == np.arange(n_actions)[:, None, None]  # (A, n, k)
    bins, lent_next = space._experience_samples(experience)
    counts = masks.sum(axis=2) + np.bincount(bins, minlength=n_actions * n_states).reshape(
        n_actions, n_states
    )  # (A, n)
    available = counts > 0
    values = reward.copy()
    for _ in range(space.max_iterations):
        lent = np.bincount(bins, values[lent_next], minlength=n_actions * n_states)
        pooled = (masks * values[neighbour_next]).sum(axis=2) + lent.reshape(counts.shape)
        expected = pooled / np.maximum(counts, 1)
        q = np.where(available, reward + space.discount * expected, -np.inf)
        best = q.max(axis=0)
        new_values = np.where(terminal | ~available.any(axis=0), reward, best)
        converged = np.max(np.abs(new_values - values)) <= space.tolerance
        values = new_values
        if converged:
            break
    return values, q.T

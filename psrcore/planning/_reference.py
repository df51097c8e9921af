"""Plain per-state reference of :meth:`MIPlanner.information_gains`.

The straightforward implementation: loop over every (object, aspect) state,
build that state's outcome distribution ``P(z | o, x', a)`` from the ARcube
observation model, and accumulate ``P(o, z)``. It shares no code with the
vectorised planner, so the tests cross-check the two and
``benchmarks/bench_arcube_planner.py`` times it as the baseline.
"""

import numpy as np


def _outcome_distribution(world, action, obj, aspect_after, confusion, epsilon):
    """P(z | o, x', a) over all outcomes of ``action`` for one state."""
    front = world.front_tags[obj, aspect_after]
    top = world.top_tags[obj, aspect_after]
    if world.is_view_action(action):
        return np.outer(confusion[:, front], confusion[:, top]).ravel()
    name = world.actions[action]
    converged = True
    if name.startswith("TRACK_"):
        converged = world.tags.index(name[len("TRACK_") :]) in (front, top)
    return np.array([epsilon, 1.0 - epsilon]) if converged else np.array([1.0 - epsilon, epsilon])


def information_gains_loop(world, belief):
    """I(o; z | a) in bits for every action (eqs. 8-9), one state at a time."""
    epsilon = world.detection_noise
    n_tags = len(world.tags)
    confusion = np.full((n_tags, n_tags), epsilon / (n_tags - 1))
    np.fill_diagonal(confusion, 1.0 - epsilon)
    n_objects, n_aspects = belief.shape
    gains = np.zeros(world.n_actions)
    for action in range(world.n_actions):
        joint = np.zeros((n_objects, world.n_outcomes[action]))
        for obj in range(n_objects):
            for aspect in range(n_aspects):
                if belief[obj, aspect] > 0:
                    aspect_after = world.next_aspect[action, aspect]
                    joint[obj] += belief[obj, aspect] * _outcome_distribution(
                        world, action, obj, aspect_after, confusion, epsilon
                    )
        independent = np.outer(joint.sum(axis=1), joint.sum(axis=0))
        positive = joint > 0
        gains[action] = np.sum(joint[positive] * np.log2(joint[positive] / independent[positive]))
    return gains

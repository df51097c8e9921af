"""Plain references of :class:`~psrcore.planning.belief.MIPlanner`'s action values.

* :func:`information_gains_loop`: loop over every (object, aspect) state, build
  that state's outcome distribution ``P(z | o, x', a)`` from the ARcube
  observation model, and accumulate ``P(o, z)``. It shares no code with the
  planner.
* :func:`information_gains_per_action` and :func:`action_costs_recursive`: the
  planner's code before the outcome statistics (issue 18): one dense joint
  table ``P(o, z | a)`` per action (eq. 9), and the lookahead's expectimax one
  posterior at a time.

The tests cross-check the planner against all three, and
``benchmarks/bench_arcube_planner.py`` times them beside it in the same run.
"""

import numpy as np

from psrcore.planning.belief import _mutual_information_joint

_LN2 = np.log(2.0)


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


def information_gains_per_action(planner, belief, objects=None):
    """I(o; z | a) in bits for every action from one dense joint table per action (eq. 9)."""
    world = planner.world
    gains = np.empty(world.n_actions)
    for action in range(world.n_actions):
        joint = world.joint_outcome_probabilities(action, planner.predict(belief, action), objects)
        gains[action] = _mutual_information_joint(joint)
    return gains


def _column_entropies(joint):
    """P(z) and H(o | z) in bits for every column of joint tables P(o, z) (eqs. 4, 7)."""
    outcome_probabilities = joint.sum(axis=-2)
    log_joint = np.zeros_like(joint)
    np.log(joint, out=log_joint, where=joint > 0)
    weighted = (joint * log_joint).sum(axis=-2)
    entropies = np.zeros_like(outcome_probabilities)
    positive = outcome_probabilities > 0
    p = outcome_probabilities[positive]
    entropies[positive] = np.maximum(np.log(p) - weighted[positive] / p, 0.0) / _LN2
    return outcome_probabilities, entropies


def _equivalent_action(world, earlier_actions, earlier_predicted, action, predicted):
    """An earlier view action with the same predicted belief, or None."""
    if not world.is_view_action(action):
        return None
    for other, other_predicted in zip(earlier_actions, earlier_predicted, strict=True):
        if world.is_view_action(other) and np.array_equal(other_predicted, predicted):
            return int(other)
    return None


def action_costs_recursive(planner, belief, objects, depth):
    """Expected actions to the stopping rule of each first action, one posterior at a time.

    Same definition as :meth:`MIPlanner._action_costs` (expectimax over
    ``depth`` actions, the leaf heuristic ``1 + H(o | z, a) / information_rate``)
    on the dense joint tables of
    :meth:`~psrcore.domains.arcube.ARCubeWorld.grouped_joint_outcome_probabilities`.
    """
    world = planner.world
    costs = np.empty(world.n_actions)
    for actions, predicted, joint in world.grouped_joint_outcome_probabilities(belief, objects):
        outcome_probabilities, outcome_entropies = _column_entropies(joint)
        unfinished = outcome_entropies >= planner.entropy_threshold
        if depth == 1:
            heuristic = 1.0 + outcome_entropies / planner.information_rate
            costs[actions] = 1.0 + (outcome_probabilities * unfinished * heuristic).sum(axis=1)
            continue
        for k, action in enumerate(actions):
            twin = _equivalent_action(world, actions[:k], predicted[:k], action, predicted[k])
            if twin is not None:
                costs[action] = costs[twin]
                continue
            probabilities = outcome_probabilities[k]
            likely = probabilities >= planner.outcome_tolerance
            value = 0.0
            for outcome in np.flatnonzero(likely & unfinished[k]):
                posterior = predicted[k] * world.state_likelihood(action, outcome, objects)
                posterior /= posterior.sum()
                sub_belief, sub_objects = planner._prune(posterior, objects)
                value += (
                    probabilities[outcome]
                    * action_costs_recursive(planner, sub_belief, sub_objects, depth - 1).min()
                )
            costs[action] = 1.0 + value / probabilities[likely].sum()
    return costs


def select_action_reference(planner, belief):
    """``planner.select_action(belief)`` with the code before the outcome statistics (no cache)."""
    if planner.policy == "greedy_mi":
        return int(np.argmax(information_gains_per_action(planner, belief)))
    sub_belief, sub_objects = planner._prune(belief, None)
    costs = action_costs_recursive(planner, sub_belief, sub_objects, planner.lookahead_depth)
    tied = np.flatnonzero(costs <= costs.min() + 1e-9)
    if len(tied) > 1:
        tied = tied[[np.argmax(information_gains_per_action(planner, belief)[tied])]]
    return int(tied[0])

"""BeliefSpace: value iteration on embedded states, uncertainty and the greedy policy."""

import numpy as np
import pytest

from psrcore.planning._embedded_reference import dense_value_iteration
from psrcore.planning.embedded import BeliefSpace

LEFT, RIGHT = 0, 1


def _chain(n_positions=5, uncertain=()):
    """Two embedded states per position on a line: one moves left, one moves right.

    Labels are positions, except at ``uncertain`` positions where the twin gets
    a label far away (an ambiguous region with a large spread r(b)).
    """
    states, labels, actions, successors = [], [], [], []
    for position in range(n_positions):
        for action, twin in ((LEFT, 0.0), (RIGHT, 0.01)):
            states.append([position, twin])
            label = position + (50.0 if position in uncertain and action == RIGHT else 0.0)
            labels.append(label)
            target = position - 1 if action == LEFT else position + 1
            if 0 <= target < n_positions:
                actions.append(action)
                successors.append(2 * target + action)
            else:
                actions.append(-1)
                successors.append(-1)
    return np.array(states, float), np.array(labels), np.array(actions), np.array(successors)


def test_value_iteration_on_a_chain_gives_discounted_goal_reward():
    space = BeliefSpace(n_neighbors=2, discount=0.9, uncertainty_threshold=100.0)
    space.embed(*_chain()).plan(goal=lambda labels: labels >= 4)
    expected = 100.0 * 0.9 ** (4 - np.repeat(np.arange(5), 2))  # V(i) = gamma^(4-i) R_goal
    np.testing.assert_allclose(space.values_, expected)
    np.testing.assert_allclose(space.q_values_[0], [-np.inf, 0.9 * expected[2]])
    assert all(space.policy([p, 0.0]) == RIGHT for p in range(4))


def test_goal_on_the_left_reverses_the_policy():
    space = BeliefSpace(n_neighbors=2, uncertainty_threshold=100.0)
    space.embed(*_chain()).plan(goal=lambda labels: labels <= 0)
    assert space.policy([3.0, 0.0]) == LEFT
    assert space.values_[8] == pytest.approx(100.0 * 0.9**4)


JUMP = 2


def _chain_with_shortcut():
    """The chain (positions 10 apart) plus a JUMP from position 0 through an ambiguous region.

    The region X is two embedded states at one place whose labels disagree (-40 vs 0);
    from X, RIGHT reaches the goal. JUMP, X, goal is 2 steps; the chain is 4.
    """
    states, labels, actions, successors = _chain()
    states = states * [10.0, 1.0]
    n = len(states)
    goal_state = 9  # position 4, the RIGHT twin
    extra_states = [[0.0, 0.02], [50.0, 50.0], [50.0, 50.01]]
    return (
        np.vstack([states, extra_states]),
        np.r_[labels, 0.0, -40.0, 0.0],
        np.r_[actions, JUMP, RIGHT, -1],
        np.r_[successors, n + 1, goal_state, -1],
    )


@pytest.mark.parametrize(("threshold", "expected"), [(10.0, RIGHT), (1000.0, JUMP)])
def test_policy_avoids_high_uncertainty_region(threshold, expected):
    space = BeliefSpace(n_neighbors=3, uncertainty_threshold=threshold)
    space.embed(*_chain_with_shortcut()).plan(goal=lambda labels: labels >= 4)
    assert space.spread_[-2] > 10.0  # the ambiguous region
    assert (space.values_[-2] < 0) == (threshold == 10.0)
    assert space.policy([0.0, 0.0]) == expected
    # following the policy from position 0 reaches the goal
    state, visited = space.nearest([0.0, 0.0]), []
    while space.labels_[state] < 4:
        action = int(np.argmax(space.q_values_[state]))
        matches = [j for j in space._neighbors[state] if space.actions_[j] == action]
        state = space.successors_[matches[0]]
        visited.append(state)
        assert len(visited) <= 6


def _chain_with_misplaced_state():
    """The chain plus one state embedded at position 0 whose label (100) is of another region.

    Its own transition (JUMP) reaches the goal in one step: a neighbour of position 0 that
    lends it would let value iteration jump there.
    """
    states, labels, actions, successors = _chain()
    goal_state = 9
    return (
        np.vstack([states, [0.0, 0.02]]),
        np.r_[labels, 100.0],
        np.r_[actions, JUMP],
        np.r_[successors, goal_state],
    )


@pytest.mark.parametrize(("gap", "expected"), [(None, JUMP), (10.0, RIGHT)])
def test_transition_label_gap_keeps_misplaced_neighbours_from_lending_transitions(gap, expected):
    space = BeliefSpace(n_neighbors=3, uncertainty_threshold=1000.0, transition_label_gap=gap)
    space.embed(*_chain_with_misplaced_state()).plan(goal=lambda labels: labels == 4)
    assert space.policy([0.0, 0.0]) == expected
    if gap is None:  # one step through the misplaced state's transition
        assert space.values_[0] == pytest.approx(90.0)
    else:  # the chain needs several steps
        assert space.values_[0] < 0.9**2 * 100.0
    assert space.q_values_[-1, JUMP] == pytest.approx(90.0)  # its own transition stays


@pytest.mark.parametrize(("policy_neighbors", "expected"), [(1, LEFT), (3, RIGHT)])
def test_policy_averages_q_over_the_nearest_states_that_know_each_action(
    policy_neighbors, expected
):
    space = BeliefSpace(n_neighbors=2, policy_neighbors=policy_neighbors).embed(*_chain())
    space.plan(goal=lambda labels: labels >= 4)
    # the 3 states nearest to (0, 0) are 0, 1 (its twin) and 2 (position 1), here with LEFT unknown
    space.q_values_[:3] = [[10.0, 0.0], [0.0, 8.0], [-np.inf, 8.0]]
    # LEFT: (10 + 0) / 2 = 5; RIGHT: (0 + 8 + 8) / 3 = 5.33
    assert space.policy([0.0, 0.0]) == expected


def test_save_and_load_round_trip(tmp_path):
    space = BeliefSpace(n_neighbors=2, discount=0.8).embed(*_chain())
    space.save(tmp_path / "space.npz")
    loaded = BeliefSpace.load(tmp_path / "space.npz")
    assert loaded.discount == 0.8
    np.testing.assert_array_equal(loaded.states_, space.states_)
    np.testing.assert_array_equal(loaded.successors_, space.successors_)
    goal = lambda labels: labels >= 4  # noqa: E731
    np.testing.assert_allclose(loaded.plan(goal).values_, space.plan(goal).values_)


def test_bad_input():
    states, labels, actions, successors = _chain()
    with pytest.raises(ValueError, match="labels must have 10 rows"):
        BeliefSpace(n_neighbors=2).embed(states, labels[:3], actions, successors)
    with pytest.raises(ValueError, match="n_neighbors=20 must be in"):
        BeliefSpace(n_neighbors=20).embed(states, labels, actions, successors)
    with pytest.raises(ValueError, match="policy_neighbors=0 must be >= 1"):
        BeliefSpace(n_neighbors=2, policy_neighbors=0).embed(states, labels, actions, successors)
    with pytest.raises(ValueError, match="discount=1.0"):
        BeliefSpace(n_neighbors=2, discount=1.0).embed(*_chain()).plan(lambda x: x > 3)
    with pytest.raises(RuntimeError, match="call plan"):
        BeliefSpace(n_neighbors=2).embed(*_chain()).policy([0, 0])


@pytest.mark.parametrize("repeats", [1, 3])
def test_experienced_self_loops_are_pooled_like_recorded_transitions(repeats):
    # a RIGHT push at position 0 seen to leave the state where it was, `repeats` times: the
    # twins at position 0 (each the other's neighbour) pool it beside the recorded RIGHT
    # transition to position 1, V0 = gamma (V1 + m V0) / (1 + m)
    gamma = 0.9
    space = BeliefSpace(n_neighbors=2, discount=gamma, uncertainty_threshold=100.0)
    space.embed(*_chain())
    experience = [(0, RIGHT, 0)] * repeats
    space.plan(lambda labels: labels >= 4, experience)
    v1 = 100.0 * gamma**3
    expected = gamma * v1 / (1 + repeats * (1 - gamma))
    np.testing.assert_allclose(space.values_[:2], [expected, expected])
    np.testing.assert_allclose(
        space.values_[2:], 100.0 * gamma ** (4 - np.repeat(np.arange(1, 5), 2))
    )
    # a push no state here had recorded becomes available: LEFT at position 0 seen to reach 1
    space.plan(lambda labels: labels >= 4, [(1, LEFT, 2)])
    np.testing.assert_allclose(space.q_values_[0], [gamma * v1, gamma * v1])


def test_experience_lends_only_within_the_label_gap():
    space = BeliefSpace(n_neighbors=3, uncertainty_threshold=100.0, transition_label_gap=0.5)
    space.embed(*_chain())
    # a RIGHT push seen 5 times to take state 2 (position 1, the LEFT twin) back to state 0:
    # lent to the position-1 twins only, not to the position-0 states that hold state 2 as
    # a neighbour but whose labels differ by 1
    space.plan(lambda labels: labels >= 4, [(2, RIGHT, 0)] * 5)
    v, q = space.values_, space.q_values_
    assert q[3, RIGHT] == pytest.approx(0.9 * (v[5] + 5 * v[0]) / 6)  # its own, and the 5
    assert space._neighbors[0].tolist() == [0, 1, 2]  # state 0 holds state 2 ...
    assert q[0, RIGHT] == pytest.approx(0.9 * v[3])  # ... and keeps its twin's transition


def test_bad_experience():
    space = BeliefSpace(n_neighbors=2).embed(*_chain())
    with pytest.raises(ValueError, match="must index the 10 embedded states"):
        space.plan(lambda labels: labels >= 4, [(10, RIGHT, 0)])
    with pytest.raises(ValueError, match="below n_actions=2"):
        space.plan(lambda labels: labels >= 4, [(0, 2, 0)])


def _random_space(seed, n_states=400, n_actions=4, **params):
    """Random embedded states, labels, actions (-1: none) and successors."""
    rng = np.random.default_rng(seed)
    states = rng.normal(size=(n_states, 3))
    labels = rng.uniform(-90, 90, size=n_states)
    actions = rng.integers(-1, n_actions, size=n_states)
    successors = np.where(actions >= 0, rng.integers(n_states, size=n_states), -1)
    actions[actions.argmax()] = n_actions - 1  # every action index exists
    space = BeliefSpace(n_neighbors=8, uncertainty_threshold=60.0, **params)
    return space.embed(states, labels, actions, successors), rng


@pytest.mark.parametrize("label_gap", [None, 30.0])
def test_value_iteration_equals_the_dense_masked_sum(label_gap):
    """plan's pooled samples give the values and Q of the dense (A, n, k) sum to 1e-12."""
    space, rng = _random_space(0, transition_label_gap=label_gap)
    experience = np.stack([rng.integers(400, size=50), rng.integers(4, size=50),
                           rng.integers(400, size=50)], axis=1)  # fmt: skip
    for goal_centre in (-60.0, 0.0, 45.0):
        goal = lambda labels, c=goal_centre: np.abs(labels - c) < 15  # noqa: E731
        for seen in (None, experience):
            space.plan(goal, seen)
            values, q = dense_value_iteration(space, goal, seen)
            scale = np.abs(values).max()
            np.testing.assert_allclose(space.values_, values, rtol=0, atol=1e-12 * scale)
            np.testing.assert_array_equal(np.isfinite(space.q_values_), np.isfinite(q))
            known = np.isfinite(q)
            np.testing.assert_allclose(space.q_values_[known], q[known], rtol=0, atol=1e-12 * scale)


def test_policy_ties_go_to_the_lowest_action_whatever_the_round_off():
    space, _ = _random_space(1)
    space.plan(lambda labels: labels > 60)
    state = space.states_[0]
    nearest = space._index.kneighbors(state[None], 80, return_distance=False)[0]
    row = nearest[np.flatnonzero(np.isfinite(space.q_values_[nearest]).any(axis=1))[0]]
    space.q_values_[row] = [5.0, 7.0, 7.0 + 1e-11, -np.inf]
    assert space.policy(state) == 1  # within 1e-9 of the best: a tie, the lower action
    space.q_values_[row] = [5.0, 7.0, 7.0 + 1e-6, -np.inf]
    assert space.policy(state) == 2

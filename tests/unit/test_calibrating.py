"""Calibrating closed-loop policies (psrcore.planning.calibrating): random pushes, oracle."""

import numpy as np
import pytest

from psrcore.planning.calibrating import OraclePolicy, RandomPolicy
from psrcore.planning.embedded import BeliefSpace


def _chain(rng):
    """Five embedded states on a chain of angles 0..4: action 0 left, 1 right; PSR
    coordinates drawn at random, so nearness in them says nothing about the angle."""
    labels = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 0.0, 1.0, 2.0, 3.0])
    # the first five go right (0 -> 1 -> ... -> 4), the next four go left (1 -> 0, ...)
    actions = np.array([1, 1, 1, 1, -1, -1, 0, 0, 0])
    successors = np.array([1, 2, 3, 4, -1, -1, 5, 6, 7])
    space = BeliefSpace(n_neighbors=1, discount=0.9, uncertainty_threshold=10.0)
    return space.embed(rng.normal(size=(9, 2)), labels, actions, successors)


def _at_least_four(labels):
    return np.asarray(labels) >= 3.5


def test_oracle_plans_on_the_angles_by_hand():
    angle = {"now": 1.0}
    oracle = OraclePolicy(_chain(np.random.default_rng(0)), lambda: angle["now"])
    oracle.plan(_at_least_four)
    # one neighbour (itself), no uncertainty: V(4) = 100, V(a) = 0.9 V(a + 1) going right
    values = oracle.space.values_
    np.testing.assert_allclose(values[:5], [65.61, 72.9, 81.0, 90.0, 100.0])
    assert oracle(None) == 1  # right, whatever the PSR state
    angle["now"] = 3.2  # the nearest angle is 3: still right
    assert oracle(np.zeros(2)) == 1


def test_oracle_does_not_read_the_psr_coordinates():
    choices = []
    for seed in range(3):
        oracle = OraclePolicy(_chain(np.random.default_rng(seed)), lambda: 2.0)
        oracle.plan(_at_least_four)
        choices.append((oracle(np.zeros(2)), oracle.space.values_.copy()))
    for action, values in choices[1:]:
        assert action == choices[0][0]
        np.testing.assert_array_equal(values, choices[0][1])


def test_oracle_leaves_the_psr_space_as_it_was():
    space = _chain(np.random.default_rng(1))
    states = space.states_.copy()
    OraclePolicy(space, lambda: 0.0).plan(_at_least_four)
    np.testing.assert_array_equal(space.states_, states)
    assert not hasattr(space, "values_")


def test_random_policy_pushes_uniformly_and_repeats_for_a_seed():
    policy = RandomPolicy(4, np.random.default_rng(9))
    pushes = np.array([policy(None) for _ in range(8000)])
    # each action 2000 +- 4.6 standard deviations (sqrt(8000 * 0.25 * 0.75) = 38.7)
    np.testing.assert_allclose(np.bincount(pushes, minlength=4), 2000, atol=180)
    again = RandomPolicy(4, np.random.default_rng(9))
    assert [again(None) for _ in range(50)] == pushes[:50].tolist()


@pytest.mark.parametrize("angle", [0.0, 4.0])
def test_oracle_at_the_ends(angle):
    oracle = OraclePolicy(_chain(np.random.default_rng(2)), lambda: angle)
    oracle.plan(_at_least_four)
    # at 0 only right is known; at 4 (no action recorded) the nearest state with one decides
    assert oracle(None) == 1

"""Pushes for information on embedded PSR states (psrcore.planning.informative)."""

from types import SimpleNamespace

import numpy as np
import pytest
from pomdp import RandomPOMDP

from psrcore.planning.embedded import BeliefSpace
from psrcore.planning.informative import (
    InformativePolicy,
    end_hypotheses,
    observation_distributions,
)
from psrcore.tpsr import TPSR


def test_end_hypotheses_by_hand():
    # within 90 degrees of the reference (modulo 360): the same end
    labels = [85.0, -85.0, 60.0, 30.0, -30.0, 175.0]
    np.testing.assert_array_equal(end_hypotheses(labels, 85.0), [0, 1, 0, 0, 1, 0])
    np.testing.assert_array_equal(end_hypotheses(labels, -85.0), [1, 0, 1, 1, 0, 1])


def test_observation_distributions_match_the_filters_prediction():
    pomdp = RandomPOMDP(seed=2)
    model = TPSR(rank=3, window=2, n_centers=30, obs_kernel="delta", random_state=0)
    model.fit(pomdp.sample(5000, np.random.default_rng(0)))
    states = np.stack([model.initial_state(), model.update(model.initial_state(), 1, 2)])
    predicted = observation_distributions(model, states)
    assert predicted.shape == (2, model.n_actions_, len(model.observation_centers_))
    for i, b in enumerate(states):
        for action in range(model.n_actions_):
            np.testing.assert_allclose(
                predicted[i, action], model.observation_distribution(b, action), atol=1e-12
            )


def _space_and_model(labels):
    """Two observation centres; action 0 predicts the same for every state, action 1 tells
    states with a positive first coordinate from the others (by hand: 1 bit when split)."""
    # b = (x, 3, z) with x = +-1; z only makes the four states distinct
    states = np.array([[1.0, 3.0, 0.0], [1.0, 3.0, 0.1], [-1.0, 3.0, 0.0], [-1.0, 3.0, 0.1]])
    B = np.zeros((2, 2, 3, 3))  # (action, centre, rank, rank); b_inf = (0, 1/3, 0)
    B[0, :, 1, 1] = 0.5  # action 0: b_inf B b = 1/2 for each centre, whatever the state
    B[1, 0, 1, 0], B[1, 0, 1, 1] = 3.0, 1.0  # action 1: 1 + x for centre 0, ...
    B[1, 1, 1, 0], B[1, 1, 1, 1] = -3.0, 1.0  # ... and 1 - x for centre 1
    model = SimpleNamespace(
        b_inf_=np.array([0.0, 1.0 / 3.0, 0.0]), B_ao_=B, action_counts_=np.array([5, 5])
    )
    space = BeliefSpace(n_neighbors=4, uncertainty_threshold=1000.0, policy_neighbors=1)
    space.embed(states, np.asarray(labels, dtype=float), [0, 0, 0, -1], [1, 2, 3, -1])
    space.plan(lambda labels: labels > 1000.0)  # no goal: every Q equal, argmax = action 0
    return model, space


def test_split_neighbours_take_the_push_that_tells_the_ends_apart():
    # states 0, 1 point up (+85, +80), states 2, 3 down (-85, -80): prior 1/2 each
    model, space = _space_and_model([85.0, 80.0, -85.0, -80.0])
    policy = InformativePolicy(model, space)
    b = np.array([1.0, 3.0, 0.0])
    gains = policy.information_gains(b)
    # action 0 predicts (1/2, 1/2) for both ends: 0 bits; action 1 predicts (1, 0) for the
    # up end and (0, 1) for the down end: H(o) - H(o | h) = 1 - 0 bits
    np.testing.assert_allclose(gains, [0.0, 1.0], atol=1e-9)
    assert policy(b) == 1 and policy.last_informative_


def test_certain_states_follow_the_value_function():
    model, space = _space_and_model([85.0, 80.0, 84.0, 81.0])  # one end, spread < threshold
    policy = InformativePolicy(model, space)
    b = np.array([1.0, 3.0, 0.0])
    assert policy.information_gains(b) is None
    assert policy(b) == space.policy(b) and not policy.last_informative_


def test_a_push_below_min_information_is_not_taken():
    model, space = _space_and_model([85.0, 80.0, -85.0, -80.0])
    policy = InformativePolicy(model, space, min_information=1.5)  # more than 1 bit: none
    b = np.array([1.0, 3.0, 0.0])
    assert policy(b) == space.policy(b) and not policy.last_informative_
    assert np.nanmax(policy.last_gains_) == pytest.approx(1.0)


def test_unseen_actions_carry_no_gain():
    model, space = _space_and_model([85.0, 80.0, -85.0, -80.0])
    model.action_counts_ = np.array([5, 0])  # action 1 never seen in training
    policy = InformativePolicy(model, space)
    gains = policy.information_gains(np.array([1.0, 3.0, 0.0]))
    assert np.isnan(gains[1]) and gains[0] == pytest.approx(0.0, abs=1e-12)

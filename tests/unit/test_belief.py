"""Bayes update (eq. 7), entropy (eq. 4) and mutual information (eqs. 5, 9, 10)."""

import numpy as np
import pytest

from psrcore.planning.belief import bayes_update, entropy, mutual_information


def test_bayes_update_hand_computed():
    # prior (0.5, 0.3, 0.2), likelihood (0.9, 0.5, 0.1): evidence 0.45 + 0.15 + 0.02 = 0.62
    posterior = bayes_update([0.5, 0.3, 0.2], [0.9, 0.5, 0.1])
    np.testing.assert_allclose(posterior, [0.45 / 0.62, 0.15 / 0.62, 0.02 / 0.62])


def test_bayes_update_zero_likelihood_removes_state():
    posterior = bayes_update([0.25, 0.25, 0.5], [1.0, 0.0, 1.0])
    np.testing.assert_allclose(posterior, [1 / 3, 0.0, 2 / 3])


def test_bayes_update_rejects_impossible_observation():
    with pytest.raises(ValueError, match="zero probability"):
        bayes_update([1.0, 0.0], [0.0, 1.0])


@pytest.mark.parametrize(
    ("prior", "likelihood", "match"),
    [
        ([0.5, 0.6], [1.0, 1.0], "sum to 1"),
        ([1.5, -0.5], [1.0, 1.0], "non-negative"),
        ([0.5, 0.5], [1.0, 1.0, 1.0], "must match prior shape"),
        ([0.5, 0.5], [np.nan, 1.0], "finite"),
    ],
)
def test_bayes_update_bad_input(prior, likelihood, match):
    with pytest.raises(ValueError, match=match):
        bayes_update(prior, likelihood)


@pytest.mark.parametrize(
    ("p", "bits"),
    [
        ([1.0], 0.0),
        ([0.5, 0.5], 1.0),
        ([0.25] * 4, 2.0),
        ([0.5, 0.25, 0.25], 1.5),
        ([1.0, 0.0, 0.0], 0.0),
        ([0.1] * 10, np.log2(10)),
    ],
)
def test_entropy_hand_computed(p, bits):
    assert entropy(p) == pytest.approx(bits)


def test_entropy_rejects_non_distribution():
    with pytest.raises(ValueError, match="sum to 1"):
        entropy([0.5, 0.2])


def test_noiseless_channel_over_eight_states_is_three_bits():
    assert mutual_information(np.full(8, 1 / 8), np.eye(8)) == pytest.approx(3.0)


def test_uninformative_action_is_zero_bits():
    likelihood = np.tile([0.2, 0.3, 0.5], (6, 1))  # same outcome law in every state
    assert mutual_information(np.full(6, 1 / 6), likelihood) == pytest.approx(0.0, abs=1e-12)


def test_binary_symmetric_channel():
    # I = 1 - h(0.1) for a uniform input bit and crossover 0.1
    h = -(0.1 * np.log2(0.1) + 0.9 * np.log2(0.9))
    channel = np.array([[0.9, 0.1], [0.1, 0.9]])
    assert mutual_information([0.5, 0.5], channel) == pytest.approx(1.0 - h)


def test_deterministic_channel_gives_outcome_entropy():
    # states 0,1 -> outcome 0, state 2 -> outcome 1: I = H(z) = h(0.3) for prior (0.2, 0.5, 0.3)
    likelihood = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert mutual_information([0.2, 0.5, 0.3], likelihood) == pytest.approx(entropy([0.7, 0.3]))


def test_mutual_information_non_negative_and_bounded():
    rng = np.random.default_rng(0)
    for _ in range(50):
        prior = rng.dirichlet(np.ones(7))
        likelihood = rng.dirichlet(np.ones(4), size=7)
        value = mutual_information(prior, likelihood)
        assert 0.0 <= value <= min(entropy(prior), 2.0) + 1e-12


def test_mutual_information_bad_likelihood():
    with pytest.raises(ValueError, match="each row of likelihood"):
        mutual_information([0.5, 0.5], [[0.5, 0.6], [0.5, 0.5]])
    with pytest.raises(ValueError, match=r"must be \(n_states=2, n_outcomes\)"):
        mutual_information([0.5, 0.5], np.eye(3))

"""Information measures from outcome statistics (psrcore.planning.information, eqs. 4-10)."""

import numpy as np
import pytest

from psrcore.planning.belief import entropy, mutual_information
from psrcore.planning.information import (
    information_gains,
    outcome_statistics,
    plogp,
    posterior_entropies,
)


def test_plogp_hand_computed():
    np.testing.assert_allclose(plogp([0.0, 0.5, 1.0]), [0.0, 0.5 * np.log(0.5), 0.0])


def test_outcome_statistics_hand_computed():
    # P(o, z) = [[0.1, 0.3], [0.2, 0.4]]: P(z) = (0.3, 0.7), S(z) = sum_o p ln p per column
    joint = np.array([[0.1, 0.3], [0.2, 0.4]])
    probabilities, sums = outcome_statistics(joint)
    np.testing.assert_allclose(probabilities, [0.3, 0.7])
    np.testing.assert_allclose(
        sums, [0.1 * np.log(0.1) + 0.2 * np.log(0.2), 0.3 * np.log(0.3) + 0.4 * np.log(0.4)]
    )


def test_gains_equal_mutual_information_of_the_joint_table():
    rng = np.random.default_rng(0)
    for _ in range(20):
        prior = rng.dirichlet(np.ones(9))
        likelihood = rng.dirichlet(np.ones(5), size=9)
        probabilities, sums = outcome_statistics(prior[:, None] * likelihood)
        assert information_gains(entropy(prior), probabilities, sums) == pytest.approx(
            mutual_information(prior, likelihood), abs=1e-12
        )


def test_padded_outcomes_do_not_change_the_gain():
    joint = np.array([[0.25, 0.25], [0.0, 0.5]])
    probabilities, sums = outcome_statistics(joint)
    padded = [np.append(x, [0.0, 0.0]) for x in (probabilities, sums)]
    assert information_gains(1.0, *padded) == pytest.approx(
        information_gains(1.0, probabilities, sums)
    )


def test_posterior_entropies_equal_the_entropies_of_the_posteriors():
    rng = np.random.default_rng(1)
    joint = rng.dirichlet(np.ones(6 * 4)).reshape(6, 4)
    joint[:, 3] = 0.0  # an outcome that cannot happen: entropy 0
    joint /= joint.sum()
    probabilities, sums = outcome_statistics(joint)
    expected = [entropy(joint[:, z] / joint[:, z].sum()) for z in range(3)] + [0.0]
    np.testing.assert_allclose(posterior_entropies(probabilities, sums), expected, atol=1e-12)


def test_certain_posterior_has_zero_entropy():
    joint = np.array([[0.5, 0.0], [0.0, 0.5]])
    np.testing.assert_allclose(posterior_entropies(*outcome_statistics(joint)), [0.0, 0.0])

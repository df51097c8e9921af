"""IOHMM (psrcore.iohmm): brute-force path sums, EM, recovery, batching, errors."""

# ruff: noqa: E741  (O is the observation matrix, the papers' symbol)

import itertools

import numpy as np
import pytest
from pomdp import RandomPOMDP
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from psrcore import baum_welch
from psrcore.base import SequenceModel
from psrcore.baum_welch import Batch, e_step, forward_backward
from psrcore.data import Trajectory
from psrcore.exceptions import InvalidStateError, UnseenActionError, UnseenObservationError
from psrcore.iohmm import IOHMM

# a hand-made 3-state, 2-action, 2-observation IO-HMM with every entry positive
START = np.array([0.5, 0.3, 0.2])
T = np.array(
    [
        [[0.8, 0.1, 0.1], [0.2, 0.6, 0.2], [0.3, 0.3, 0.4]],
        [[0.1, 0.2, 0.7], [0.5, 0.25, 0.25], [0.05, 0.9, 0.05]],
    ]
)
O = np.array([[[0.9, 0.1], [0.3, 0.7], [0.5, 0.5]], [[0.2, 0.8], [0.6, 0.4], [0.75, 0.25]]])
ACTIONS, OBSERVATIONS = np.array([0, 1, 1, 0, 1]), np.array([1, 0, 1, 1, 0])


def _hand_made():
    """An IOHMM fitted on a little data (both actions seen), then given T, O and START."""
    model = IOHMM(3, init="random", max_iter=1, random_state=0)
    model.fit(Trajectory(ACTIONS, OBSERVATIONS))
    model.T_, model.O_, model.start_ = T.copy(), O.copy(), START.copy()
    return model


def _path_sums(actions, observations, n_steps):
    """P(s_{-1}, ..., s_{n_steps - 1}, o_<n_steps | a) for every path, by enumeration."""
    probabilities = {}
    for path in itertools.product(range(len(START)), repeat=n_steps + 1):
        p = START[path[0]]
        for t in range(n_steps):
            a, o = actions[t], observations[t]
            p *= T[a, path[t], path[t + 1]] * O[a, path[t + 1], o]
        probabilities[path] = p
    return probabilities


def test_score_filter_and_predictions_equal_brute_force_path_sums():
    model = _hand_made()
    paths = _path_sums(ACTIONS, OBSERVATIONS, len(ACTIONS))  # all 3^6 paths
    likelihood = sum(paths.values())
    assert model.score(Trajectory(ACTIONS, OBSERVATIONS)) == pytest.approx(np.log(likelihood))
    predictions, beliefs = model.filter_predictors(
        Trajectory(ACTIONS, OBSERVATIONS), {"p": {}}, return_states=True
    )
    for t in range(len(ACTIONS)):
        prefix = _path_sums(ACTIONS, OBSERVATIONS, t + 1)
        belief = np.zeros(3)
        for path, p in prefix.items():
            belief[path[-1]] += p
        np.testing.assert_allclose(beliefs[t], belief / belief.sum(), rtol=1e-12)
        # P(o_t | a_<=t, o_<t): the path sums with o_t set to each symbol
        joint = [sum(_path_sums(ACTIONS, [*OBSERVATIONS[:t], z], t + 1).values()) for z in range(2)]
        np.testing.assert_allclose(predictions["p"][t], np.array(joint) / sum(joint), rtol=1e-12)
    np.testing.assert_allclose(predictions["p"].sum(axis=1), 1.0)


@pytest.mark.parametrize("side_by_side", [64, 0])  # both kinds of product in _by_action
def test_posteriors_and_expected_counts_equal_brute_force_marginals(monkeypatch, side_by_side):
    monkeypatch.setattr(baum_welch, "_SIDE_BY_SIDE", side_by_side)
    paths = _path_sums(ACTIONS, OBSERVATIONS, len(ACTIONS))
    total = sum(paths.values())
    gamma, xi = np.zeros((6, 3)), np.zeros((5, 3, 3))  # gamma row t is s_{t-1}
    for path, p in paths.items():
        gamma[np.arange(6), path] += p / total
        xi[np.arange(5), path[:-1], path[1:]] += p / total
    # a second, shorter piece checks that padded steps count for nothing
    pieces = [(ACTIONS, OBSERVATIONS), (ACTIONS[:2], OBSERVATIONS[:2])]
    batch = Batch(pieces, 2, 2)
    alpha, beta, scale, _ = forward_backward(T, O, START, batch)
    np.testing.assert_allclose((alpha * beta)[:, 0], gamma, rtol=1e-12)
    for t, (a, o) in enumerate(zip(ACTIONS, OBSERVATIONS, strict=True)):
        xi_t = alpha[t, 0, :, None] * T[a] * O[a, :, o] * beta[t + 1, 0] / scale[t, 0]  # eq. 37
        np.testing.assert_allclose(xi_t, xi[t], rtol=1e-12)
    short = _path_sums(ACTIONS, OBSERVATIONS, 2)
    short_total = sum(short.values())
    log_likelihood, (start_counts, T_counts, O_counts) = e_step((START, T, O), batch)
    assert log_likelihood == pytest.approx(np.log(total) + np.log(short_total))
    expected_T, expected_O, expected_start = np.zeros_like(T), np.zeros_like(O), gamma[0].copy()
    for t, (a, o) in enumerate(zip(ACTIONS, OBSERVATIONS, strict=True)):
        expected_T[a] += xi[t]
        expected_O[a, :, o] += gamma[t + 1]
    for path, p in short.items():
        expected_start[path[0]] += p / short_total
        for t in range(2):
            expected_T[ACTIONS[t], path[t], path[t + 1]] += p / short_total
            expected_O[ACTIONS[t], path[t + 1], OBSERVATIONS[t]] += p / short_total
    np.testing.assert_allclose(start_counts, expected_start, rtol=1e-12)
    np.testing.assert_allclose(T_counts, expected_T, rtol=1e-12)
    np.testing.assert_allclose(O_counts, expected_O, rtol=1e-12)


@pytest.fixture(scope="module")
def pomdp_data():
    pomdp = RandomPOMDP(n_states=3, n_actions=2, n_observations=3, seed=0)
    return pomdp, pomdp.sample(20000, np.random.default_rng(100))


@pytest.mark.parametrize("pseudo_count", [0.0, 1e-3])
def test_em_never_decreases_the_training_log_likelihood(pomdp_data, pseudo_count):
    _, train = pomdp_data
    model = IOHMM(3, init="random", max_iter=40, tol=0, pseudo_count=pseudo_count, random_state=3)
    model.fit(Trajectory(train.actions[:5000], train.observations[:5000]))
    history = model.log_likelihood_history_
    assert len(history) == model.n_iter_ + 1 > 20
    assert np.all(np.diff(history) >= -1e-8 * np.abs(history[:-1]))
    assert model.log_likelihood_ == history[-1] == model.log_likelihoods_[0]


def test_em_stops_on_a_small_relative_improvement(pomdp_data):
    _, train = pomdp_data
    model = IOHMM(3, init="random", max_iter=500, tol=1e-3, random_state=0).fit(train)
    history = model.log_likelihood_history_
    relative = np.diff(history) / np.abs(history[:-1])
    assert model.n_iter_ < 500 and relative[-1] <= 1e-3 and (relative[:-1] > 1e-3).all()


def test_m_step_adds_the_pseudo_count_and_fills_empty_rows():
    counts = (np.array([2.0, 0.0]), np.array([[[1.0, 3.0], [0.0, 0.0]]]), np.ones((1, 2, 3)))
    start, T, O = baum_welch.m_step(counts, 0.5)
    np.testing.assert_allclose(start, [2.5 / 3, 0.5 / 3])
    np.testing.assert_allclose(T, [[[1.5 / 5, 3.5 / 5], [0.5, 0.5]]])
    np.testing.assert_allclose(O, np.full((1, 2, 3), 1 / 3))
    np.testing.assert_allclose(baum_welch.m_step(counts, 0.0)[1], [[[0.25, 0.75], [0.5, 0.5]]])


def test_whole_trajectory_chunks_give_the_exact_log_likelihood(pomdp_data):
    _, train = pomdp_data
    pieces = [
        Trajectory(train.actions[:700], train.observations[:700]),
        Trajectory(train.actions[-300:], train.observations[-300:]),
    ]
    model = IOHMM(3, n_restarts=2, max_iter=5, chunk_length=1000, random_state=0).fit(pieces)
    assert len(model.log_likelihoods_) == 2
    assert model.log_likelihood_ == pytest.approx(model.score(pieces), rel=1e-10)
    assert model.log_likelihood_ == model.log_likelihoods_.max()
    for attribute in ("T_", "O_", "start_"):
        np.testing.assert_allclose(getattr(model, attribute).sum(axis=-1), 1.0)
        assert (getattr(model, attribute) > 0).all()


def test_recovers_the_bayes_filter_predictions(pomdp_data):
    pomdp, train = pomdp_data
    test = pomdp.sample(2000, np.random.default_rng(200))
    history = Trajectory(test.actions[:-1], test.observations[:-1])
    truth = pomdp.predictions(history, test.actions[1:])  # P(o_{t+1} | a_{t+1}, h_t)

    def mean_total_variation(n_states):
        model = IOHMM(n_states, random_state=0).fit(train)
        predictions = model.filter_predict(test)[0][1:]
        return 0.5 * np.abs(predictions - truth).sum(axis=1).mean()

    # measured 0.016 with 3 states (0.015-0.020 over four POMDP seeds); 0.18 with one
    assert mean_total_variation(3) < 0.03
    assert mean_total_variation(1) > 0.1


def _filter_cases():
    """A model with an unseen action (2) and an impossible step (a=1, o=2), and sequences."""
    rng = np.random.default_rng(5)
    train = Trajectory(rng.integers(2, size=300), rng.integers(3, size=300))
    model = IOHMM(3, n_restarts=1, max_iter=5, random_state=0, n_actions=3).fit(train)
    model.O_[1, :, 2] = 0.0
    model.O_[1] /= model.O_[1].sum(axis=1, keepdims=True)
    trajectories = [
        Trajectory(rng.integers(2, size=n), rng.integers(2, size=n)) for n in (12, 1, 30)
    ]
    trajectories.append(Trajectory([0, 2, 1, 1, 0, 2, 1], [1, 0, 2, 0, 2, 1, 1]))
    trajectories.append(Trajectory([1, 1, 0], [2, 2, 1]))
    return model, trajectories


def test_batched_filter_equals_the_per_sequence_loop():
    model, trajectories = _filter_cases()
    options = {"on_invalid": "restart", "return_restarts": True, "return_states": True}
    for states in (None, np.random.default_rng(0).dirichlet(np.ones(3), size=5)):
        batched = model.filter_predictors_many(trajectories, {"p": {}}, states=states, **options)
        looped = SequenceModel.filter_predictors_many(
            model, trajectories, {"p": {}}, states=states, **options
        )
        for got, expected in zip(batched[0]["p"], looped[0]["p"], strict=True):
            np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
        for part in (1, 2):
            for got, expected in zip(batched[part], looped[part], strict=True):
                np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    restarts = batched[2]
    np.testing.assert_array_equal(restarts[3], [0, 1, 1, 0, 0, 1, 0])  # a=2 and (1, 2)
    assert np.isnan(batched[0]["p"][3][[1, 5]]).all()  # failed in propagate: no prediction
    assert np.isfinite(batched[0]["p"][3][[0, 2, 3, 4, 6]]).all()  # (1, 2) was predicted
    assert not restarts[0].any() and not restarts[2].any()
    for got, expected in zip(
        model.filter_many(trajectories, on_invalid="restart"),
        SequenceModel.filter_many(model, trajectories, on_invalid="restart"),
        strict=True,
    ):
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    with pytest.raises(
        UnseenActionError, match=r"action=2 is unknown to the model: its actions are \[0, 1\]"
    ):
        model.filter_predictors_many(trajectories[:4], {"p": {}})
    with pytest.raises(InvalidStateError, match="observation 2 has probability 0"):
        model.filter_predictors_many(trajectories[-1:], {"p": {}})
    with pytest.raises(UnseenObservationError, match="observation=3 is unknown"):
        model.filter_many([Trajectory([0, 0], [0, 3])], on_invalid="restart")
    with pytest.raises(TypeError, match="take no options"):
        model.filter_predictors_many(trajectories, {"p": {"mode": "map"}})


def test_protocol_steps_and_observation_distribution():
    model = _hand_made()
    belief = np.array([0.2, 0.5, 0.3])
    prior = model.propagate(belief, 1)
    np.testing.assert_allclose(model.predict_from_prior(prior), belief @ T[1] @ O[1])
    np.testing.assert_allclose(model.observation_distribution(belief, 1), belief @ T[1] @ O[1])
    joint = (belief @ T[1]) * O[1, :, 0]
    np.testing.assert_allclose(model.condition(prior, 0), joint / joint.sum())
    np.testing.assert_allclose(
        model.predict_sequence(belief, [1, 0])[1], belief @ T[1] @ T[0] @ O[0]
    )
    np.testing.assert_array_equal(model.initial_state(), START)


def test_same_random_state_gives_the_same_fit(pomdp_data):
    _, train = pomdp_data
    short = Trajectory(train.actions[:2000], train.observations[:2000])
    for init in ("split", "random"):
        fits = [IOHMM(3, n_restarts=2, init=init, max_iter=10, random_state=7) for _ in range(2)]
        fits = [model.fit(short) for model in fits]
        np.testing.assert_array_equal(fits[0].T_, fits[1].T_)
        np.testing.assert_array_equal(fits[0].log_likelihoods_, fits[1].log_likelihoods_)
        other = IOHMM(3, n_restarts=2, init=init, max_iter=10, random_state=8).fit(short)
        assert not np.array_equal(other.T_, fits[0].T_)


def test_clone_and_get_params():
    model = IOHMM(4, n_restarts=2, tol=1e-3, random_state=1, n_observations=5)
    params = model.get_params()
    assert params == {
        "n_states": 4,
        "n_restarts": 2,
        "init": "split",
        "max_iter": 300,
        "tol": 1e-3,
        "move_iter": 10,
        "n_merge_candidates": 5,
        "n_split_candidates": 3,
        "chunk_length": 200,
        "pseudo_count": 1e-3,
        "random_state": 1,
        "n_observations": 5,
        "n_actions": None,
    }
    assert clone(model).get_params() == params
    assert not hasattr(clone(_hand_made()), "T_")


@pytest.mark.parametrize(
    ("params", "error", "match"),
    [
        ({"n_states": 0}, ValueError, "n_states=0 must be >= 1"),
        ({"n_states": 2.5}, TypeError, "n_states=2.5 must be an integer >= 1"),
        ({"n_restarts": 0}, ValueError, "n_restarts=0 must be >= 1"),
        ({"max_iter": True}, TypeError, "max_iter=True must be an integer"),
        ({"chunk_length": 0}, ValueError, "chunk_length=0 must be >= 1"),
        ({"move_iter": 0}, ValueError, "move_iter=0 must be >= 1"),
        ({"n_merge_candidates": 1.5}, TypeError, "n_merge_candidates=1.5 must be an integer"),
        ({"n_split_candidates": 0}, ValueError, "n_split_candidates=0 must be >= 1"),
        ({"init": "kmeans"}, ValueError, r"init='kmeans' must be one of \['random', 'split'\]"),
        ({"tol": -1.0}, ValueError, "tol=-1.0 must be >= 0"),
        ({"pseudo_count": "a"}, TypeError, "pseudo_count='a' must be a real number"),
        ({"random_state": -1}, ValueError, "random_state=-1 must be >= 0"),
        ({"n_observations": 1}, ValueError, "n_observations=1 must be >= .* = 2"),
        ({"n_actions": 0}, ValueError, "n_actions=0 must be >= 1"),
    ],
)
def test_bad_parameters_fail_in_fit(params, error, match):
    with pytest.raises(error, match=match):
        IOHMM(**{"n_states": 2, **params}).fit(Trajectory(ACTIONS, OBSERVATIONS))


def test_bad_inputs_fail_with_typed_errors():
    continuous = Trajectory(ACTIONS, np.ones((5, 2)))
    with pytest.raises(TypeError, match="observations must be discrete"):
        IOHMM(2).fit(continuous)
    with pytest.raises(TypeError, match="actions must be discrete"):
        IOHMM(2).fit(Trajectory(np.ones((5, 2)), OBSERVATIONS))
    with pytest.raises(TypeError, match="expected a Trajectory"):
        IOHMM(2).fit([ACTIONS])
    with pytest.raises(NotFittedError):
        IOHMM(2).initial_state()
    model = _hand_made()
    with pytest.raises(
        UnseenActionError, match=r"action=2 is unknown to the model: its actions are \[0, 1\]"
    ):
        model.propagate(START, 2)
    with pytest.raises(TypeError, match="action must be an integer symbol, got dtype float64"):
        model.propagate(START, 0.5)
    with pytest.raises(UnseenObservationError, match="observation=2 is unknown"):
        model.update(START, 0, 2, on_invalid="restart")
    with pytest.raises(InvalidStateError, match="state must be a finite non-negative belief"):
        model.predict(np.array([0.5, np.nan, 0.5]), 0)
    with pytest.raises(InvalidStateError, match=r"shape \(3,\)"):
        model.predict(np.ones(2) / 2, 0)
    with pytest.raises(UnseenActionError):
        model.score(Trajectory([0, 5], [0, 0]))
    with pytest.raises(TypeError, match="observations must be discrete"):
        model.filter_many([continuous])

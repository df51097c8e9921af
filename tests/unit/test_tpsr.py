"""TPSR (paper 000, Alg. 1) against the exact Bayes filter of a known POMDP."""

import numpy as np
import pytest
from pomdp import RandomPOMDP
from sklearn.base import clone

from psrcore.data import Trajectory
from psrcore.planning.embedded import BeliefSpace
from psrcore.tpsr import TPSR

FEATURES = {
    "rbf": {"features": "rbf", "bandwidth": 0.5},
    "string": {"features": "string", "subsequence_length": 2, "decay": 0.5},
    "delta": {"features": "delta"},
    "delta_sqrt": {"features": "delta", "hankel_scaling": "sqrt"},
    "delta_all_sqrt": {"features": "delta", "hankel_scaling": "sqrt", "indicator_lengths": "all"},
    "string_sqrt": {"features": "string", "subsequence_length": 2, "hankel_scaling": "sqrt"},
}


@pytest.fixture(scope="module")
def pomdp():
    return RandomPOMDP(n_states=3, n_actions=2, n_observations=3, seed=0)


@pytest.fixture(scope="module")
def held_out(pomdp):
    test = pomdp.sample(600, np.random.default_rng(99))
    next_actions = test.actions[1:]
    return test, next_actions, pomdp.predictions(test, np.r_[next_actions, 0])[:-1]


def _prediction_error(model, held_out, observed=None, order=slice(None)):
    """Mean total-variation distance of P(o | a_{t+1}, h_t) from the exact filter.

    ``observed`` is the test run as the model sees it (default: the test itself);
    ``order`` puts the model's observation centres in the order of the POMDP's symbols.
    """
    test, next_actions, exact = held_out
    states = model.filter(test if observed is None else observed)[:-1]
    predicted = np.array(
        [
            model.observation_distribution(b, a)[order]
            for b, a in zip(states, next_actions, strict=True)
        ]
    )
    return 0.5 * np.abs(predicted - exact).sum(axis=1).mean()


def _memoryless_error(train, held_out):
    test, next_actions, exact = held_out
    counts = np.zeros((2, 3))
    np.add.at(counts, (train.actions, train.observations), 1)
    memoryless = counts / counts.sum(axis=1, keepdims=True)  # P(o | a)
    return 0.5 * np.abs(memoryless[next_actions] - exact).sum(axis=1).mean()


@pytest.mark.parametrize("kind", sorted(FEATURES))
def test_predictions_approach_exact_bayes_filter(pomdp, held_out, kind):
    errors = []
    for n_steps in (16000, 64000):
        train = pomdp.sample(n_steps, np.random.default_rng(1))
        model = TPSR(rank=3, window=2, n_centers=60, obs_kernel="delta", **FEATURES[kind])
        errors.append(_prediction_error(model.fit(train), held_out))
        baseline = _memoryless_error(train, held_out)
        assert errors[-1] < 0.4 * baseline, (kind, n_steps, errors[-1], baseline)
    assert errors[1] < errors[0]


def test_initial_prediction_is_the_stationary_observation_law(pomdp):
    train = pomdp.sample(20000, np.random.default_rng(2))
    model = TPSR(rank=3, window=2, n_centers=40, obs_kernel="delta", **FEATURES["rbf"]).fit(train)
    b = model.initial_state()
    assert model.b_inf_ @ b == pytest.approx(1.0)
    for action in range(2):
        exact = pomdp.initial @ pomdp.T[action] @ pomdp.O[action]
        np.testing.assert_allclose(model.observation_distribution(b, action), exact, atol=0.02)


def test_continuous_observations_with_rbf_kernel():
    rng = np.random.default_rng(3)
    pomdp = RandomPOMDP(seed=1)
    symbols = pomdp.sample(3000, rng)
    centres = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]])
    noisy = Trajectory(
        symbols.actions, centres[symbols.observations] + rng.normal(0, 0.3, (3000, 2))
    )
    for kind in ("rbf", "string"):
        model = TPSR(
            rank=3,
            window=2,
            n_centers=50,
            n_symbols=3,
            n_observation_centers=3,
            features=kind,
            subsequence_length=2,
        ).fit(noisy)
        states = model.filter(noisy)
        assert states.shape == (3000, 3)
        np.testing.assert_allclose(states @ model.b_inf_, 1.0)
        p = model.observation_distribution(states[-1], 0)
        assert p.shape == (3,) and p.sum() == pytest.approx(1.0) and np.all(p >= 0)


def test_rank_from_singular_values(pomdp):
    train = pomdp.sample(8000, np.random.default_rng(4))
    model = TPSR(
        rank=None, energy=0.999, window=2, n_centers=40, obs_kernel="delta", **FEATURES["rbf"]
    ).fit(train)
    S = model.singular_values_
    assert model.rank_ == np.searchsorted(np.cumsum(S**2) / np.sum(S**2), 0.999) + 1
    assert model.b_star_.shape == (model.rank_,)


def test_sklearn_conventions(pomdp):
    model = TPSR(rank=4, n_centers=10)
    assert clone(model).get_params() == model.get_params()
    assert model.set_params(rank=3).rank == 3
    assert not hasattr(model, "B_ao_")


def test_degenerate_cases(pomdp):
    train = pomdp.sample(3000, np.random.default_rng(5))
    only_action_0 = Trajectory(train.actions * 0, train.observations)
    model = TPSR(rank=2, window=2, n_centers=30, obs_kernel="delta", **FEATURES["rbf"])
    model.fit(Trajectory(np.r_[train.actions[:-1] * 0, 1], train.observations))
    b = model.initial_state()
    with pytest.raises(ValueError, match="action 1 was never seen in training"):
        model.update(b, 1, 0)
    with pytest.raises(ValueError, match="action 7 was never seen"):
        model.observation_distribution(b, 7)
    with pytest.raises(ValueError, match="finite vector"):
        model.update(np.full(2, np.nan), 0, 0)
    with pytest.raises(ValueError, match="zero kernel weight"):
        model.update(b, 0, 9)  # an observation never seen with the delta kernel
    with pytest.raises(ValueError, match="normaliser b_inf @ b"):
        model.update(-b, 0, 0)
    with pytest.raises(ValueError, match="obs_kernel='delta' needs discrete"):
        TPSR(obs_kernel="delta").fit(Trajectory([0, 1] * 10, np.zeros((20, 2))))
    with pytest.raises(ValueError, match="n_centers=5000 must be <= the number of windows"):
        TPSR(n_centers=5000, window=2).fit(only_action_0)
    with pytest.raises(ValueError, match="rank=99 must be <= min"):
        TPSR(rank=99, window=2, n_centers=10, obs_kernel="delta").fit(only_action_0)
    with pytest.raises(ValueError, match="features='fourier'"):
        TPSR(features="fourier").fit(only_action_0)


def test_belief_space_from_a_learned_model(pomdp):
    train = pomdp.sample(4000, np.random.default_rng(6))
    model = TPSR(rank=3, window=2, n_centers=40, obs_kernel="delta", **FEATURES["rbf"]).fit(train)
    space = BeliefSpace(n_neighbors=5, uncertainty_threshold=0.8, max_steps=6)
    space.populate(model, train, stride=7)
    n_starts = len(range(0, len(train) - 6 + 1, 7))
    assert len(space.states_) == 5 * n_starts  # steps 2..6 of every start
    # a populated state equals filtering its window from b_star
    first = model.initial_state()
    for t in range(2):
        first = model.update(first, train.actions[t], train.observations[t])
    np.testing.assert_allclose(space.states_[0], first)
    assert space.labels_[0] == train.labels[1]
    space.plan(goal=lambda labels: labels == 2)
    assert space.policy(first) in (0, 1)


def test_observation_bandwidth_lets_continuous_observations_select_centres(pomdp, held_out):
    """With the median trick the few observation centres get near-uniform weights (eq. 16)."""
    symbol_means = np.array([[0.0, 0.0], [3.0, 0.0], [0.0, 3.0]])
    rng = np.random.default_rng(5)
    symbols = pomdp.sample(16000, rng)
    noisy = Trajectory(
        symbols.actions, symbol_means[symbols.observations] + rng.normal(0, 0.3, (16000, 2))
    )
    test = held_out[0]
    noisy_test = Trajectory(
        test.actions, symbol_means[test.observations] + rng.normal(0, 0.3, (len(test), 2))
    )
    errors = {}
    for width in (None, 0.5):
        model = TPSR(
            rank=3,
            window=2,
            n_centers=60,
            n_observation_centers=3,
            features="rbf",
            observation_bandwidth=width,
        ).fit(noisy)
        # order the k-means centres like the symbols they sit on
        order = np.argmin(((model.observation_centers_[:, None] - symbol_means) ** 2).sum(2), 0)
        errors[width] = _prediction_error(model, held_out, noisy_test, order)
    assert model.observation_bandwidth_ == 0.5
    assert errors[0.5] < 0.25 * errors[None], errors
    with pytest.raises(ValueError, match="observation_bandwidth=-1.0 must be 'median'"):
        TPSR(n_centers=60, features="rbf", observation_bandwidth=-1.0).fit(noisy)


def test_scaled_hankel_recovers_the_exact_filter_from_exact_statistics(pomdp):
    """With indicator features and nearly exact statistics (400k steps), the scaled-SVD PSR of
    the true rank predicts as the Bayes filter does (consistency of the spectral estimate)."""
    train = pomdp.sample(400000, np.random.default_rng(5))
    test = pomdp.sample(300, np.random.default_rng(6))
    next_actions = test.actions[1:]
    exact = pomdp.predictions(test, np.r_[next_actions, 0])[:-1]
    model = TPSR(rank=3, window=1, features="delta", hankel_scaling="sqrt", obs_kernel="delta")
    error = _prediction_error(model.fit(train), (test, next_actions, exact))
    assert error < 0.01
    assert model.b_inf_ @ model.initial_state() == pytest.approx(1.0)


def test_delta_features_are_sparse_indicators(pomdp):
    train = pomdp.sample(3000, np.random.default_rng(7))
    model = TPSR(rank=3, window=2, n_centers=10, features="delta", obs_kernel="delta")
    phi_H, phi_T = model.fit(train).window_features(train)
    assert phi_H.shape[1] == 11 and phi_T.shape[1] == 10
    assert set(np.unique(phi_T.toarray())) <= {0.0, 1.0}
    assert np.all(phi_T.sum(axis=1) <= 1)


def test_indicators_of_every_length_see_the_latest_history_steps_and_first_test_steps(pomdp):
    train = pomdp.sample(3000, np.random.default_rng(7))
    model = TPSR(rank=3, window=2, n_centers=100, features="delta", obs_kernel="delta",
                 indicator_lengths="all").fit(train)  # fmt: skip
    one_step, two_steps = model.features_.lengths_
    phi_H, phi_T = model.window_features(train)
    n_one = len(one_step.centers_)
    assert phi_H.shape[1] == n_one + len(two_steps.centers_) + 1
    # window t covers steps t..t+3: history t, t+1 (latest t+1), test t+2, t+3
    symbol = train.actions * 10 + train.observations
    for t in (0, 5, 17):
        row_H, row_T = phi_H[t].toarray().ravel(), phi_T[t].toarray().ravel()
        assert row_H.sum() == 3 and row_T.sum() == 2  # every length present, plus the constant
        codes = one_step.centers_[:, 0] * 10 + one_step.centers_[:, 1] - model.n_actions_
        assert codes[np.flatnonzero(row_H[:n_one])[0]] == symbol[t + 1]  # latest history step
        assert codes[np.flatnonzero(row_T[:n_one])[0]] == symbol[t + 2]  # first test step
    with pytest.raises(ValueError, match="indicator_lengths='some' must be one of"):
        TPSR(rank=2, window=1, features="delta", indicator_lengths="some").fit(train)


def test_hankel_scaling_is_validated(pomdp):
    train = pomdp.sample(2000, np.random.default_rng(8))
    with pytest.raises(ValueError, match="hankel_scaling='cca' must be one of"):
        TPSR(rank=2, window=1, n_centers=10, hankel_scaling="cca").fit(train)


def test_truncated_svd_gives_the_full_svds_predictions(pomdp, held_out, monkeypatch):
    """Above ``_FULL_SVD_MAX`` tests and histories the leading triplets replace the full SVD;
    the PSR's predictions agree to round-off (window 3: 216 strings of each length 3)."""
    import psrcore.tpsr

    train = pomdp.sample(30000, np.random.default_rng(11))
    params = {"rank": 3, "window": 3, "n_centers": 400, "features": "delta", "obs_kernel": "delta",
              "hankel_scaling": "sqrt", "indicator_lengths": "all"}  # fmt: skip
    monkeypatch.setattr(psrcore.tpsr, "_FULL_SVD_MAX", 50)
    truncated = TPSR(**params).fit(train)
    assert len(truncated.singular_values_) == 4  # rank + 1: the SVD was truncated
    monkeypatch.setattr(psrcore.tpsr, "_FULL_SVD_MAX", 10**6)
    full = TPSR(**params).fit(train)
    assert len(full.singular_values_) > 50
    np.testing.assert_allclose(truncated.singular_values_, full.singular_values_[:4], rtol=1e-10)
    test, next_actions, _ = held_out

    def predictions(model):
        states = model.filter(test)[:-1]
        pairs = zip(states, next_actions, strict=True)
        return [model.observation_distribution(b, a) for b, a in pairs]

    np.testing.assert_allclose(predictions(truncated), predictions(full), atol=1e-8)

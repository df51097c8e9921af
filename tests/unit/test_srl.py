"""AutoEncoder and RoboticPriors: gradients, plain references, toy worlds, scikit-learn checks."""

import warnings

import numpy as np
import pytest
from sklearn.decomposition import PCA
from sklearn.exceptions import ConvergenceWarning
from sklearn.utils.estimator_checks import parametrize_with_checks

from psrcore.srl import AutoEncoder, RoboticPriors
from psrcore.srl.autoencoder import _layer_sizes, _loss, _loss_and_gradient
from psrcore.srl.robotic_priors import _same_label_pairs


def _central_differences(function, x, step=1e-6):
    gradient = np.zeros_like(x)
    for index in range(len(x)):
        offset = np.zeros_like(x)
        offset[index] = step
        gradient[index] = (function(x + offset) - function(x - offset)) / (2 * step)
    return gradient


def _line_world(n_steps=400, seed=0):
    """A point on [0, 1] pushed left/right (actions 0/1), seen through a random 10-D projection."""
    rng = np.random.default_rng(seed)
    actions = rng.integers(0, 2, n_steps)
    steps = np.where(actions == 1, 0.05, -0.05) + rng.normal(0, 0.005, n_steps)
    position = np.zeros(n_steps)
    for t in range(1, n_steps):
        position[t] = np.clip(position[t - 1] + steps[t], 0.0, 1.0)
    observations = position[:, None] @ rng.normal(size=(1, 10)) + rng.normal(0, 0.02, (n_steps, 10))
    rewards = (position > 0.8).astype(float)
    return observations, actions, rewards, position


def test_autoencoder_gradient_matches_finite_differences():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(15, 4))
    sizes = _layer_sizes(4, (5, 3), 2)
    n_params = sum(n_in * n_out + n_out for n_in, n_out in zip(sizes[:-1], sizes[1:], strict=True))
    params = 0.5 * rng.normal(size=n_params)
    _, gradient = _loss_and_gradient(params, X, sizes, 2, 0.1)
    expected = _central_differences(lambda p: _loss_and_gradient(p, X, sizes, 2, 0.1)[0], params)
    np.testing.assert_allclose(gradient, expected, rtol=1e-5, atol=1e-8)


def test_autoencoder_loss_alone_is_the_loss_of_the_gradient_pass():
    # early stopping's validation loss skips back-propagation: the same value, bit for bit
    rng = np.random.default_rng(2)
    X = rng.normal(size=(30, 6))
    sizes = _layer_sizes(6, (5,), 2)
    n_params = sum(n_in * n_out + n_out for n_in, n_out in zip(sizes[:-1], sizes[1:], strict=True))
    params = 0.5 * rng.normal(size=n_params)
    original = X.copy()
    assert _loss(params, X, sizes, 1, 0.1) == _loss_and_gradient(params, X, sizes, 1, 0.1)[0]
    np.testing.assert_array_equal(X, original)  # the in-place steps never touch the inputs


def test_linear_autoencoder_reaches_the_pca_reconstruction():
    # Eckart-Young: no rank-2 linear map reconstructs better than the top-2 principal subspace
    rng = np.random.default_rng(1)
    X = rng.normal(size=(300, 2)) @ rng.normal(size=(2, 6)) * [1, 2, 3, 1, 1, 5]
    X = (X + rng.normal(0, 0.1, X.shape) - X.mean(axis=0)) / X.std(axis=0)
    encoder = AutoEncoder(n_components=2, hidden_layer_sizes=(), alpha=0.0, max_iter=2000)
    error = np.mean((encoder.fit(X).inverse_transform(encoder.transform(X)) - X) ** 2)
    pca = PCA(n_components=2).fit(X)
    pca_error = np.mean((pca.inverse_transform(pca.transform(X)) - X) ** 2)
    assert pca_error <= error <= 1.01 * pca_error
    assert encoder.transform(X).shape == (300, 2)


def test_autoencoder_errors():
    X = np.random.default_rng(2).normal(size=(20, 3))
    with pytest.raises(ValueError, match="n_components=0 must be >= 1"):
        AutoEncoder(n_components=0).fit(X)
    with pytest.raises(ValueError, match=r"hidden_layer_sizes\[1\]=0 must be >= 1"):
        AutoEncoder(hidden_layer_sizes=(3, 0)).fit(X)
    with pytest.raises(ValueError, match=r"tol=0.0 must be in \(0.0, inf\]"):
        AutoEncoder(tol=0.0).fit(X)
    with pytest.warns(ConvergenceWarning, match="max_iter=2"):
        fitted = AutoEncoder(max_iter=2).fit(X)
    with pytest.raises(ValueError, match=r"states must have shape \(n_samples, n_components=2\)"):
        fitted.inverse_transform(np.zeros((4, 3)))


def _problem(priors, observations, actions, rewards, starts):
    """The priors' objective on standardised observations, and its pair counts."""
    labels = priors._action_labels(actions, len(observations))
    Z = (observations - observations.mean(axis=0)) / observations.std(axis=0)
    return priors._make_problem(Z, labels, rewards, starts, np.random.default_rng(0))


def test_autoencoder_early_stopping_keeps_the_weights_of_the_best_validation_loss():
    X = _line_world(400, seed=1)[0]
    autoencoder = AutoEncoder(
        n_components=1, hidden_layer_sizes=(8,), max_iter=5000, early_stopping=True, random_state=0
    ).fit(X)
    assert autoencoder.converged_ and autoencoder.stop_reason_ in ("validation", "tolerance")
    assert autoencoder.n_iter_ < 5000
    # eq. 2's reconstruction loss of the kept weights on the held-out tail (the last 40 rows)
    tail = X[360:]
    decoded = autoencoder.inverse_transform(autoencoder.transform(tail))
    error = (decoded - tail) / autoencoder.scale_
    penalty = autoencoder.alpha * sum(np.sum(W**2) for W in autoencoder.coefs_)
    loss = (np.sum(error**2) + penalty) / (2 * len(tail))
    assert autoencoder.validation_loss_ == pytest.approx(loss, rel=1e-9)
    np.testing.assert_allclose(autoencoder.mean_, X[:360].mean(axis=0))  # fit rows only
    with pytest.warns(ConvergenceWarning, match="max_iter=3"):
        short = AutoEncoder(max_iter=3, early_stopping=True).fit(X)
    assert not short.converged_ and short.stop_reason_ == "max_iter"


def test_robotic_priors_early_stopping_on_held_out_transitions():
    observations, actions, rewards, _ = _line_world(400, seed=2)
    priors = RoboticPriors(n_components=1, max_iter=5000, early_stopping=True, random_state=0)
    priors.fit(observations, actions=actions, rewards=rewards)
    assert priors.converged_ and priors.stop_reason_ in ("validation", "tolerance")
    assert np.isfinite(priors.validation_loss_) and priors.n_iter_ < 5000
    plain = RoboticPriors(n_components=1, max_iter=5000, random_state=0)
    plain.fit(observations, actions=actions, rewards=rewards)
    assert plain.validation_loss_ is None and plain.stop_reason_ == "tolerance"
    with pytest.warns(ConvergenceWarning, match="max_iter=1"):
        short = RoboticPriors(max_iter=1).fit(observations, actions=actions)
    assert not short.converged_ and short.stop_reason_ == "max_iter"


def test_robotic_priors_gradient_matches_finite_differences():
    observations, actions, _, position = _line_world(60, seed=3)
    rewards = (position > np.median(position)).astype(float)
    starts = np.zeros(60, bool)
    starts[[0, 30]] = True
    priors = RoboticPriors(n_components=2, variation_weight=0.5, n_pairs=300, alpha=0.01)
    problem, counts = _problem(priors, observations, actions, rewards, starts)
    assert all(weight > 0 for weight in problem.weights.values())
    assert counts["causality"] > 0
    w = np.random.default_rng(4).normal(size=2 * 10) * 0.3
    _, gradient = problem.loss_and_gradient(w)
    expected = _central_differences(lambda v: problem.loss_and_gradient(v)[0], w)
    np.testing.assert_allclose(gradient, expected, rtol=1e-5, atol=1e-8)
    # the loss alone (early stopping's validation loss) is the same value, bit for bit
    assert problem.loss(w) == problem.loss_and_gradient(w)[0]
    values, grads = problem.terms(w.reshape(2, 10), gradients=False)
    assert grads is None and values == problem.terms(w.reshape(2, 10))[0]


def test_robotic_priors_losses_match_a_plain_reference():
    observations, actions, _, position = _line_world(40, seed=5)
    rewards = (position > np.median(position)).astype(float)
    starts = np.zeros(40, bool)
    starts[[0, 25]] = True
    priors = RoboticPriors(n_components=2, n_pairs=200)
    problem, counts = _problem(priors, observations, actions, rewards, starts)
    W = np.random.default_rng(6).normal(size=(2, 10)) * 0.2
    states = problem.X @ W.T
    begin = [t for t in range(39) if not starts[t + 1]]  # transitions t -> t+1 in an episode
    first, second = problem.A_i.indices, problem.A_j.indices  # the drawn pairs of transitions
    temporal = np.mean([np.sum((states[t + 1] - states[t]) ** 2) for t in begin])
    proportional, repeat, causal = [], [], []
    for i, j in zip(first, second, strict=True):
        t1, t2 = begin[i], begin[j]
        assert i != j and actions[t1 + 1] == actions[t2 + 1]
        change_1, change_2 = states[t1 + 1] - states[t1], states[t2 + 1] - states[t2]
        similarity = np.exp(-np.sum((states[t2] - states[t1]) ** 2))
        proportional.append((np.linalg.norm(change_2) - np.linalg.norm(change_1)) ** 2)
        repeat.append(similarity * np.sum((change_2 - change_1) ** 2))
        if rewards[t1 + 1] != rewards[t2 + 1]:
            causal.append(similarity)
    values = problem.terms(W)[0]
    assert len(first) == 200 and counts["causality"] == len(causal) > 0
    assert values["temporal"] == pytest.approx(temporal)
    assert values["proportionality"] == pytest.approx(np.mean(proportional), abs=1e-9)
    assert values["repeatability"] == pytest.approx(np.mean(repeat))
    assert values["causality"] == pytest.approx(np.mean(causal))
    assert problem.weights["variation"] == 0.0  # causality has pairs: no variation term


def test_same_label_pairs_are_distinct_members_of_one_group():
    labels = np.array([3, 1, 3, 2, 1, 3, 7])
    rows, partners = _same_label_pairs(labels, 500, np.random.default_rng(0))
    assert np.all(rows != partners) and np.all(labels[rows] == labels[partners])
    assert set(rows) == {0, 1, 2, 4, 5}  # 7 and 2 have no partner
    assert len(_same_label_pairs(np.arange(5), 10, np.random.default_rng(0))[0]) == 0


@pytest.mark.parametrize("with_rewards", [True, False])
def test_robotic_priors_recover_the_line_position(with_rewards):
    observations, actions, rewards, position = _line_world()
    priors = RoboticPriors(n_components=1, n_pairs=3000).fit(
        observations, actions=actions, rewards=rewards if with_rewards else None
    )
    states = priors.transform(observations)
    assert abs(np.corrcoef(states[:, 0], position)[0, 1]) > 0.95
    assert (priors.n_pairs_["causality"] > 0) == with_rewards
    assert (priors.n_pairs_["variation"] > 0) != with_rewards
    assert np.all(np.isfinite(list(priors.loss_terms_.values())))


@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")
def test_robotic_priors_without_actions_or_without_pairs():
    observations, _, _, _ = _line_world(50, seed=7)
    single = RoboticPriors(n_pairs=100, max_iter=50).fit(observations)
    assert single.n_pairs_ == {
        "transitions": 49,
        "same_action": 100,
        "causality": 0,
        "variation": 100,
    }
    with pytest.warns(UserWarning, match="no same-action pairs"):
        unique = RoboticPriors(n_pairs=100, max_iter=50).fit(observations, actions=np.arange(50))
    assert unique.n_pairs_["same_action"] == 0 and np.all(np.isfinite(unique.components_))
    starts = np.ones(50, bool)  # every row its own episode: no transitions at all
    with pytest.warns(UserWarning, match="no same-action pairs"):
        isolated = RoboticPriors(n_pairs=100, max_iter=50).fit(observations, episode_starts=starts)
    assert isolated.n_pairs_["transitions"] == 0 and np.all(np.isfinite(isolated.components_))


def test_robotic_priors_continuous_actions_by_kmeans():
    rng = np.random.default_rng(8)
    centres = 10.0 * rng.normal(size=(3, 7))
    truth = rng.integers(0, 3, 200)
    actions = centres[truth] + rng.normal(0, 0.1, (200, 7))
    priors = RoboticPriors(n_action_clusters=3, random_state=0)
    labels = priors._action_labels(actions, 200)
    assert len({(t, s) for t, s in zip(truth, labels, strict=True)}) == 3
    # exact comparison of continuous rows: every action unique
    assert len(np.unique(RoboticPriors()._action_labels(actions, 200))) == 200
    observations = rng.normal(size=(200, 5))
    fitted = priors.fit(observations, actions=actions)
    assert fitted.n_pairs_["same_action"] == 10000


def test_robotic_priors_errors():
    X = np.random.default_rng(9).normal(size=(20, 3))
    with pytest.raises(
        ValueError, match=r"actions must have shape \(20,\) or \(20, n_action_dims\)"
    ):
        RoboticPriors().fit(X, actions=np.zeros(19))
    with pytest.raises(ValueError, match="variation_weight='on' must be 'auto' or a float >= 0"):
        RoboticPriors(variation_weight="on").fit(X)
    with pytest.raises(ValueError, match=r"n_action_clusters=21 must be in \[1, 20\]"):
        RoboticPriors(n_action_clusters=21).fit(X, actions=np.zeros(20))
    with pytest.raises(ValueError, match="rewards must be finite"):
        RoboticPriors().fit(X, rewards=np.full(20, np.nan))
    with pytest.raises(ValueError, match=r"causality_weight=-1 must be in \[0.0, inf\]"):
        RoboticPriors(causality_weight=-1).fit(X)
    with pytest.raises(ValueError, match="1 sample"):
        RoboticPriors().fit(X[:1])


@parametrize_with_checks(
    [
        AutoEncoder(hidden_layer_sizes=(4,), max_iter=10),
        RoboticPriors(n_pairs=200, max_iter=10),
    ]
)
def test_sklearn_compatible(estimator, check):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        check(estimator)

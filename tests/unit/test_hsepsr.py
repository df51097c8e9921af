"""HSE-PSR (paper 001) against a Kalman filter, the dense exact model and its contract."""

import numpy as np
import pytest
from linear_gaussian import LinearGaussianSystem
from sklearn.base import clone

from psrcore._hsepsr_batched import conjugate_gradient_many, map_argmax
from psrcore._reference.dense_hsepsr import DenseHSEPSR
from psrcore.baselines import KernelRegression, NearestNeighbor
from psrcore.data import Trajectory
from psrcore.hsepsr import HSEPSR, _conjugate_gradient, positive_weights

BURN_IN = 50


@pytest.fixture(scope="module")
def system():
    # a persistent scalar state seen through noise: the history matters
    return LinearGaussianSystem(angle=0.0, noise=0.3, process=0.3)


@pytest.fixture(scope="module")
def held_out(system):
    test = system.sample(300, np.random.default_rng(5))
    return test, system.kalman_predictions(test)


def _mse(prediction, truth):
    return float(np.mean((prediction[BURN_IN:] - truth[BURN_IN:]) ** 2))


def test_one_step_predictions_approach_the_kalman_filter(system, held_out):
    test, kalman = held_out
    truth = test.observations
    gaps = []
    for n_steps in (1000, 4000):
        train = system.sample(n_steps, np.random.default_rng(1))
        model = HSEPSR(rank=300, ridge=1e-5).fit(train)
        expected, _ = model.filter_predict(test)
        gaps.append(_mse(expected, kalman))
    regression = KernelRegression().fit(train.actions, train.observations)
    kernel_regression = regression.predict(test.actions)
    nearest = NearestNeighbor().fit(train.actions, train.observations).predict(test.actions)
    best = _mse(kalman, truth)
    # kernel regression ignores the history: it misses nearly all the state
    assert _mse(kernel_regression, truth) > 5 * best
    assert _mse(expected, truth) < 0.2 * _mse(kernel_regression, truth)
    # the gap to the optimal predictor closes with data and is small at T = 4000
    assert gaps[1] < 0.6 * gaps[0]
    assert gaps[1] < 0.05 * _mse(kernel_regression, kalman)
    assert _mse(expected, truth) < best + 0.05 * (_mse(kernel_regression, truth) - best)
    map_prediction, _ = model.filter_predict(test, mode="map")
    assert _mse(map_prediction, truth) < 0.2 * _mse(nearest, truth)


def _small_problem(seed=0, n_steps=120):
    system = LinearGaussianSystem(angle=0.3, noise=0.2, process=0.2)
    return system.sample(n_steps, np.random.default_rng(seed)), system.sample(
        40, np.random.default_rng(seed + 1)
    )


@pytest.mark.parametrize(("test_length", "observation_ridge"), [(1, None), (2, None), (1, 1e-5)])
def test_full_rank_matches_the_dense_model(test_length, observation_ridge):
    train, test = _small_problem()
    params = {
        "ridge": 1e-3,
        "observation_ridge": observation_ridge,
        "test_length": test_length,
        "bandwidth": (1.0, 0.5),
    }
    low_rank = HSEPSR(rank=500, tol=0.0, **params).fit(train)
    dense = DenseHSEPSR(**params).fit(train)
    assert low_rank.rank_ == low_rank.n_samples_ == len(train) - test_length
    np.testing.assert_array_equal(low_rank.cluster_sizes_, 1.0)
    for mode in ("expected", "map"):
        fast, state = low_rank.filter_predict(test, mode=mode)
        slow, alpha = dense.filter_predict(test, mode=mode)
        np.testing.assert_allclose(fast, slow, atol=1e-6)
        # clusters are in pivot order, dense weights in sample order
        order = low_rank._cluster_mean.indices
        np.testing.assert_allclose(state, alpha[order], atol=1e-6)
        np.testing.assert_allclose(
            low_rank.predict_sequence(state, test.actions[:10], mode=mode),
            dense.predict_sequence(alpha, test.actions[:10], mode=mode),
            atol=1e-6,
        )


def test_low_rank_stays_close_to_the_dense_model():
    train, test = _small_problem(n_steps=400)
    dense, _ = DenseHSEPSR(ridge=1e-3).fit(train).filter_predict(test)
    centred = np.linalg.norm(dense - dense.mean())
    differences = []
    for rank in (10, 30, 100):
        low_rank, _ = HSEPSR(rank=rank, ridge=1e-3).fit(train).filter_predict(test)
        differences.append(np.linalg.norm(low_rank - dense) / centred)
    assert differences[2] < differences[1] < differences[0] and differences[2] < 0.2


@pytest.fixture(scope="module")
def fitted():
    train, test = _small_problem(n_steps=300)
    return HSEPSR(rank=60, ridge=1e-3).fit(train), train, test


def test_observation_ridge_enters_only_the_kernel_bayes_rule():
    train, test = _small_problem(n_steps=300)
    shared = HSEPSR(rank=60, ridge=1e-3).fit(train)
    same = HSEPSR(rank=60, ridge=1e-3, observation_ridge=1e-3).fit(train)
    sharp = HSEPSR(rank=60, ridge=1e-3, observation_ridge=1e-6).fit(train)
    np.testing.assert_array_equal(shared.filter(test), same.filter(test))
    # eqs. 18-19 alone (actions only, from the stationary state) do not see it
    start = shared.initial_state()
    np.testing.assert_array_equal(
        shared.predict_sequence(start, test.actions), sharp.predict_sequence(start, test.actions)
    )

    # eq. 20 does: a smaller lambda concentrates the filtered states
    def entropy(states):
        return -(states * np.log(np.where(states > 0, states, 1.0))).sum(axis=1).mean()

    assert entropy(sharp.filter(test)) < entropy(shared.filter(test))


def test_states_are_probability_vectors_and_map_is_a_training_observation(fitted):
    model, train, test = fitted
    state = model.initial_state()
    np.testing.assert_allclose(state, model.cluster_sizes_ / model.n_samples_)  # eq. 17
    for action, observation in zip(test.actions[:20], test.observations[:20], strict=True):
        o_map = model.predict(state, action, mode="map")
        assert any(np.array_equal(o_map, o) for o in train.observations)
        state = model.update(state, action, observation)
        assert state.min() >= 0 and state.sum() == pytest.approx(1.0)
    expected = model.predict(state, test.actions[20])
    assert train.observations.min() <= expected[0] <= train.observations.max()


def test_predict_sequence_uses_actions_only(fitted):
    model, _, test = fitted
    state = model.filter_predict(Trajectory(test.actions[:20], test.observations[:20]))[1]
    sequence = model.predict_sequence(state, test.actions[20:30])
    assert sequence.shape == (10, 1)
    np.testing.assert_allclose(sequence[0], model.predict(state, test.actions[20]))
    # without observations the prediction relaxes to the action-only one (eq. 17 state)
    far = model.predict_sequence(state, np.repeat(test.actions[20:21], 200, axis=0))
    assert np.isfinite(far).all()
    assert abs(far[-1, 0] - far[-2, 0]) < abs(far[1, 0] - far[0, 0]) + 1e-9


def test_vanishing_weights_fall_back_instead_of_nan(fitted):
    model, _, test = fitted
    state = model.update(model.initial_state(), test.actions[0], test.observations[0])
    conditioned = model.propagate(state, test.actions[1])
    # an action unlike any training action: every kernel weight underflows to 0
    extended = positive_weights(model._transition @ state, model.initial_state_)  # eq. 18
    np.testing.assert_allclose(model.propagate(state, np.array([1e6])), extended)
    assert np.isfinite(model.predict(state, np.array([1e6]))).all()
    # an observation unlike any training one leaves the action-conditioned state
    np.testing.assert_allclose(model.update(state, test.actions[1], np.array([1e6])), conditioned)
    # weights with no positive mass are replaced by the stationary state
    negative = -model.initial_state()
    assert np.isfinite(model.predict(negative, test.actions[1])).all()


def test_discrete_actions_are_one_hot_encoded():
    rng = np.random.default_rng(0)
    actions = rng.integers(3, size=400)
    observations = (actions[:, None] * 1.0 + rng.normal(0, 0.1, (400, 1))).cumsum(axis=0) % 5
    model = HSEPSR(rank=40).fit(Trajectory(actions, observations))
    state = model.initial_state()
    assert model.predict(state, 2).shape == (1,)
    with pytest.raises(ValueError, match=r"action=3 must be in \[0, 3\)"):
        model.predict(state, 3)
    with pytest.raises(TypeError, match="must be an integer index"):
        model.predict(state, 1.5)


def test_reproducible_and_clonable(fitted):
    model, train, test = fitted
    again = clone(model).fit(train)
    np.testing.assert_array_equal(again.filter_predict(test)[0], model.filter_predict(test)[0])
    assert clone(model).get_params() == model.get_params()


@pytest.mark.parametrize(
    ("params", "error", "match"),
    [
        ({"rank": 0}, ValueError, "rank=0 must be >= 1"),
        ({"rank": "big"}, TypeError, "rank='big' must be an integer"),
        ({"ridge": -1.0}, ValueError, "ridge=-1.0 must be > 0"),
        ({"observation_ridge": 0.0}, ValueError, "observation_ridge=0.0 must be > 0"),
        ({"observation_ridge": "small"}, TypeError, "observation_ridge='small' must be a"),
        ({"bandwidth": "mean"}, ValueError, "'mean' must be 'median'"),
        ({"bandwidth": (1.0, 2.0, 3.0)}, ValueError, "must be 'median', a number or a pair"),
        ({"bandwidth": -2.0}, ValueError, "bandwidth=-2.0 must be > 0"),
        ({"test_length": 0}, ValueError, "test_length=0 must be >= 1"),
        ({"test_length": 500}, ValueError, "test_length=500 leaves fewer than 2"),
        ({"tol": 2.0}, ValueError, r"tol=2.0 must be in \[0, 1\)"),
        ({"block_size": 0}, ValueError, "block_size=0 must be >= 1"),
    ],
)
def test_invalid_parameters(params, error, match):
    train, _ = _small_problem()
    with pytest.raises(error, match=match):
        HSEPSR(**params).fit(train)


def test_invalid_inputs(fitted):
    model, _, test = fitted
    state = model.initial_state()
    with pytest.raises(ValueError, match="mode='mean' must be one of"):
        model.predict(state, test.actions[0], mode="mean")
    with pytest.raises(ValueError, match=r"state must be a finite vector of shape \(60,\)"):
        model.update(state[:5], test.actions[0], test.observations[0])
    with pytest.raises(ValueError, match=r"action must be a finite vector of shape \(1,\)"):
        model.predict(state, np.zeros(3))
    with pytest.raises(ValueError, match=r"observation must be a finite vector"):
        model.update(state, test.actions[0], np.array([np.nan]))
    with pytest.raises(TypeError, match="continuous observations"):
        HSEPSR().fit(Trajectory([0, 1, 0, 1], [1, 0, 1, 0]))
    with pytest.raises(Exception, match="not fitted"):
        HSEPSR().initial_state()


def test_filter_states_are_the_updates_and_end_where_filter_predict_ends():
    train, test = _small_problem()
    model = HSEPSR(rank=40, ridge=1e-3, bandwidth=(1.0, 0.5)).fit(train)
    states = model.filter(test)
    assert states.shape == (len(test), model.rank_)
    state = model.initial_state()
    for step in range(3):
        state = model.update(state, test.actions[step], test.observations[step])
        np.testing.assert_allclose(states[step], state)
    _, last = model.filter_predict(test)
    np.testing.assert_allclose(states[-1], last)
    np.testing.assert_allclose(states.sum(axis=1), 1.0)  # probability vectors over clusters


# ------------------------------------------------------------------ batched evaluation
PIXELS = np.linspace(-3.0, 3.0, 16)
BOTH_MODES = {"expected": {"mode": "expected"}, "map": {"mode": "map"}}


def _blob_images(trajectory, rng):
    """The scalar observation seen as a blob on 16 noisy pixels (a tiny depth image)."""
    blobs = np.exp(-((PIXELS - trajectory.observations) ** 2))
    return Trajectory(trajectory.actions, blobs + 0.02 * rng.normal(size=blobs.shape))


@pytest.fixture(scope="module", params=[4, 1000])
def images(request):
    """An HSE-PSR of blob images whose batched MAP search keeps ``request.param`` columns."""
    system = LinearGaussianSystem(angle=0.3, noise=0.2, process=0.2)
    rng = np.random.default_rng(0)
    train = _blob_images(system.sample(800, rng), rng)
    tests = [_blob_images(system.sample(n, rng), rng) for n in (25, 9, 40, 40)]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr("psrcore.hsepsr._MAP_HEAD", request.param)
        model = HSEPSR(rank=80, ridge=1e-3, observation_ridge=1e-5).fit(train)
    return model, tests


def _map_scores(model, priors):
    """Float64 scores of every training frame under each prior, from the per-step matrix."""
    return np.asarray(priors) @ model._map_scores.astype(np.float64)


def _check_map(model, priors, frames, reference):
    """The batched MAP frame is the reference's, or scores within 1e-5 of it (float32)."""
    scores = _map_scores(model, priors)
    rows = np.arange(len(priors))
    gap = scores[rows, reference] - scores[rows, frames]
    assert np.all(np.abs(gap) <= 1e-5 * np.abs(scores).max(axis=1))
    assert np.mean(frames == reference) >= 0.9


def _frame_indices(model, observations):
    """Index of each MAP prediction among the training samples' observations."""
    candidates = model._map_observations[model._map_rows].astype(np.float64)
    matches = np.all(observations[:, None, :] == candidates[None], axis=2)
    assert matches.any(axis=1).all()  # every MAP prediction is a training frame
    return matches.argmax(axis=1)


def test_batched_filter_and_predictions_match_the_per_start_loop(images):
    """filter_predictors_many against a per-step loop of propagate, predict, condition.

    The bounds of its docstring: states within 1e-9, expected predictions within 1e-6 of
    their scale, MAP frames equal or within float32 round-off of the loop's score.
    """
    model, tests = images
    starts = np.array(
        [model.filter(Trajectory(t.actions[:5], t.observations[:5]))[-1] for t in tests]
    )
    predictions, ends = model.filter_predictors_many(tests, BOTH_MODES, states=starts)
    for i, test in enumerate(tests):
        state, priors, expected, maps = starts[i], [], [], []
        for action, observation in zip(test.actions, test.observations, strict=True):
            prior = model.propagate(state, action)
            priors.append(prior)
            expected.append(model.predict_from_prior(prior, mode="expected"))
            maps.append(model.predict_from_prior(prior, mode="map"))
            state = model.condition(prior, observation)
        np.testing.assert_allclose(ends[i], state, rtol=0, atol=1e-9)
        scale = np.abs(expected).max()
        np.testing.assert_allclose(predictions["expected"][i], expected, rtol=0, atol=1e-6 * scale)
        _check_map(
            model,
            priors,
            _frame_indices(model, predictions["map"][i]),
            _frame_indices(model, np.array(maps)),
        )


def test_batched_map_is_the_argmax_over_every_training_frame(images):
    model, _ = images
    rng = np.random.default_rng(3)
    # sparse probability vectors over the clusters, as eq. 19 leaves them
    priors = rng.dirichlet(np.full(model.rank_, 0.3), size=60)
    priors[rng.random(priors.shape) < 0.6] = 0.0
    priors /= priors.sum(axis=1, keepdims=True)
    frames = _frame_indices(model, model._predict_many(priors, mode="map"))
    _check_map(model, priors, frames, np.argmax(_map_scores(model, priors), axis=1))
    with pytest.raises(ValueError, match="mode='median' must be one of"):
        model._predict_many(priors, mode="median")


def test_batched_long_range_predictions_match_the_loop(images):
    model, tests = images
    starts = model.filter_predictors_many(tests, {})[1]
    long_range = model.predict_sequence_many(starts, [t.actions for t in tests], BOTH_MODES)
    for i, test in enumerate(tests):
        for name, options in BOTH_MODES.items():
            single = model.predict_sequence(starts[i], test.actions, **options)
            assert long_range[name][i].shape == single.shape
            if name == "expected":
                np.testing.assert_allclose(long_range[name][i], single, rtol=0, atol=1e-9)
            else:  # MAP frames: equal but for float32 near-ties
                assert np.mean(np.all(long_range[name][i] == single, axis=1)) >= 0.9


def test_batched_conjugate_gradient_solves_each_row_as_the_single_solve():
    rng = np.random.default_rng(2)
    basis = rng.normal(size=(12, 12))
    gram, mu = basis @ basis.T / 12, 0.05
    roots = rng.random((5, 12))
    roots[rng.random(roots.shape) < 0.4] = 0.0  # supports, as eq. 20 has them
    rhs = roots * rng.normal(size=roots.shape)

    def matmat(vectors, rows):
        return roots[rows] * ((roots[rows] * vectors) @ gram) + mu * vectors

    solutions = conjugate_gradient_many(matmat, rhs, np.full(5, 12))
    for root, row, solution in zip(roots, rhs, solutions, strict=True):
        system = root[:, None] * gram * root[None] + mu * np.eye(12)
        np.testing.assert_allclose(solution, np.linalg.solve(system, row), atol=1e-9)
        single = _conjugate_gradient(lambda v, root=root: root * (gram @ (root * v)) + mu * v, row)
        np.testing.assert_allclose(solution, single, rtol=1e-10, atol=1e-12)
    # an iteration cap of 0 leaves the start (zero); of 1, one steepest-descent step
    capped = conjugate_gradient_many(matmat, rhs, np.array([0, 1, 12, 12, 12]))
    np.testing.assert_array_equal(capped[0], 0.0)
    step = rhs[1] @ rhs[1] / (rhs[1] @ matmat(rhs[1:2], [1])[0])
    np.testing.assert_allclose(capped[1], step * rhs[1], rtol=1e-12)


@pytest.mark.parametrize("head", [1, 6, 20])
@pytest.mark.parametrize("max_candidates", [0, 5, 300])
def test_map_argmax_is_the_argmax_of_every_frame_score(head, max_candidates):
    """Pruned rescoring (few candidates), the full product (many) or a mix of the two."""
    rng = np.random.default_rng(head)
    # a factor whose columns carry less and less (pivoted Cholesky), rows of norm <= 1
    factor = rng.normal(size=(300, 20)) * 0.7 ** np.arange(20)
    factor /= np.maximum(np.linalg.norm(factor, axis=1, keepdims=True), 1.0)
    factor = factor.astype(np.float32)
    u = rng.normal(size=(40, 20)) * 0.7 ** np.arange(20)
    best = map_argmax(
        u,
        np.ascontiguousarray(factor[:, :head].T),
        np.linalg.norm(factor[:, head:].astype(np.float64), axis=1),
        factor,
        max_candidates,
    )
    scores = u @ factor.T.astype(np.float64)
    rows = np.arange(len(u))
    gap = scores[rows, np.argmax(scores, axis=1)] - scores[rows, best]
    assert np.all(gap <= 1e-5 * np.abs(scores).max(axis=1))
    if max_candidates == 300:  # every row rescored exactly: the float64 argmax itself
        np.testing.assert_array_equal(best, np.argmax(scores, axis=1))

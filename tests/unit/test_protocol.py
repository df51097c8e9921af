"""The model protocol (psrcore.base): every model, typed failures, restarts and batching."""

import numpy as np
import pytest
from linear_gaussian import LinearGaussianSystem
from pomdp import RandomPOMDP

from psrcore.base import SequenceModel
from psrcore.baselines import KernelRegression, NearestNeighbor
from psrcore.data import Trajectory
from psrcore.exceptions import InvalidStateError, UnseenActionError, UnseenObservationError
from psrcore.hsepsr import HSEPSR
from psrcore.ngram import MarkovPredictor
from psrcore.tpsr import TPSR


def _pomdp_data():
    pomdp = RandomPOMDP(seed=0)
    train = pomdp.sample(4000, np.random.default_rng(1))
    tests = [pomdp.sample(n, np.random.default_rng(n)) for n in (30, 17, 45)]
    return train, tests


def _gaussian_data():
    system = LinearGaussianSystem(angle=0.3, noise=0.2, process=0.2)
    train = system.sample(300, np.random.default_rng(0))
    tests = [system.sample(n, np.random.default_rng(n)) for n in (20, 9, 33)]
    return train, tests


MODELS = {
    "tpsr": (
        lambda: TPSR(rank=3, window=2, n_centers=40, obs_kernel="delta", features="rbf"),
        _pomdp_data,
    ),
    "hsepsr": (lambda: HSEPSR(rank=40, ridge=1e-3), _gaussian_data),
    "kernel_regression": (KernelRegression, _gaussian_data),
    "nn": (NearestNeighbor, _pomdp_data),
    "ngram": (lambda: MarkovPredictor(order=2), _pomdp_data),
}


@pytest.fixture(scope="module", params=sorted(MODELS))
def fitted(request):
    make, data = MODELS[request.param]
    train, tests = data()
    return make().fit(train), tests


def test_exceptions_are_value_errors():
    for error in (InvalidStateError, UnseenActionError, UnseenObservationError):
        assert issubclass(error, ValueError)


def test_every_model_implements_the_protocol(fitted):
    model, tests = fitted
    assert isinstance(model, SequenceModel)
    test = tests[0]
    state = model.initial_state()
    action, observation = test.actions[0], test.observations[0]
    prior = model.propagate(state, action)
    np.testing.assert_array_equal(model.predict_from_prior(prior), model.predict(state, action))
    np.testing.assert_array_equal(
        model.condition(prior, observation), model.update(state, action, observation)
    )
    # filter is the update loop; filter_predict's row t predicts from the state before t
    states = model.filter(test)
    predictions, last = model.filter_predict(test)
    assert len(states) == len(predictions) == len(test)
    before = state
    for t in range(len(test)):
        np.testing.assert_allclose(predictions[t], model.predict(before, test.actions[t]))
        before = model.update(before, test.actions[t], test.observations[t])
        np.testing.assert_allclose(states[t], before)
    np.testing.assert_allclose(last, before)
    long_range = model.predict_sequence(state, test.actions[:5])
    assert long_range.shape == (5, predictions.shape[1]) and np.isfinite(long_range).all()
    with pytest.raises(ValueError, match="on_invalid='skip' must be one of"):
        model.filter(test, on_invalid="skip")


def test_filter_many_equals_filter_per_sequence(fitted):
    model, tests = fitted  # sequences of unequal length
    states, restarts = model.filter_many(tests, on_invalid="restart", return_restarts=True)
    assert [len(s) for s in states] == [len(t) for t in tests]
    for test, batched, flags in zip(tests, states, restarts, strict=True):
        single, single_flags = model.filter(test, on_invalid="restart", return_restarts=True)
        np.testing.assert_allclose(batched, single, rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(flags, single_flags)


def test_batched_forms_equal_the_per_sequence_loops(fitted):
    model, tests = fitted  # sequences of unequal length, each from its own start state
    heads = [Trajectory(t.actions[:3], t.observations[:3]) for t in tests]
    starts = np.array([model.filter(head)[-1] for head in heads])
    predictors = {"first": {}, "second": {}}
    predictions, ends = model.filter_predictors_many(tests, predictors, states=starts)
    long_range = model.predict_sequence_many(ends, [t.actions for t in tests], predictors)
    for i, test in enumerate(tests):
        single, end = model.filter_predictors(test, predictors, state=starts[i])
        np.testing.assert_allclose(ends[i], end, rtol=1e-9, atol=1e-12)
        for name in predictors:
            np.testing.assert_allclose(predictions[name][i], single[name], rtol=1e-9, atol=1e-12)
            np.testing.assert_allclose(
                long_range[name][i],
                model.predict_sequence(end, test.actions),
                rtol=1e-9,
                atol=1e-12,
            )
    _, visited, restarts = model.filter_predictors_many(
        tests, predictors, states=starts, return_states=True, return_restarts=True
    )
    for i, test in enumerate(tests):
        np.testing.assert_allclose(
            visited[i], model.filter(test, state=starts[i]), rtol=1e-9, atol=1e-12
        )
        np.testing.assert_array_equal(restarts[i], np.zeros(len(test), dtype=bool))
    with pytest.raises(InvalidStateError, match=r"states must have shape \(n_sequences=3"):
        model.filter_predictors_many(tests, predictors, states=starts[:2])


def _hand_tpsr():
    """A rank-1 TPSR built by hand: observation 1 makes the normaliser negative.

    b_star = b_inf = [1]; action 0 scales b by 0.5 on observation 0 and by -0.5 on
    observation 1 (delta kernel); action 1 was never seen in training.
    """
    model = TPSR(rank=1, obs_kernel="delta")
    model.rank_, model.n_actions_ = 1, 2
    model.b_star_, model.b_inf_ = np.array([1.0]), np.array([1.0])
    model.B_ao_ = np.zeros((2, 2, 1, 1))
    model.B_ao_[0, :, 0, 0] = [0.5, -0.5]
    model.action_counts_ = np.array([10, 0])
    model.observation_centers_ = np.array([0, 1])
    model.discrete_, model.n_observation_symbols_ = True, 2
    return model


def test_restarts_are_counted_where_the_normaliser_fails():
    model = _hand_tpsr()
    trajectory = Trajectory([0, 0, 0, 1, 0, 0], [0, 1, 0, 0, 1, 1])
    with pytest.raises(InvalidStateError, match="normaliser b_inf @ b = -0.5 must be > 0"):
        model.filter(trajectory)
    with pytest.raises(UnseenActionError, match="action 1 was never seen in training"):
        model.update(model.initial_state(), 1, 0)
    states, restarted = model.filter(trajectory, on_invalid="restart", return_restarts=True)
    # observation 1 under action 0 and the unseen action 1 restart; the state stays b_star
    np.testing.assert_array_equal(restarted, [False, True, False, True, True, True])
    np.testing.assert_array_equal(states, np.ones((6, 1)))
    [batched], [flags] = model.filter_many([trajectory], on_invalid="restart", return_restarts=True)
    np.testing.assert_array_equal(flags, restarted)
    np.testing.assert_array_equal(batched, states)
    state, was_restarted = model.update(
        np.array([1.0]), 0, 1, on_invalid="restart", return_restart=True
    )
    assert was_restarted and state == pytest.approx([1.0])
    # a restart cannot mend an observation no centre carries: that still raises
    with pytest.raises(UnseenObservationError, match="zero kernel weight"):
        model.update(np.array([1.0]), 0, 7, on_invalid="restart")
    # the prediction of a step whose action is unseen is NaN
    predictions, _, flags = model.filter_predict(
        trajectory, on_invalid="restart", return_restarts=True
    )
    assert np.isnan(predictions[3]).all() and np.isfinite(predictions[[0, 1, 2]]).all()
    np.testing.assert_array_equal(flags, restarted)
    # batched: the same restarts, NaN rows and kept predictions (the normaliser's restart)
    many, visited, [many_flags] = model.filter_predictors_many(
        [trajectory], {"p": {}}, on_invalid="restart", return_restarts=True, return_states=True
    )
    np.testing.assert_array_equal(many["p"][0], predictions)  # NaN == NaN here
    np.testing.assert_array_equal(visited[0], states)
    np.testing.assert_array_equal(many_flags, restarted)
    with pytest.raises(InvalidStateError, match="normaliser b_inf @ b = -0.5 must be > 0"):
        model.filter_predictors_many([trajectory], {"p": {}})
    with pytest.raises(UnseenActionError, match="action 1 was never seen in training"):
        model.filter_predictors_many([Trajectory([1], [0])], {"p": {}})


def test_invalid_states_are_typed(fitted):
    model, tests = fitted
    state = model.initial_state()
    with pytest.raises(InvalidStateError, match="state must be"):
        model.update(np.full(len(state) + 1, np.nan), tests[0].actions[0], tests[0].observations[0])


def test_hsepsr_propagate_then_condition_is_the_update():
    train, tests = _gaussian_data()
    model = HSEPSR(rank=40, ridge=1e-3).fit(train)
    state = model.initial_state()
    for action, observation in zip(tests[0].actions, tests[0].observations, strict=True):
        prior = model.propagate(state, action)  # eqs. 18-19
        for mode in ("expected", "map"):
            np.testing.assert_array_equal(
                model.predict_from_prior(prior, mode=mode),
                model.predict(state, action, mode=mode),
            )
        updated = model.condition(prior, observation)  # eq. 20
        np.testing.assert_array_equal(updated, model.update(state, action, observation))
        state = updated


def test_hsepsr_unseen_discrete_action_restarts():
    rng = np.random.default_rng(0)
    actions = rng.integers(3, size=200)
    observations = rng.normal(size=(200, 1)) + actions[:, None]
    model = HSEPSR(rank=20).fit(Trajectory(actions, observations))
    test = Trajectory([0, 1, 3, 0], observations[:4])
    with pytest.raises(UnseenActionError, match=r"action=3 must be in \[0, 3\)"):
        model.filter(test)
    states, restarted = model.filter(test, on_invalid="restart", return_restarts=True)
    np.testing.assert_array_equal(restarted, [False, False, True, False])
    np.testing.assert_array_equal(states[2], model.initial_state())
    [batched], [flags] = model.filter_many([test], on_invalid="restart", return_restarts=True)
    np.testing.assert_allclose(batched, states, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(flags, restarted)
    # the batched filter + predict restarts the same step, with a NaN prediction there
    predictions, _, flags = model.filter_predictors(
        test, {"map": {"mode": "map"}}, on_invalid="restart", return_restarts=True
    )
    many, ends, [many_flags] = model.filter_predictors_many(
        [test], {"map": {"mode": "map"}}, on_invalid="restart", return_restarts=True
    )
    np.testing.assert_array_equal(many["map"][0], predictions["map"])  # NaN == NaN here
    np.testing.assert_array_equal(many_flags, flags)
    np.testing.assert_allclose(ends[0], states[-1], rtol=1e-9, atol=1e-12)
    with pytest.raises(UnseenActionError, match=r"action=3 must be in \[0, 3\)"):
        model.filter_predictors_many([test], {"map": {"mode": "map"}})


def test_baselines_fit_trajectories_with_one_hot_actions():
    train, tests = _pomdp_data()
    one_hot = np.eye(2)[train.actions]
    from_pairs = KernelRegression().fit(one_hot, train.observations)
    from_trajectories = KernelRegression().fit([train])
    assert from_trajectories.n_actions_ == 2 and from_pairs.n_actions_ is None
    np.testing.assert_array_equal(
        from_trajectories.predict(from_trajectories.initial_state(), 1),
        np.atleast_1d(from_pairs.predict(np.eye(2)[[1]])),
    )
    predictions, state = from_trajectories.filter_predict(tests[0])
    assert state.shape == (0,)
    np.testing.assert_array_equal(
        predictions[:, 0], from_pairs.predict(np.eye(2)[tests[0].actions])
    )
    with pytest.raises(UnseenActionError, match=r"action=2 must be in \[0, 2\)"):
        from_trajectories.update(state, 2, 0)

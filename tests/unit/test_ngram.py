"""The k-order Markov predictor (psrcore.ngram) against hand counts, bincount and sources."""

import itertools

import numpy as np
import pytest
from sklearn.base import clone

from psrcore.base import SequenceModel
from psrcore.data import Trajectory
from psrcore.exceptions import InvalidStateError, UnseenActionError, UnseenObservationError
from psrcore.ngram import MarkovPredictor

# 8 steps, 2 actions, 2 observations
HAND = Trajectory([0, 1, 0, 0, 1, 1, 0, 1], [1, 0, 0, 1, 1, 0, 1, 1])


def _state(*pairs, order):
    """The state [filled, a_1, o_1, ..., a_k, o_k] of the given pairs, right-aligned."""
    flat = [value for pair in pairs for value in pair]
    return np.array([len(pairs), *[0] * (2 * order - len(flat)), *flat], dtype=float)


def test_order_one_hand_computed():
    # order 1, steps t = 1..7 as (a_{t-1}, o_{t-1}) a_t -> o_t:
    #   (0,1) 1->0   (1,0) 0->0   (0,0) 0->1   (0,1) 1->1   (1,1) 1->0   (1,0) 0->1   (0,1) 1->1
    # so N((0,1), a=1) = 3 with o=1 twice; N((1,0), a=0) = 2, one of each; N((0,0), a=0) = 1, o=1.
    # order 0 (every step): a=0 at t=0,2,3,6 -> o = 1,0,1,1; a=1 at t=1,4,5,7 -> o = 0,1,0,1
    model = MarkovPredictor(order=1, smoothing=0.5).fit(HAND)
    assert (model.n_actions_, model.n_observations_) == (2, 2)

    def p_one(state, action):
        return model.observation_distribution(state, action)[1]

    assert p_one(_state((0, 1), order=1), 1) == pytest.approx((2 + 0.5) / (3 + 1))
    assert p_one(_state((1, 0), order=1), 0) == pytest.approx((1 + 0.5) / (2 + 1))
    assert p_one(_state((0, 0), order=1), 0) == pytest.approx((1 + 0.5) / (1 + 1))
    # the start of a trajectory (no pair yet) predicts from the order-0 counts
    assert p_one(model.initial_state(), 0) == pytest.approx((3 + 0.5) / (4 + 1))
    assert p_one(model.initial_state(), 1) == pytest.approx((2 + 0.5) / (4 + 1))
    # (1,1) never preceded action 0: back off to order 0, or the uniform without backoff
    assert p_one(_state((1, 1), order=1), 0) == pytest.approx(3.5 / 5)
    assert p_one(_state((0, 1), order=1), 0) == pytest.approx(3.5 / 5)  # t=0 has no pair
    plain = MarkovPredictor(order=1, backoff=False).fit(HAND)
    assert plain.observation_distribution(_state((1, 1), order=1), 0)[1] == 0.5
    predictions, last = model.filter_predict(HAND)
    np.testing.assert_allclose(predictions[:3, 1], [3.5 / 5, 2.5 / 4, 1.5 / 3])
    np.testing.assert_allclose(predictions.sum(axis=1), 1.0)
    np.testing.assert_array_equal(last, [1, 1, 1])  # one pair: the last (a, o) = (1, 1)


def test_the_order_j_counts_hold_every_step_with_j_pairs_before_it():
    trajectories = [HAND, Trajectory([1, 0, 1], [0, 0, 1]), Trajectory([0], [1])]
    model = MarkovPredictor(order=3).fit(trajectories)
    for j, counts in enumerate(model.context_counts_):  # steps t >= j of each trajectory
        assert counts.sum() == sum(max(len(t) - j, 0) for t in trajectories)
        assert (counts.sum(axis=1) > 0).all()
        assert (np.diff(model.context_keys_[j]) > 0).all()  # sorted, for searchsorted
    # order 1: (a_{t-1}, o_{t-1}) = (1, 0) preceded action 0 three times, o = 0, 1 (HAND), 0
    key = (1 * 2 + 0) * 2 + 0  # the pair code a * n_observations + o, then the action
    row = np.searchsorted(model.context_keys_[1], key)
    np.testing.assert_array_equal(model.context_counts_[1][row], [2, 1])


def test_order_zero_is_the_smoothed_action_conditional_frequency():
    rng = np.random.default_rng(0)
    actions, observations = rng.integers(3, size=500), rng.integers(4, size=500)
    trajectory = Trajectory(actions, observations)
    model = MarkovPredictor(order=0, smoothing=0.3).fit(trajectory)
    counts = np.bincount(actions * 4 + observations, minlength=12).reshape(3, 4)
    expected = (counts + 0.3) / (counts.sum(axis=1, keepdims=True) + 0.3 * 4)
    for action in range(3):
        np.testing.assert_allclose(model.observation_distribution([0.0], action), expected[action])
    np.testing.assert_allclose(model.filter_predict(trajectory)[0], expected[actions])


def _sample_order_one_source(n_steps, seed):
    """An order-1 source: P(o_t | o_{t-1}, a_t) = table[o_{t-1}, a_t] (2 actions, 3 symbols).

    Symbol ``(o_{t-1} + a_t) % 3`` has probability 0.7, the others 0.15 (and o_{-1} = 0).
    """
    table = np.full((3, 2, 3), 0.15)
    for previous, action in itertools.product(range(3), range(2)):
        table[previous, action, (previous + action) % 3] = 0.7
    rng = np.random.default_rng(seed)
    cumulative = np.cumsum(table, axis=-1).tolist()
    actions, uniforms = rng.integers(2, size=n_steps), rng.random(n_steps)
    observations, previous = np.empty(n_steps, dtype=int), 0
    for t, (action, u) in enumerate(zip(actions.tolist(), uniforms.tolist(), strict=True)):
        previous = observations[t] = min(sum(u > c for c in cumulative[previous][action]), 2)
    return Trajectory(actions, observations), table


def test_exact_in_the_limit_on_an_order_one_source():
    train, table = _sample_order_one_source(100_000, seed=3)
    test, _ = _sample_order_one_source(2_000, seed=4)
    truth = table[np.r_[0, test.observations[:-1]], test.actions]  # the first o_{-1} is 0
    models = {order: MarkovPredictor(order=order).fit(train) for order in (0, 1, 2)}

    def worst(order):
        """Largest |P_model - P_true| over every full context (the source ignores a_{t-1})."""
        error = 0.0
        for past in itertools.product(range(2), range(3), repeat=max(order, 1)):
            pairs = list(zip(past[0::2], past[1::2], strict=True))[-order:] if order else []
            for action in range(2):
                predicted = models[order].observation_distribution(
                    _state(*pairs, order=order), action
                )
                error = max(error, np.abs(predicted - table[past[-1], action]).max())
        return error

    def mean_error(order):
        """Mean |P_model - P_true| along a held-out sequence (its first step has no o_{-1})."""
        return np.abs(models[order].filter_predict(test)[0] - truth)[1:].mean()

    assert worst(1) < 0.02 and mean_error(1) < 0.01
    assert worst(2) < 0.07 and mean_error(2) < 0.02  # 6x the contexts: more sampling noise
    assert worst(0) > 0.3 and mean_error(0) > 0.2  # the memoryless frequency cannot see o_{t-1}


def test_backoff_uses_the_longest_seen_suffix():
    # order 2 on HAND: ((1,1),(0,1)) never preceded action 1, but (0,1) did (3 times, o=1
    # twice: 2.5 / 4); ((0,0),(0,1)) preceded action 1 once (t=4, o=1: 1.5 / 2)
    model = MarkovPredictor(order=2).fit(HAND)
    assert model.observation_distribution(_state((1, 1), (0, 1), order=2), 1)[1] == 2.5 / 4
    assert model.observation_distribution(_state((0, 0), (0, 1), order=2), 1)[1] == 1.5 / 2
    # ((0,1),(1,1)) with action 0: (1,1) never preceded action 0 either -> order 0 (3.5 / 5)
    assert model.observation_distribution(_state((0, 1), (1, 1), order=2), 0)[1] == 3.5 / 5
    plain = MarkovPredictor(order=2, backoff=False).fit(HAND)
    assert plain.observation_distribution(_state((1, 1), (0, 1), order=2), 1)[1] == 0.5
    assert plain.observation_distribution(_state((0, 0), (0, 1), order=2), 1)[1] == 1.5 / 2
    # an action never seen in training (n_actions=3) has no counts at any order: uniform
    wide = MarkovPredictor(order=2, n_actions=3).fit(HAND)
    np.testing.assert_array_equal(wide.observation_distribution(wide.initial_state(), 2), 0.5)


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_predict_sequence_marginalises_exactly(order):
    rng = np.random.default_rng(order)
    train = Trajectory(rng.integers(2, size=40), rng.integers(3, size=40))
    model = MarkovPredictor(order=order, smoothing=0.2).fit(train)  # sparse: backoff is used
    start = model.filter(Trajectory([1], [2]))[-1]  # a partly filled context
    actions = [0, 1, 1, 0]
    expected = np.zeros((len(actions), 3))
    for step in range(len(actions)):  # sum over every observation prefix o_<step
        for prefix in itertools.product(range(3), repeat=step):
            state, probability = start, 1.0
            for action, observation in zip(actions, prefix, strict=False):
                probability *= model.observation_distribution(state, action)[observation]
                state = model.update(state, action, observation)
            expected[step] += probability * model.observation_distribution(state, actions[step])
    np.testing.assert_allclose(model.predict_sequence(start, actions), expected, atol=1e-12)


def _restart_data():
    rng = np.random.default_rng(5)
    train = [Trajectory(rng.integers(2, size=n), rng.integers(3, size=n)) for n in (60, 25)]
    tests = [Trajectory(rng.integers(2, size=n), rng.integers(3, size=n)) for n in (12, 1, 9)]
    # action 2 is unseen: restarts at the first and last steps and twice in a row
    tests.append(Trajectory([2, 0, 1, 2, 2, 1, 0, 0, 2], [0, 1, 2, 1, 0, 2, 1, 0, 1]))
    return train, tests


@pytest.mark.parametrize("order", [0, 1, 3])
@pytest.mark.parametrize("backoff", [True, False])
def test_batched_equals_the_per_sequence_loop(order, backoff):
    train, tests = _restart_data()
    model = MarkovPredictor(order=order, backoff=backoff).fit(train)
    starts = np.array([model.filter(Trajectory([1, 0], [2, 1]))[-1]] * len(tests))
    starts[1] = model.initial_state()
    predictors = {"first": {}, "second": {}}
    options = dict(on_invalid="restart", return_restarts=True, return_states=True)
    batched = model.filter_predictors_many(tests, predictors, states=starts, **options)
    loop = SequenceModel.filter_predictors_many(model, tests, predictors, states=starts, **options)
    for name in predictors:
        for ours, theirs in zip(batched[0][name], loop[0][name], strict=True):
            np.testing.assert_array_equal(ours, theirs)  # exact, NaN rows included
    for part in (1, 2):
        for ours, theirs in zip(batched[part], loop[part], strict=True):
            np.testing.assert_array_equal(ours, theirs)
    assert batched[2][3].tolist() == [True, False, False, True, True, False, False, False, True]
    ends = model.filter_predictors_many(tests, predictors, states=starts, on_invalid="restart")[1]
    np.testing.assert_array_equal(ends, np.stack([states[-1] for states in loop[1]]))
    many = model.filter_many(tests, on_invalid="restart", return_restarts=True)
    single = SequenceModel.filter_many(model, tests, on_invalid="restart", return_restarts=True)
    for ours, theirs in zip([*many[0], *many[1]], [*single[0], *single[1]], strict=True):
        np.testing.assert_array_equal(ours, theirs)
    # without restarts both raise on the first unseen action; an observation never restarts
    base_loop = SequenceModel.filter_predictors_many.__get__(model)
    for call in (model.filter_predictors_many, base_loop):
        with pytest.raises(UnseenActionError, match=r"action=2 must be in \[0, n_actions_=2\)"):
            call(tests, predictors)
        with pytest.raises(UnseenObservationError, match="observation=5 must be in"):
            call([tests[0], Trajectory([2, 0], [1, 5])], predictors, on_invalid="restart")


def test_score_is_the_log_likelihood_of_the_update_loop():
    train, tests = _restart_data()
    model = MarkovPredictor(order=2).fit(train)
    total = 0.0
    for trajectory in tests[:3]:
        state = model.initial_state()
        for action, observation in zip(trajectory.actions, trajectory.observations, strict=True):
            total += np.log(model.observation_distribution(state, action)[observation])
            state = model.update(state, action, observation)
    assert model.score(tests[:3]) == pytest.approx(total, rel=1e-12)


def test_bad_parameters_and_inputs_are_named():
    with pytest.raises(ValueError, match="order=-1 must be >= 0"):
        MarkovPredictor(order=-1).fit(HAND)
    with pytest.raises(TypeError, match="order=1.5 must be an integer"):
        MarkovPredictor(order=1.5).fit(HAND)
    for smoothing in (0, -0.5):
        with pytest.raises(ValueError, match=rf"smoothing={smoothing} must be in \(0, inf\]"):
            MarkovPredictor(smoothing=smoothing).fit(HAND)
    with pytest.raises(TypeError, match="backoff='yes' must be True or False"):
        MarkovPredictor(backoff="yes").fit(HAND)
    with pytest.raises(ValueError, match=r"n_observations=1 must be >= 2"):
        MarkovPredictor(n_observations=1).fit(HAND)
    with pytest.raises(TypeError, match="1-D observations are discrete symbols"):
        MarkovPredictor().fit(Trajectory([0, 1], [0.5, 1.0]))
    with pytest.raises(TypeError, match="needs discrete actions and observations"):
        MarkovPredictor().fit(Trajectory([0, 1], [[0.5], [1.0]]))
    with pytest.raises(ValueError, match="observations must be >= 0, got -1"):
        MarkovPredictor().fit(Trajectory([0, 1], [-1, 0]))
    # (2 actions * 2 observations)**31 * 2 = 2**63 keys: too many for int64; order 30 fits
    with pytest.raises(ValueError, match=r"order=31 is too large: .* exceed 2\*\*62"):
        MarkovPredictor(order=31).fit(HAND)
    assert len(MarkovPredictor(order=30).fit(HAND).context_keys_) == 31
    model = MarkovPredictor(order=17).fit(HAND)  # 2**17 observation suffixes
    with pytest.raises(ValueError, match="order=17 is too large for predict_sequence"):
        model.predict_sequence(model.initial_state(), [0])
    model = MarkovPredictor(order=1).fit(HAND)
    with pytest.raises(InvalidStateError, match=r"state must be .* of shape \(3,\)"):
        model.update(np.zeros(4), 0, 0)
    with pytest.raises(InvalidStateError, match="filled=2 must be in"):
        model.predict([2.0, 0.0, 1.0], 0)
    with pytest.raises(InvalidStateError, match="the empty slots 0"):
        model.predict([0.0, 1.0, 0.0], 0)
    with pytest.raises(UnseenObservationError, match=r"observation=2 must be in \[0, n_obs"):
        model.update(model.initial_state(), 0, 2)
    with pytest.raises(TypeError, match="takes no predict options"):
        model.filter_predictors_many([HAND], {"p": {"mode": "map"}})
    with pytest.raises(NotImplementedError, match="predict_sequence marginalises"):
        model._marginalise(model.propagate(model.initial_state(), 0))


def test_clone_and_get_params():
    model = MarkovPredictor(order=3, smoothing=1.0, backoff=False, n_actions=4)
    params = model.get_params()
    assert params == {
        "order": 3,
        "smoothing": 1.0,
        "backoff": False,
        "n_observations": None,
        "n_actions": 4,
    }
    fitted = clone(model).fit(HAND)
    assert fitted.n_actions_ == 4 and not hasattr(model, "context_keys_")
    copy = clone(fitted)
    assert copy.get_params() == params and not hasattr(copy, "context_keys_")
    assert model.set_params(order=1).order == 1

"""Cassandra .POMDP reader, exact Bayes filter and sampler (psrcore.domains.pomdp_file)."""

import itertools

import numpy as np
import pytest

from psrcore.data import Trajectory
from psrcore.domains.pomdp_file import DOMAINS, POMDP, load_domain, parse_pomdp, read_pomdp
from psrcore.exceptions import InvalidStateError, POMDPFileError

HEADER = """\
discount: 0.9
values: reward
states: a b c
actions: go stay
observations: x y
"""
# every row of T and O a distribution, so an entry under test may overwrite any part of it
BASE = HEADER + "T: * identity\nO: * uniform\n"


def parse(body, header=BASE):
    return parse_pomdp(header + body)


def assert_fails_at(text, line, token):
    """The file fails with a POMDPFileError naming ``line`` and ``token``."""
    with pytest.raises(POMDPFileError) as info:
        parse_pomdp(text)
    message = str(info.value)
    assert f"line {line}:" in message, message
    assert repr(token) in message, message


# --- preamble ------------------------------------------------------------------------------


def test_preamble_names_and_sizes():
    model = parse("")
    assert model.states == ("a", "b", "c")
    assert model.actions == ("go", "stay")
    assert model.observations == ("x", "y")
    assert (model.n_states, model.n_actions, model.n_observations) == (3, 2, 2)
    assert model.discount == 0.9
    assert model.values == "reward"
    assert model.T.shape == (2, 3, 3) and model.O.shape == (2, 3, 2)
    assert model.R.shape == (2, 3, 3, 2)


def test_counts_instead_of_names():
    model = parse_pomdp("states: 3\nactions: 2\nobservations: 4\nT: * identity\nO: * uniform\n")
    assert model.states == ("0", "1", "2")
    assert model.observations == ("0", "1", "2", "3")
    np.testing.assert_array_equal(model.O, np.full((2, 3, 4), 0.25))


def test_values_cost_and_default_discount():
    text = "values: cost\nstates: 1\nactions: 1\nobservations: 1\nT: * identity\nO: * uniform\n"
    model = parse_pomdp(text + "R: * : * : * : * 2.5\n")
    assert model.values == "cost" and model.discount == 1.0
    assert model.R[0, 0, 0, 0] == 2.5  # costs are kept as given


def test_comments_and_glued_colons():
    body = "# a comment line\nT:go:a:a 0.0   # trailing comment\nT:go:a:b 1.0#glued comment\n"
    model = parse(body)
    np.testing.assert_array_equal(model.T[0, 0], [0.0, 1.0, 0.0])


# --- T and O in each form ----------------------------------------------------------------


def test_single_entries_overwrite_identity():
    model = parse("T: go : a : a 0.0\nT: go : a : c 1.0\n")
    expected = np.stack([np.eye(3), np.eye(3)])
    expected[0, 0] = [0.0, 0.0, 1.0]
    np.testing.assert_array_equal(model.T, expected)


def test_row_form_and_uniform_row():
    model = parse("T: go : b\n0.2 0.3 0.5\nT: stay : c uniform\n")
    np.testing.assert_allclose(model.T[0, 1], [0.2, 0.3, 0.5])
    np.testing.assert_allclose(model.T[1, 2], [1 / 3] * 3)
    np.testing.assert_array_equal(model.T[0, 0], [1.0, 0.0, 0.0])


def test_matrix_form_identity_and_uniform():
    model = parse("T: stay\n0 1 0\n0 0 1\n1 0 0\nT: go uniform\n")
    np.testing.assert_array_equal(model.T[1], [[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    np.testing.assert_allclose(model.T[0], np.full((3, 3), 1 / 3))
    np.testing.assert_array_equal(parse("").T, np.stack([np.eye(3)] * 2))


def test_wildcards_in_each_position():
    model = parse(
        "T: * : a : a 0.0\nT: * : a : b 1.0\n"  # action wildcard
        "T: go : * 0 0 1\n"  # start-state wildcard, row form
        "O: stay : * : x 0.9\nO: stay : * : y 0.1\n"  # state wildcard
        "O: go : b : * 0.5\n"  # observation wildcard
    )
    np.testing.assert_array_equal(model.T[1, 0], [0, 1, 0])
    np.testing.assert_array_equal(model.T[0], [[0, 0, 1]] * 3)
    np.testing.assert_allclose(model.O[1], [[0.9, 0.1]] * 3)
    np.testing.assert_allclose(model.O[0], 0.5)


def test_names_and_indices_are_interchangeable():
    by_name = parse("T: go : b : b 0\nT: go : b : c 1\nO: stay : c : y 1\nO: stay : c : x 0\n")
    by_index = parse("T: 0 : 1 : 1 0\nT: 0 : 1 : 2 1\nO: 1 : 2 : 1 1\nO: 1 : 2 : 0 0\n")
    np.testing.assert_array_equal(by_name.T, by_index.T)
    np.testing.assert_array_equal(by_name.O, by_index.O)


def test_later_entries_overwrite_earlier_ones():
    specific_last = parse("T: go uniform\nT: go : a 1 0 0\n")
    general_last = parse("T: go : a 1 0 0\nT: go uniform\n")
    np.testing.assert_array_equal(specific_last.T[0, 0], [1, 0, 0])
    np.testing.assert_allclose(specific_last.T[0, 1:], 1 / 3)
    np.testing.assert_allclose(general_last.T[0], 1 / 3)


def test_observation_forms():
    model = parse(
        "O: go\n1 0\n0 1\n0.5 0.5\n"  # matrix
        "O: stay : a\n0.25 0.75\n"  # row
        "O: stay : b : x 0\nO: stay : b : y 1\n"  # single entries
    )
    np.testing.assert_array_equal(model.O[0], [[1, 0], [0, 1], [0.5, 0.5]])
    np.testing.assert_array_equal(model.O[1, :2], [[0.25, 0.75], [0, 1]])
    np.testing.assert_array_equal(model.O[1, 2], [0.5, 0.5])


def test_observation_identity_when_square():
    header = "states: p q\nactions: look\nobservations: p-seen q-seen\nT: look identity\n"
    model = parse_pomdp(header + "O: look identity\n")
    np.testing.assert_array_equal(model.O[0], np.eye(2))


# --- start --------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("start", "expected"),
    [
        ("", [1 / 3, 1 / 3, 1 / 3]),
        ("start: uniform\n", [1 / 3, 1 / 3, 1 / 3]),
        ("start: 0.2 0.3 0.5\n", [0.2, 0.3, 0.5]),
        ("start:\n0.0 1.0\n0.0\n", [0.0, 1.0, 0.0]),
        ("start: c\n", [0.0, 0.0, 1.0]),
        ("start: 1\n", [0.0, 1.0, 0.0]),
        ("start include: a c\n", [0.5, 0.0, 0.5]),
        ("start exclude: b\n", [0.5, 0.0, 0.5]),
        ("start exclude: 0\n", [0.0, 0.5, 0.5]),
    ],
    ids=[
        "absent",
        "uniform",
        "vector",
        "vector-over-lines",
        "name",
        "index",
        "include",
        "exclude",
        "exclude-index",
    ],
)
def test_start_forms(start, expected):
    model = parse_pomdp(HEADER + start + "T: * identity\nO: * uniform\n")
    np.testing.assert_allclose(model.start, expected)


# --- rewards ------------------------------------------------------------------------------


def test_reward_forms():
    model = parse(
        "R: * : * : * : * 3\n"
        "R: go : a : b : y -7.5\n"
        "R: stay : c : a\n1 2\n"
        "R: stay : b\n1 2\n3 4\n5 6\n"
    )
    assert model.R[0, 0, 1, 1] == -7.5 and model.R[0, 0, 1, 0] == 3
    np.testing.assert_array_equal(model.R[1, 2, 0], [1, 2])
    np.testing.assert_array_equal(model.R[1, 1], [[1, 2], [3, 4], [5, 6]])
    assert model.R[1, 0, 0, 0] == 3


def test_reward_wildcards_in_each_position():
    model = parse("R: * : a : * : * 1\nR: go : * : c : * 2\nR: stay : b : b : * 4\n")
    assert np.all(model.R[:, 0, :2] == 1) and np.all(model.R[0, :, 2] == 2)
    np.testing.assert_array_equal(model.R[1, 1, 1], [4, 4])
    assert model.R[1, 2, 0, 0] == 0  # unspecified rewards are zero


# --- bad files: each error names the line and the offending token -----------------------


@pytest.mark.parametrize(
    ("body", "line", "token"),
    [
        ("T: go : a : b -0.1\n", 8, "-0.1"),
        ("T: go : a\n0.5 0.5 1.5\n", 9, "1.5"),
        ("T: jump identity\n", 8, "jump"),
        ("O: go : a : z 1\n", 8, "z"),
        ("T: go : 5 uniform\n", 8, "5"),
        ("O: go : a : 2 1\n", 8, "2"),
        ("T: go : a\n0.5 0.5\nO: * uniform\n", 10, "O"),
        ("T: go : a 0.5 0.25 0.25 0.0\n", 8, "0.0"),
        ("T: go : a 0.5 0.25 $\n", 8, "$"),
        ("T go identity\n", 8, "go"),
        ("frobnicate: 1\n", 8, "frobnicate"),
        ("O: go identity\n", 8, "identity"),
        ("R: go 1 2\n", 8, "1"),
        ("states: d\n", 8, "states"),
    ],
    ids=[
        "negative-probability",
        "probability-above-one",
        "unknown-action",
        "unknown-observation",
        "state-index-out-of-range",
        "observation-index-out-of-range",
        "too-few-numbers",
        "too-many-numbers",
        "unrecognised-token",
        "missing-colon",
        "unknown-keyword",
        "identity-not-square",
        "reward-without-state",
        "header-twice",
    ],
)
def test_syntax_errors_name_line_and_token(body, line, token):
    assert_fails_at(BASE + body, line, token)


def test_row_not_summing_to_one_names_its_line_action_and_state():
    text = HEADER + "T: * identity\nO: * uniform\n\nT: stay : b\n0.5 0.2 0.2\n"
    assert_fails_at(text, 9, "T")
    with pytest.raises(POMDPFileError, match="action 'stay', state 'b'"):
        parse_pomdp(text)


def test_rows_within_pomdp_solves_tolerance_are_kept_as_written():
    # pomdp-solve accepts |sum - 1| <= 1e-5 (its EPSILON) and does not renormalise
    model = parse("T: go : a 0.333333 0.333333 0.333328\nO: go : b 0.500003 0.500003\n")
    np.testing.assert_array_equal(model.T[0, 0], [0.333333, 0.333333, 0.333328])
    assert model.T[0, 0].sum() == pytest.approx(1 - 6e-6, abs=1e-12)
    np.testing.assert_array_equal(model.O[0, 1], [0.500003, 0.500003])


def test_row_outside_the_tolerance_shows_the_digits_that_miss():
    text = BASE + "T: go : a 0.333333 0.333333 0.333322\n"
    assert_fails_at(text, 8, "T")
    with pytest.raises(POMDPFileError, match=r"sums to 0\.999988\d*, -1\.2e-05 from 1"):
        parse_pomdp(text)


def test_reset_row_is_the_start_distribution():
    model = parse("start: 0.2 0.3 0.5\nT: go : b reset\nT: stay : * reset\n")
    np.testing.assert_array_equal(model.T[0], [[1, 0, 0], [0.2, 0.3, 0.5], [0, 0, 1]])
    np.testing.assert_array_equal(model.T[1], np.tile([0.2, 0.3, 0.5], (3, 1)))
    # without a start the start is uniform, and so is the reset row
    np.testing.assert_allclose(parse("T: go : c reset\n").T[0, 2], [1 / 3, 1 / 3, 1 / 3])
    # a later entry overwrites part of a reset row, as any later entry does
    later = parse("T: go : a reset\nT: go : a : a 1.0\nT: go : a : b 0.0\nT: go : a : c 0.0\n")
    np.testing.assert_array_equal(later.T[0, 0], [1.0, 0.0, 0.0])


@pytest.mark.parametrize(
    ("body", "line", "token", "match"),
    [
        ("O: go : a reset\n", 8, "reset", "allowed only as a T row"),
        ("T: go : a reset\nstart: 0.2 0.3 0.5\n", 9, "start", "after the 'reset' row of line 8"),
    ],
    ids=["observation-row", "start-after-reset"],
)
def test_reset_in_the_wrong_place(body, line, token, match):
    assert_fails_at(BASE + body, line, token)
    with pytest.raises(POMDPFileError, match=match):
        parse(body)


def test_reset_is_reserved():
    assert_fails_at(HEADER.replace("go stay", "go reset") + "T: * identity\n", 4, "reset")


def test_observation_row_not_summing_to_one():
    assert_fails_at(BASE + "O: go : c : x 0.7\n", 8, "O")


def test_row_never_specified_points_at_end_of_file():
    text = HEADER + "T: go identity\nO: * uniform\n"
    assert_fails_at(text, 7, "<end of file>")
    with pytest.raises(POMDPFileError, match="action 'stay', state 'a'"):
        parse_pomdp(text)


def test_start_not_summing_to_one():
    assert_fails_at(HEADER + "start: 0.5 0.2 0.2\nT: * identity\nO: * uniform\n", 6, "start")


@pytest.mark.parametrize("missing", ["states", "actions", "observations"])
def test_missing_header(missing):
    header = "".join(line + "\n" for line in HEADER.splitlines() if not line.startswith(missing))
    text = header + "T: * identity\nO: * uniform\n"
    assert_fails_at(text, 5, "T")
    with pytest.raises(POMDPFileError, match=f"'{missing}:'"):
        parse_pomdp(text)


def test_missing_header_without_entries_points_at_end_of_file():
    assert_fails_at("states: a b\nactions: go\n", 2, "<end of file>")


@pytest.mark.parametrize(
    ("text", "line", "token"),
    [
        ("discount: 1.5\n", 1, "1.5"),
        ("values: profit\n", 1, "profit"),
        ("states: 0\n", 1, "0"),
        ("states: a a\n", 1, "a"),
        ("states: a uniform\n", 1, "uniform"),
        ("start: uniform\nstates: a\n", 1, "start"),
        ("states: a b\nstart exclude: *\n", 2, "start"),
        ("states: a b\nstart: 0.5\n", 2, "<end of file>"),
    ],
    ids=[
        "discount-range",
        "values-keyword",
        "zero-states",
        "duplicate-name",
        "reserved-name",
        "start-before-states",
        "exclude-everything",
        "short-start",
    ],
)
def test_preamble_errors(text, line, token):
    assert_fails_at(text, line, token)


def test_read_pomdp_names_the_path(tmp_path):
    path = tmp_path / "broken.POMDP"
    path.write_text(BASE + "T: go : a : b -1\n")
    with pytest.raises(POMDPFileError, match="broken.POMDP, line 8"):
        read_pomdp(path)
    path.write_text(BASE)
    np.testing.assert_array_equal(read_pomdp(path).T, parse("").T)


# --- exact filter, by hand on the tiger ---------------------------------------------------


@pytest.fixture(scope="module")
def tiger():
    return load_domain("tiger")


def test_tiger_one_listen(tiger):
    listen, heard_left = tiger.actions.index("listen"), tiger.observations.index("tiger-left")
    belief = tiger.belief_update(tiger.start, listen, heard_left)
    np.testing.assert_allclose(belief, [0.85, 0.15])
    np.testing.assert_allclose(tiger.observation_distribution(tiger.start, listen), [0.5, 0.5])


def test_tiger_two_agreeing_listens(tiger):
    listen, heard_left = tiger.actions.index("listen"), tiger.observations.index("tiger-left")
    trajectory = Trajectory([listen, listen], [heard_left, heard_left])
    beliefs = tiger.filter(trajectory)
    left = 0.85**2 / (0.85**2 + 0.15**2)
    np.testing.assert_allclose(beliefs, [[0.85, 0.15], [left, 1 - left]])
    predictions = tiger.predictions(trajectory)
    # P(hear left again | heard left once) = 0.85 * 0.85 + 0.15 * 0.15
    np.testing.assert_allclose(predictions, [[0.5, 0.5], [0.745, 0.255]])
    np.testing.assert_allclose(predictions.sum(axis=1), 1.0)


def test_tiger_opening_a_door_resets_the_belief(tiger):
    listen, open_left = tiger.actions.index("listen"), tiger.actions.index("open-left")
    beliefs = tiger.filter(Trajectory([listen, open_left], [0, 1]))
    np.testing.assert_allclose(beliefs[1], [0.5, 0.5])


def test_filter_matches_step_by_step_updates(tiger):
    trajectory = tiger.sample(50, np.random.default_rng(3))
    belief, stepwise, predicted = tiger.start, [], []
    for action, observation in zip(trajectory.actions, trajectory.observations, strict=True):
        predicted.append(tiger.observation_distribution(belief, action))
        belief = tiger.belief_update(belief, action, observation)
        stepwise.append(belief)
    np.testing.assert_allclose(tiger.filter(trajectory), stepwise)
    np.testing.assert_allclose(tiger.predictions(trajectory), predicted)


def test_impossible_observation_raises_invalid_state():
    cheese = load_domain("cheese")
    north, sees_cheese = cheese.actions.index("N"), cheese.observations.index("cheese")
    with pytest.raises(InvalidStateError, match="zero probability"):
        cheese.belief_update(cheese.start, north, sees_cheese)
    with pytest.raises(InvalidStateError, match="step 1"):
        cheese.filter(Trajectory([north, north], [cheese.observations.index("nw"), sees_cheese]))


def test_argument_validation(tiger):
    with pytest.raises(InvalidStateError, match=r"shape \(2,\)"):
        tiger.belief_update(np.ones(3) / 3, 0, 0)
    with pytest.raises(ValueError, match="action=3 must be in 0..2"):
        tiger.observation_distribution(tiger.start, 3)
    with pytest.raises(TypeError, match="action=1.0"):
        tiger.belief_update(tiger.start, 1.0, 0)
    with pytest.raises(ValueError, match="observation=2"):
        tiger.belief_update(tiger.start, 0, 2)
    with pytest.raises(ValueError, match="observations must be in 0..1"):
        tiger.filter(Trajectory([0], [2]))
    with pytest.raises(ValueError, match="discrete"):
        tiger.filter(Trajectory([0], np.zeros((1, 2))))
    with pytest.raises(TypeError, match="Trajectory"):
        tiger.predictions([0, 1])
    with pytest.raises(ValueError, match="n_steps=0"):
        tiger.sample(0, np.random.default_rng(0))
    with pytest.raises(TypeError, match="Generator"):
        tiger.sample(5, 0)
    with pytest.raises(ValueError, match="policy"):
        tiger.sample(5, np.random.default_rng(0), policy=[0.5, 0.5])
    with pytest.raises(ValueError, match="unknown domain 'nope'"):
        load_domain("nope")


def test_model_arrays_are_read_only(tiger):
    assert not tiger.T.flags.writeable
    with pytest.raises(ValueError):
        tiger.T[0, 0, 0] = 0.5


def test_constructor_checks_shapes(tiger):
    with pytest.raises(ValueError, match="T must have shape"):
        POMDP(
            states=tiger.states,
            actions=tiger.actions,
            observations=tiger.observations,
            discount=0.9,
            values="reward",
            start=tiger.start,
            T=tiger.T[:2],
            O=tiger.O,
            R=tiger.R,
        )


# --- sampling -----------------------------------------------------------------------------

SMALL = """\
states: a b c
actions: go stay
observations: x y
start: 0.2 0.3 0.5
T: go
0.6 0.3 0.1
0.1 0.1 0.8
0.5 0.0 0.5
T: stay identity
O: go
0.9 0.1
0.2 0.8
0.5 0.5
O: stay
0.3 0.7
1.0 0.0
0.6 0.4
"""


@pytest.fixture(scope="module")
def small_run():
    model = parse_pomdp(SMALL)
    return model, model.sample(200_000, np.random.default_rng(2024))


def _path_likelihoods(model, actions, observations):
    """P(s_0 .. s_n, o_0 .. o_{n-1} | a) of every hidden path, by enumeration."""
    paths = np.array(list(itertools.product(range(model.n_states), repeat=len(actions) + 1)))
    likelihoods = model.start[paths[:, 0]]
    for step, (action, observation) in enumerate(zip(actions, observations, strict=True)):
        following = paths[:, step + 1]
        likelihoods = likelihoods * model.T[action, paths[:, step], following]
        likelihoods = likelihoods * model.O[action, following, observation]
    return paths, likelihoods


def test_filter_and_predictions_match_enumeration_over_hidden_paths():
    model = parse_pomdp(SMALL)
    trajectory = Trajectory([0, 1, 0, 0], [1, 0, 0, 1])
    beliefs, predictions = model.filter(trajectory), model.predictions(trajectory)
    for n_steps in range(1, len(trajectory) + 1):
        actions, observations = trajectory.actions[:n_steps], trajectory.observations[:n_steps]
        paths, likelihoods = _path_likelihoods(model, actions, observations)
        posterior = np.bincount(paths[:, -1], weights=likelihoods, minlength=model.n_states)
        np.testing.assert_allclose(beliefs[n_steps - 1], posterior / posterior.sum())
        # P(o_t | a_<=t, o_<t) = P(o_<=t | a) / P(o_<t | a)
        _, before = _path_likelihoods(model, actions[:-1], observations[:-1])
        for observation in range(model.n_observations):
            _, joint = _path_likelihoods(model, actions, [*observations[:-1], observation])
            np.testing.assert_allclose(
                predictions[n_steps - 1, observation], joint.sum() / before.sum()
            )


def test_sampling_is_deterministic_for_a_seed():
    model = parse_pomdp(SMALL)
    first, again = (model.sample(300, np.random.default_rng(7)) for _ in range(2))
    other = model.sample(300, np.random.default_rng(8))
    for name in ("actions", "observations", "labels"):
        np.testing.assert_array_equal(getattr(first, name), getattr(again, name))
    assert not np.array_equal(first.labels, other.labels)


def _assert_frequencies_match(counts, probabilities, n_sigma=5.0):
    """Each row of ``counts``: frequencies within ``n_sigma`` binomial standard errors."""
    totals = counts.sum(axis=-1, keepdims=True)
    frequencies = counts / totals
    standard_errors = np.sqrt(probabilities * (1 - probabilities) / totals)
    assert np.all(np.abs(frequencies - probabilities) <= n_sigma * standard_errors + 1e-12)


def test_empirical_transition_and_observation_frequencies(small_run):
    model, trajectory = small_run
    states, actions, observations = trajectory.labels, trajectory.actions, trajectory.observations
    transitions = np.zeros_like(model.T)
    np.add.at(transitions, (actions[1:], states[:-1], states[1:]), 1)
    emissions = np.zeros_like(model.O)
    np.add.at(emissions, (actions, states, observations), 1)
    _assert_frequencies_match(transitions, model.T)
    _assert_frequencies_match(emissions, model.O)


def test_uniform_policy_action_frequencies(small_run):
    model, trajectory = small_run
    _assert_frequencies_match(np.bincount(trajectory.actions, minlength=2), np.full(2, 0.5))


def test_blind_policy_action_frequencies():
    model = parse_pomdp(SMALL)
    trajectory = model.sample(20_000, np.random.default_rng(5), policy=[0.8, 0.2])
    _assert_frequencies_match(np.bincount(trajectory.actions, minlength=2), np.array([0.8, 0.2]))


def test_start_state_drawn_from_start():
    model = parse_pomdp(SMALL)
    only_stay = [0.0, 1.0]  # T[stay] is the identity, so the first label is the start state
    first = [
        model.sample(1, np.random.default_rng(seed), policy=only_stay).labels[0]
        for seed in range(2000)
    ]
    _assert_frequencies_match(np.bincount(first, minlength=3), model.start)


# --- the shipped domains ------------------------------------------------------------------


def test_shipped_domains():
    published = {"1d", "4x3", "4x4", "cheese", "mini-hall2", "network", "paint", "parr95"}
    published |= {"shuttle", "stand-tiger", "tiger"}
    assert set(DOMAINS) == published | {"4x3-corrected", "float-reset"}


@pytest.mark.parametrize("name", DOMAINS)
def test_shipped_domain_is_stochastic_and_filters_its_own_samples(name):
    model = load_domain(name)
    for distribution in (model.start, model.T, model.O):
        assert np.all(distribution >= 0)
        np.testing.assert_allclose(distribution.sum(axis=-1), 1.0, atol=1e-5)
    trajectory = model.sample(3000, np.random.default_rng(11))
    beliefs = model.filter(trajectory)
    predictions = model.predictions(trajectory)
    np.testing.assert_allclose(beliefs.sum(axis=1), 1.0)
    # rows are kept as written (1d's sum to 0.999999), and so are the predictions
    np.testing.assert_allclose(predictions.sum(axis=1), 1.0, atol=1e-5)
    seen = predictions[np.arange(len(trajectory)), trajectory.observations]
    assert np.all(seen > 0)
    # the hidden state always has positive belief
    assert np.all(beliefs[np.arange(len(trajectory)), trajectory.labels] > 0)

"""ARcube domain invariants (paper 003, §IV) and its observation model."""

import itertools

import numpy as np
import pytest

from psrcore._reference.mi_planner import _outcome_distribution
from psrcore.domains import _arcube_statistics
from psrcore.domains.arcube import ACTIONS, ARCubeWorld
from psrcore.planning.information import outcome_statistics


@pytest.fixture(scope="module")
def world():
    return ARCubeWorld(50, detection_noise=0.1, random_state=3)


def test_actions_are_the_papers():
    assert len(ACTIONS) == 18
    assert ACTIONS[:13] == tuple(f"TRACK_{t}" for t in "ABCDEMT123456")
    assert set(ACTIONS[13:]) == {"GRASP", "ROTATE+Y", "ROTATE-Y", "ORBIT+Z", "ORBIT-Z"}


@pytest.mark.parametrize("n_objects", [10, 100, 1000])
def test_objects_are_distinct_tag_sets(n_objects):
    world = ARCubeWorld(n_objects, random_state=0)
    tag_sets = {frozenset(row) for row in world.object_tags}
    assert len(tag_sets) == n_objects
    assert all(len(set(row)) == 6 for row in world.object_tags)
    # tags repeat across cubes: single detections are ambiguous
    assert np.bincount(world.object_tags.ravel()).max() > 1


def test_same_seed_same_objects_other_seed_other_objects():
    a, b, c = (ARCubeWorld(20, random_state=s) for s in (5, 5, 6))
    np.testing.assert_array_equal(a.object_tags, b.object_tags)
    assert not np.array_equal(a.object_tags, c.object_tags)


def test_aspects_are_the_24_cube_rotations(world):
    # each aspect shows a different (front, top) face pair: 6 fronts x 4 tops
    assert world.n_aspects == 24
    pairs = set(zip(world.front_tags[0], world.top_tags[0], strict=True))
    assert len(pairs) == 24
    assert all(front != top for front, top in pairs)


@pytest.mark.parametrize(("action", "inverse"), [("ORBIT+Z", "ORBIT-Z"), ("ROTATE+Y", "ROTATE-Y")])
def test_action_followed_by_inverse_restores_aspect(world, action, inverse):
    forward = world.next_aspect[world.action_index(action)]
    backward = world.next_aspect[world.action_index(inverse)]
    np.testing.assert_array_equal(backward[forward], np.arange(24))


@pytest.mark.parametrize("action", ["ORBIT+Z", "ROTATE+Y", "ROTATE-Y", "ORBIT-Z"])
def test_four_quarter_turns_are_identity_and_permute(world, action):
    step = world.next_aspect[world.action_index(action)]
    assert sorted(step) == list(range(24))
    aspect = np.arange(24)
    for _ in range(4):
        aspect = step[aspect]
    np.testing.assert_array_equal(aspect, np.arange(24))


def test_rotate_plus_y_geometry(world):
    # about world +y by +90 deg the top face turns to the front: new front = old top
    after = world.next_aspect[world.action_index("ROTATE+Y")]
    np.testing.assert_array_equal(world.front_tags[:, after], world.top_tags)


def test_orbit_keeps_top_face_and_reveals_a_side(world):
    after = world.next_aspect[world.action_index("ORBIT+Z")]
    np.testing.assert_array_equal(world.top_tags[:, after], world.top_tags)
    assert np.all(world.front_tags[:, after] != world.front_tags)


def test_track_grasp_keep_aspect(world):
    for name in ("TRACK_A", "TRACK_6", "GRASP"):
        np.testing.assert_array_equal(world.next_aspect[world.action_index(name)], np.arange(24))


def test_state_likelihood_matches_per_state_reference(world):
    confusion = np.full((13, 13), 0.1 / 12)
    np.fill_diagonal(confusion, 0.9)
    for action, obj, aspect in itertools.product(range(18), (0, 7, 49), (0, 5, 23)):
        expected = _outcome_distribution(world, action, obj, aspect, confusion, 0.1)
        got = [world.state_likelihood(action, z)[obj, aspect] for z in range(len(expected))]
        np.testing.assert_allclose(got, expected)
        assert expected.sum() == pytest.approx(1.0)


def test_joint_outcome_probabilities_marginalise_state_likelihoods(world):
    rng = np.random.default_rng(1)
    belief = rng.dirichlet(np.ones(50 * 24)).reshape(50, 24)
    for action in range(world.n_actions):
        joint = world.joint_outcome_probabilities(action, belief)
        expected = np.stack(
            [
                (belief * world.state_likelihood(action, z)).sum(axis=1)
                for z in range(world.n_outcomes[action])
            ],
            axis=1,
        )
        np.testing.assert_allclose(joint, expected, atol=1e-15)
        subset = np.array([3, 9, 40])
        np.testing.assert_allclose(
            world.joint_outcome_probabilities(action, belief[subset], subset), expected[subset]
        )


def test_grouped_joint_probabilities_equal_per_action(world):
    rng = np.random.default_rng(6)
    belief = rng.dirichlet(np.ones(50 * 24)).reshape(50, 24)
    covered = []
    for actions, predicted, joint in world.grouped_joint_outcome_probabilities(belief):
        for k, action in enumerate(actions):
            after = np.empty_like(belief)
            after[:, world.next_aspect[action]] = belief
            np.testing.assert_allclose(predicted[k], after)
            np.testing.assert_allclose(
                joint[k], world.joint_outcome_probabilities(action, after), atol=1e-15
            )
            covered.append(action)
    assert sorted(covered) == list(range(world.n_actions))


@pytest.mark.parametrize("detection_noise", [0.0, 0.05, 0.3])
def test_outcome_statistics_equal_the_dense_tables(detection_noise):
    """Factored P(z | a), S(z | a) of a batch of beliefs against each belief's dense tables.

    Rows span several chunks of the factored computation; bound 1e-13 absolute.
    """
    world = ARCubeWorld(300, detection_noise=detection_noise, random_state=4)
    rng = np.random.default_rng(7)
    n_rows, n_segments = 3000, 41
    segments = np.sort(rng.integers(n_segments, size=n_rows))
    objects = rng.integers(world.n_objects, size=n_rows)
    belief = rng.dirichlet(np.ones(24), size=n_rows) * rng.random((n_rows, 1))
    belief[::7, ::3] = 0.0  # zeros inside rows
    belief /= np.bincount(segments, belief.sum(axis=1))[segments, None]
    per_outcome = world.outcome_statistics(belief, objects, segments, n_segments)
    totals = world.outcome_statistics(belief, objects, segments, n_segments, per_outcome=False)
    for segment in range(n_segments):
        rows = segments == segment
        dense = world.grouped_joint_outcome_probabilities(belief[rows], objects[rows])
        for (actions, p, s), (_, _, s_total), (dense_actions, _, joint) in zip(
            per_outcome, totals, dense, strict=True
        ):
            np.testing.assert_array_equal(actions, dense_actions)
            expected_p, expected_s = outcome_statistics(joint)
            np.testing.assert_allclose(p[segment], expected_p, rtol=0, atol=1e-13)
            np.testing.assert_allclose(s[segment], expected_s, rtol=0, atol=1e-13)
            np.testing.assert_allclose(
                s_total[segment, :, 0], expected_s.sum(axis=-1), rtol=0, atol=1e-13
            )


def test_outcome_statistics_default_is_one_full_belief(world):
    belief = np.random.default_rng(3).dirichlet(np.ones(50 * 24)).reshape(50, 24)
    for (_, p, s), (_, _, joint) in zip(
        world.outcome_statistics(belief),
        world.grouped_joint_outcome_probabilities(belief),
        strict=True,
    ):
        expected_p, expected_s = outcome_statistics(joint)
        np.testing.assert_allclose(p[0], expected_p, atol=1e-14)
        np.testing.assert_allclose(s[0], expected_s, atol=1e-14)


@pytest.mark.parametrize("detection_noise", [0.0, 0.05])
def test_statistics_of_repeated_rows_equal_the_dense_tables(detection_noise):
    """Rows repeated within and across beliefs (computed once per distinct row); bound 1e-13.

    Both paths: one belief with S over the outcomes (greedy), and a batch per outcome.
    """
    world = ARCubeWorld(200, detection_noise=detection_noise, random_state=2)
    rng = np.random.default_rng(5)
    patterns = rng.dirichlet(np.ones(24), size=7)
    patterns[2, ::4] = 0.0
    n_rows, n_segments = 1000, 5
    belief = patterns[rng.integers(len(patterns), size=n_rows)]
    belief *= rng.integers(1, 3, size=(n_rows, 1))
    segments = np.repeat(np.arange(n_segments), n_rows // n_segments)
    objects = np.concatenate(
        [rng.choice(world.n_objects, size=n_rows // n_segments, replace=False)] * n_segments
    )
    belief /= np.bincount(segments, belief.sum(axis=1))[segments, None]
    batch = world.outcome_statistics(belief, objects, segments, n_segments)
    for segment in range(n_segments):
        rows = segments == segment
        one = world.outcome_statistics(belief[rows], objects[rows], per_outcome=False)
        dense = world.grouped_joint_outcome_probabilities(belief[rows], objects[rows])
        for (_, p, s), (_, p_one, s_one), (_, _, joint) in zip(batch, one, dense, strict=True):
            expected_p, expected_s = outcome_statistics(joint)
            np.testing.assert_allclose(p[segment], expected_p, rtol=0, atol=1e-13)
            np.testing.assert_allclose(s[segment], expected_s, rtol=0, atol=1e-13)
            np.testing.assert_allclose(p_one[0], expected_p, rtol=0, atol=1e-13)
            np.testing.assert_allclose(s_one[0, :, 0], expected_s.sum(axis=-1), rtol=0, atol=1e-13)


def test_distinct_rows_are_exact_even_when_keys_collide(monkeypatch):
    belief = np.array([[0.1, 0.2], [0.3, 0.4], [0.1, 0.2]])
    first, inverse, counts = _arcube_statistics._distinct_rows(belief)
    np.testing.assert_array_equal(belief[first[inverse]], belief)
    assert sorted(counts) == [1, 2]
    monkeypatch.setattr(_arcube_statistics, "_ROW_KEY", np.zeros(24, dtype=np.uint64))
    first, inverse, counts = _arcube_statistics._distinct_rows(belief)  # one key for all
    np.testing.assert_array_equal(belief[first[inverse]], belief)
    np.testing.assert_array_equal(counts, [1, 1, 1])


@pytest.mark.parametrize("detection_noise", [0.0, 0.1])
def test_row_likelihoods_equal_state_likelihood(detection_noise):
    world = ARCubeWorld(40, detection_noise=detection_noise, random_state=5)
    rng = np.random.default_rng(8)
    actions = rng.integers(world.n_actions, size=300)
    objects = rng.integers(world.n_objects, size=300)
    outcomes = np.array([rng.integers(world.n_outcomes[a]) for a in actions])
    expected = np.stack(
        [
            world.state_likelihood(a, z)[o]
            for a, z, o in zip(actions, outcomes, objects, strict=True)
        ]
    )
    np.testing.assert_array_equal(world.row_likelihoods(actions, outcomes, objects), expected)


def test_sampled_outcomes_follow_the_likelihood(world):
    rng = np.random.default_rng(2)
    action, obj, aspect = world.action_index("ROTATE-Y"), 4, 11
    after = world.next_aspect[action, aspect]
    draws = [world.step(obj, aspect, action, rng) for _ in range(4000)]
    assert {a for a, _ in draws} == {after}
    frequencies = np.bincount([z for _, z in draws], minlength=169) / len(draws)
    probabilities = np.array([world.state_likelihood(action, z)[obj, after] for z in range(169)])
    assert np.abs(frequencies - probabilities).max() < 0.03
    assert frequencies[probabilities.argmax()] == pytest.approx(0.81, abs=0.03)  # 0.9 * 0.9


def test_noise_free_status_is_deterministic():
    world = ARCubeWorld(10, detection_noise=0.0, random_state=0)
    rng = np.random.default_rng(0)
    track = world.action_index(f"TRACK_{world.tags[world.front_tags[2, 0]]}")
    assert {world.step(2, 0, track, rng)[1] for _ in range(20)} == {1}
    view = world.action_index("ORBIT-Z")
    after, z = world.step(2, 0, view, rng)
    assert divmod(z, 13) == (world.front_tags[2, after], world.top_tags[2, after])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"n_objects": 0}, ValueError, r"n_objects=0 must be in \[2, 1716\]"),
        ({"n_objects": 1717}, ValueError, "n_objects=1717"),
        ({"n_objects": 2.5}, TypeError, "n_objects=2.5 must be an integer"),
        ({"n_objects": 10, "detection_noise": 0.5}, ValueError, "detection_noise=0.5"),
        ({"n_objects": 10, "detection_noise": "x"}, TypeError, "detection_noise='x'"),
    ],
)
def test_bad_parameters(kwargs, error, match):
    with pytest.raises(error, match=match):
        ARCubeWorld(**kwargs)


def test_unknown_action_name(world):
    with pytest.raises(ValueError, match="unknown action 'JUMP'"):
        world.action_index("JUMP")

"""Trajectories, the suffix algorithm and trajectory files."""

import numpy as np
import pytest

from psrcore.data import (
    Trajectory,
    data_seed_order,
    load_trajectories,
    save_trajectories,
    stack_padded,
    suffix_windows,
)


def test_suffix_windows_hand_checked():
    trajectory = Trajectory(np.arange(7) % 3, np.arange(7) * 10, labels=np.arange(7) * 0.5)
    windows = suffix_windows(trajectory, m=2)
    # 7 steps, windows of 4: starts 0..3, each overlapping the next by 3 steps
    assert len(windows) == 4
    np.testing.assert_array_equal(windows.start, [0, 1, 2, 3])
    np.testing.assert_array_equal(windows.observations[1], [10, 20, 30, 40])
    np.testing.assert_array_equal(windows.observations[1, :2], [10, 20])  # indicative part
    np.testing.assert_array_equal(windows.observations[1, 2:], [30, 40])  # characteristic part
    np.testing.assert_array_equal(windows.middle_observation, [20, 30, 40, 50])
    np.testing.assert_array_equal(windows.middle_action, [2, 0, 1, 2])
    np.testing.assert_array_equal(windows.successor, [1, 2, 3, -1])
    np.testing.assert_allclose(windows.labels[3], [1.5, 2.0, 2.5, 3.0])


def test_windows_never_cross_trajectories():
    a = Trajectory(np.zeros(5, int), np.zeros((5, 2)))
    b = Trajectory(np.ones(6, int), np.ones((6, 2)))
    windows = suffix_windows([a, b], m=2)
    assert len(windows) == 2 + 3
    np.testing.assert_array_equal(windows.trajectory, [0, 0, 1, 1, 1])
    np.testing.assert_array_equal(windows.successor, [1, -1, 3, 4, -1])
    assert windows.observations.shape == (5, 4, 2)
    assert windows.labels is None


def test_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    trajectories = [
        Trajectory(rng.integers(6, size=n), rng.normal(size=(n, 4)), rng.normal(size=n))
        for n in (12, 30)
    ]
    path = tmp_path / "trace.npz"
    save_trajectories(path, trajectories, metadata={"seed": 3})
    loaded = load_trajectories(path)
    assert len(loaded) == 2
    for original, copy in zip(trajectories, loaded, strict=True):
        np.testing.assert_array_equal(original.actions, copy.actions)
        np.testing.assert_array_equal(original.observations, copy.observations)
        np.testing.assert_array_equal(original.labels, copy.labels)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"actions": [0.5, 1.0], "observations": [1, 2]}, TypeError, "actions must hold integers"),
        ({"actions": [0, -1], "observations": [1, 2]}, ValueError, "actions must be >= 0"),
        ({"actions": [0, 1], "observations": [1, 2, 3]}, ValueError, r"shape \(2,\)"),
        ({"actions": [0, 1], "observations": [[np.nan], [1.0]]}, ValueError, "finite"),
        ({"actions": [0, 1], "observations": [0.1, 0.2]}, TypeError, "must be integers"),
        ({"actions": [0, 1], "observations": [1, 2], "labels": [1.0]}, ValueError, "2 rows"),
        (
            {"actions": np.array([], int), "observations": np.array([], int)},
            ValueError,
            "non-empty",
        ),
    ],
)
def test_bad_trajectories(kwargs, error, match):
    with pytest.raises(error, match=match):
        Trajectory(**kwargs)


def test_bad_windows_and_files(tmp_path):
    short = Trajectory([0, 1, 0], [1, 2, 3])
    with pytest.raises(ValueError, match="no trajectory has 2m=10 steps"):
        suffix_windows(short, 5)
    with pytest.raises(ValueError, match="m=0"):
        suffix_windows(short, 0)
    with pytest.raises(TypeError, match="list of Trajectory"):
        suffix_windows([], 1)
    with pytest.raises(FileNotFoundError, match="no trajectory file"):
        load_trajectories(tmp_path / "missing.npz")


def test_continuous_actions(tmp_path):
    # joint-space motor commands (paper 001): 2-D action vectors
    commands = np.linspace(0.0, 1.0, 12).reshape(4, 3)
    trajectory = Trajectory(commands, np.zeros((4, 2)))
    assert not trajectory.discrete_actions and Trajectory([0, 1], [1, 2]).discrete_actions
    np.testing.assert_array_equal(trajectory.actions, commands)
    save_trajectories(tmp_path / "arm.npz", [trajectory])
    np.testing.assert_array_equal(load_trajectories(tmp_path / "arm.npz")[0].actions, commands)
    with pytest.raises(ValueError, match="finite"):
        Trajectory([[0.0], [np.inf]], np.zeros((2, 1)))
    with pytest.raises(ValueError, match="same action shape"):
        suffix_windows([trajectory, Trajectory(np.zeros((4, 2)), np.zeros((4, 2)))], m=1)
    from psrcore.tpsr import TPSR

    with pytest.raises(TypeError, match="TPSR needs discrete actions"):
        TPSR().fit(trajectory)


def test_stack_padded_zero_pads_to_the_longest():
    arrays = [np.arange(6).reshape(3, 2), np.array([[7, 8]]), np.zeros((0, 2), dtype=int)]
    padded = stack_padded(arrays)
    assert padded.shape == (3, 3, 2) and padded.dtype == arrays[0].dtype
    np.testing.assert_array_equal(padded[0], arrays[0])
    np.testing.assert_array_equal(padded[1], [[7, 8], [0, 0], [0, 0]])
    np.testing.assert_array_equal(padded[2], 0)


def test_data_seed_order_is_a_seeded_permutation_of_the_pool():
    pool = [Trajectory(np.zeros(3, int), np.full(3, i)) for i in range(40)]
    drawn = {seed: [int(t.observations[0]) for t in data_seed_order(pool, seed)] for seed in (0, 1)}
    assert sorted(drawn[0]) == list(range(40))  # every episode once
    assert drawn[0] == [int(t.observations[0]) for t in data_seed_order(pool, 0)]  # reproducible
    assert drawn[0] == np.random.default_rng(0).permutation(40).tolist()
    # two seeds' halves of the pool share about half their episodes, not all of them
    assert 5 <= len(set(drawn[0][:20]) & set(drawn[1][:20])) <= 15
    with pytest.raises(TypeError, match="non-empty list of Trajectory"):
        data_seed_order([], 0)

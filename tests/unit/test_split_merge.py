"""Split and merge moves (psrcore.split_merge) and the split-started IO-HMM fit."""

# ruff: noqa: E741  (O is the observation matrix, the papers' symbol)

import numpy as np
import pytest

from psrcore import baum_welch
from psrcore.adapters import long_run_belief
from psrcore.data import Trajectory
from psrcore.domains.pomdp_file import load_domain
from psrcore.iohmm import IOHMM
from psrcore.split_merge import merge_candidates, merge_states, split_candidates, split_state
from psrcore.utils import make_rng

START = np.array([0.5, 0.3, 0.2])
T = np.array(
    [
        [[0.8, 0.1, 0.1], [0.2, 0.6, 0.2], [0.3, 0.3, 0.4]],
        [[0.1, 0.2, 0.7], [0.5, 0.25, 0.25], [0.05, 0.9, 0.05]],
    ]
)
O = np.array([[[0.9, 0.1], [0.3, 0.7], [0.5, 0.5]], [[0.2, 0.8], [0.6, 0.4], [0.75, 0.25]]])


def _batch(n_steps=400):
    rng = np.random.default_rng(3)
    pieces = baum_welch.chunks(
        [Trajectory(rng.integers(2, size=n_steps), rng.integers(2, size=n_steps))], 100
    )
    return baum_welch.Batch(pieces, 2, 2)


@pytest.mark.parametrize("state", [0, 2])
def test_split_shares_the_transitions_into_the_state_and_copies_it_jittered(state):
    start, grown, O_grown = split_state((START, T, O), state, np.random.default_rng(0))
    assert grown.shape == (2, 4, 4) and O_grown.shape == (2, 4, 2) and start.shape == (4,)
    for array in (start, grown, O_grown):
        np.testing.assert_allclose(array.sum(axis=-1), 1.0)
    others = [s for s in range(3) if s != state]
    # every old state reaches the pair as it reached the state; the rest is untouched
    np.testing.assert_allclose(grown[:, :3, state] + grown[:, :3, 3], T[:, :, state])
    np.testing.assert_array_equal(grown[:, :3][:, :, others], T[:, :, others])
    np.testing.assert_array_equal(O_grown[:, :3], O)
    assert start[state] == start[3] == START[state] / 2
    share = grown[:, others, state] / T[:, others, state]
    assert ((share >= 0.3) & (share <= 0.7)).all()
    stay = np.stack([grown[:, state, state], grown[:, 3, 3]], 1) / grown[:, [state, 3]][
        :, :, [state, 3]
    ].sum(axis=2)
    assert ((stay >= 0.5) & (stay <= 0.9)).all()  # each copy keeps most of the pair's mass
    # the copy: the original's laws times factors in [0.8, 1.2], renormalised
    lumped = np.concatenate([grown[:, 3, :3], grown[:, 3, 3:]], axis=1)
    lumped[:, state] += lumped[:, 3]
    for ratio in (lumped[:, :3] / T[:, state], O_grown[:, 3] / O[:, state]):  # per action
        assert (ratio.max(axis=1) / ratio.min(axis=1) <= 1.2 / 0.8 + 1e-12).all()
        assert not np.allclose(ratio, 1.0)


def test_merging_an_exact_copy_gives_back_the_model_and_its_likelihood():
    start, grown, O_grown = split_state((START, T, O), 1, np.random.default_rng(1))
    grown[:, 3], O_grown[:, 3] = grown[:, 1], O_grown[:, 1]  # the copy unjittered: lumpable
    batch = _batch()
    log_likelihood = baum_welch.e_step((START, T, O), batch)[0]
    copied = (start, grown, O_grown)
    assert baum_welch.e_step(copied, batch)[0] == pytest.approx(log_likelihood, rel=1e-12)
    merged = merge_states(copied, 1, 3, np.array([1.0, 2.0, 3.0, 4.0]))
    for got, expected in zip(merged, (START, T, O), strict=True):
        np.testing.assert_allclose(got, expected, rtol=1e-12)


def test_merge_averages_by_occupancy_and_receives_both_states_transitions():
    occupancy = np.array([3.0, 1.0, 4.0])
    start, merged, O_merged = merge_states((START, T, O), 0, 2, occupancy)
    np.testing.assert_allclose(start, [0.7, 0.3])
    # leaving: 3/7 of state 0's row and 4/7 of state 2's, columns 0 and 2 summed
    row = (3 * T[:, 0] + 4 * T[:, 2]) / 7
    np.testing.assert_allclose(merged[:, 0], np.stack([row[:, 0] + row[:, 2], row[:, 1]], 1))
    np.testing.assert_allclose(merged[:, 1], np.stack([T[:, 1, 0] + T[:, 1, 2], T[:, 1, 1]], 1))
    np.testing.assert_allclose(O_merged[:, 0], (3 * O[:, 0] + 4 * O[:, 2]) / 7)
    np.testing.assert_allclose(merged.sum(axis=-1), 1.0)


def test_the_state_standing_for_two_is_the_first_split_candidate():
    # cheese's two dead ends (states 8 and 9) emit alike and differ in where north leads
    # (to 5 or to 7): lumped into one, the lumped state (8; 10 becomes 9) mixes them
    domain = load_domain("cheese")
    train = domain.sample(2000, make_rng(400, 0))
    batch = baum_welch.Batch(baum_welch.chunks([train], 200), domain.n_actions, 7)
    truth = (long_run_belief(domain), domain.T, domain.O)
    occupancy = baum_welch.state_posteriors(truth, batch).sum(axis=0)
    lumped = merge_states(truth, 8, 9, occupancy)
    assert split_candidates(lumped, batch, 1).tolist() == [8]
    assert len(split_candidates(lumped, batch, 20)) == 10


def test_the_least_occupied_state_is_a_merge_candidate_with_its_closest_state():
    start, T_grown, O_grown = split_state((START, T, O), 1, np.random.default_rng(1))
    T_grown[:, 3], O_grown[:, 3] = T_grown[:, 1], O_grown[:, 1]  # a lumpable copy of 1
    start, T_grown, O_grown = split_state((start, T_grown, O_grown), 0, np.random.default_rng(2))
    T_grown[:, 4], O_grown[:, 4] = 0.2, 0.5  # state 4 leaves and emits uniformly
    T_grown[:, :, 4] = 1e-6  # and is almost never entered
    T_grown /= T_grown.sum(axis=-1, keepdims=True)
    batch = _batch()
    pairs, occupancy = merge_candidates((start, T_grown, O_grown), batch, 1)
    # the copy overlaps most (0.967); the nearly empty state joins its closest, state 1 (0.936)
    assert pairs == [(1, 3), (1, 4)] and np.argmin(occupancy) == 4
    np.testing.assert_allclose(occupancy.sum(), batch.valid.sum())
    assert merge_candidates((start, T_grown, O_grown), batch, 2)[0] == [(1, 3), (1, 4)]


def test_split_start_reaches_the_true_models_likelihood_where_random_starts_do_not():
    # cheese (11 states, near-deterministic), 2000 steps: the maximum-likelihood fit is at
    # least as likely as the generating parameters. Measured over data seeds 0-4: split
    # -34.7/-40.9/-29.3/-44.5/-49.6 nats against the truth's -51.8/-62.1/-53.0/-64.3/-73.4;
    # five random starts -132.1/-112.9/-94.1/-109.9/-124.4.
    domain = load_domain("cheese")
    train = domain.sample(2000, make_rng(400, 0))
    batch = baum_welch.Batch(baum_welch.chunks([train], 200), domain.n_actions, 7)
    true = baum_welch.e_step((long_run_belief(domain), domain.T, domain.O), batch)[0]
    split = IOHMM(domain.n_states, random_state=0, n_observations=7).fit(train)
    assert split.log_likelihood_ >= true
    random = IOHMM(domain.n_states, init="random", n_restarts=5, random_state=0).fit(train)
    assert random.log_likelihood_ < true - 50

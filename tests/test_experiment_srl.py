"""The state-representation evaluation of paper 002 on workbench data (psrcore.experiments.srl)."""

import numpy as np
import pandas as pd
import pytest

from psrcore.data import Trajectory
from psrcore.experiments.srl import (
    METHODS,
    METRICS,
    history_inputs,
    learned_representations,
    score_rows,
    split_episodes,
    summarise_scores,
)


def _walks(n_walks=6, n_steps=40, seed=0):
    """A point moved left/right (actions 0/1) seen through a noisy 5-D linear projection."""
    rng = np.random.default_rng(seed)
    projection = rng.normal(size=(1, 5))
    walks = []
    for _ in range(n_walks):
        actions = rng.integers(2, size=n_steps)
        position = np.cumsum(np.where(actions == 1, 0.1, -0.1)) + rng.uniform(-1, 1)
        observations = position[:, None] @ projection + 0.01 * rng.normal(size=(n_steps, 5))
        walks.append(Trajectory(actions, observations, position))
    return walks


def test_history_inputs_stack_one_hot_actions_and_observations_by_hand():
    trajectory = Trajectory([0, 1, 1], [[10.0], [20.0], [30.0]], [1.0, 2.0, 3.0])
    inputs = history_inputs(trajectory, window=2, n_actions=2)
    # rows: (a_{t-1} one-hot, o_{t-1}, a_t one-hot, o_t) for t = 1, 2
    np.testing.assert_array_equal(inputs.X, [[1, 0, 10, 0, 1, 20], [0, 1, 20, 0, 1, 30]])
    np.testing.assert_array_equal(inputs.ground_truth, [[2.0], [3.0]])
    np.testing.assert_array_equal(inputs.actions, [1, 1])
    np.testing.assert_array_equal(inputs.steps, [1, 2])
    np.testing.assert_array_equal(inputs.episode_starts, [True, False])


def test_history_inputs_mark_each_trajectory_start_and_skip_short_ones():
    walks = _walks(n_walks=3, n_steps=5)
    short = Trajectory([0], [[0.0] * 5], [0.0])
    inputs = history_inputs([*walks, short], window=3, n_actions=2)
    assert inputs.X.shape == (9, 3 * (2 + 5))
    np.testing.assert_array_equal(np.flatnonzero(inputs.episode_starts), [0, 3, 6])


@pytest.mark.parametrize("window", [0, 1.5, True])
def test_bad_window_is_named(window):
    with pytest.raises(ValueError, match="window="):
        history_inputs(_walks(1), window=window)


def test_split_keeps_the_last_fraction_for_scoring():
    walks = _walks(n_walks=4)
    fit, evaluate = split_episodes(walks, 0.25)
    assert fit == walks[:3] and evaluate == walks[3:]
    with pytest.raises(ValueError, match="eval_fraction=0.1"):
        split_episodes(walks, 0.1)


def test_ground_truth_is_the_floor_and_the_table_has_every_method():
    fit, evaluate = (history_inputs(part, 2, n_actions=2) for part in split_episodes(_walks(), 0.5))
    psr = (fit.X[:, :3] @ np.ones((3, 4)), evaluate.X[:, :3] @ np.ones((3, 4)))
    states, fits = learned_representations(fit, evaluate, 2, random_state=0, psr_states=psr)
    assert list(states) == list(METHODS)
    # both iterative fits end by a criterion (early stopping or tolerance), not the budget
    converged = fits[fits["metric"] == "fit_converged"].set_index("method")["value"]
    assert converged.to_dict() == {"autoencoder": 1.0, "robotic_priors": 1.0}
    assert (fits[fits["metric"] == "fit_iterations"]["value"] >= 1).all()
    assert all(s.shape[0] == len(evaluate.X) for s in states.values())
    assert states["psr"].shape[1] == 2  # reduced by PCA from 4
    scores = score_rows(states, evaluate.ground_truth, k=3, n_neighbors=6)
    table = scores.pivot(index="method", columns="metric", values="value")
    assert table.loc["ground_truth", "knn_mse"] == table["knn_mse"].min()
    assert table.loc["ground_truth", "gtc"] == pytest.approx(1.0)
    assert table.loc["ground_truth", "nieqa_local"] == pytest.approx(0.0, abs=1e-8)
    # the walk is linear in the observations: the supervised forest and PCA both find it
    assert table.loc["supervised", "gtc"] > 0.95
    assert table.loc["pca", "gtc"] > 0.9


def test_summary_gives_a_cell_per_method_and_metric_with_intervals():
    tidy = pd.DataFrame(
        [
            ("toy", method, metric, seed, float(seed + index))
            for index, method in enumerate(("pca", "ground_truth"))
            for metric in METRICS
            for seed in (0, 1, 2)
        ],
        columns=["data", "method", "metric", "seed", "value"],
    )
    summary, table = summarise_scores(tidy)
    assert list(table["method"]) == ["ground_truth", "pca"]  # METHODS order
    row = summary.query("method == 'pca' and metric == 'knn_mse'").iloc[0]
    assert row["mean"] == pytest.approx(1.0) and row["low"] < 1.0 < row["high"]
    # the t interval of (0, 1, 2) is [-1.48, 3.48]: GTC's is cut to its range [0, 1]
    gtc = summary.query("method == 'pca' and metric == 'gtc'").iloc[0]
    assert (gtc["low"], gtc["high"]) == (0.0, 1.0)
    assert table.columns.tolist() == ["data", "method", *METRICS, "flag"]
    assert (table["flag"] == "").all()


def test_a_fit_that_did_not_converge_is_a_flagged_row():
    tidy = pd.DataFrame(
        [("toy", method, metric, seed, 1.0) for method in ("pca", "autoencoder")
         for metric in METRICS for seed in (0, 1, 2)]
        + [("toy", "autoencoder", "fit_converged", seed, float(seed != 1)) for seed in (0, 1, 2)],
        columns=["data", "method", "metric", "seed", "value"],
    )  # fmt: skip
    _, table = summarise_scores(tidy)
    flags = table.set_index("method")["flag"]
    assert flags["autoencoder"] == "NOT CONVERGED in 1 of 3 seeds" and flags["pca"] == ""

"""The state-representation evaluation of paper 002 on workbench data (psrcore.experiments.srl)."""

from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from sklearn.decomposition import PCA

from psrcore.data import Trajectory
from psrcore.experiments.compare_worlds import World
from psrcore.experiments.srl import (
    METHODS,
    METRICS,
    ON_INVALID,
    REPRESENTATIONS,
    catalogue_methods,
    check_config,
    check_methods,
    combine_methods,
    compare_model_files,
    fit_prefix,
    history_inputs,
    learned_representations,
    psr_point,
    psr_states,
    psr_training,
    run_catalogue_point,
    run_point,
    score_rows,
    selection_point,
    summarise_scores,
    sweep,
    whitened,
)
from psrcore.metrics import knn_mse
from psrcore.models import fit_model, make_estimator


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


def _halves(walks):
    """The first half of the walks to fit on, the rest to score (a training and a test split)."""
    return walks[: len(walks) // 2], walks[len(walks) // 2 :]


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


def test_ground_truth_is_the_floor_and_the_table_has_every_method():
    fit, evaluate = (history_inputs(part, 2, n_actions=2) for part in _halves(_walks()))
    psr = (fit.X[:, :3] @ np.ones((3, 4)), evaluate.X[:, :3] @ np.ones((3, 4)))
    states, fits = learned_representations(fit, evaluate, 2, random_state=0, psr_states=psr)
    assert list(states) == list(REPRESENTATIONS)
    # the chance row: the PSR's states in another order
    assert not np.array_equal(states["chance"], states["psr"])
    np.testing.assert_array_equal(np.sort(states["chance"], axis=0), np.sort(states["psr"], axis=0))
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


TPSR_MODEL = {"window": 2, "n_centers": 12, "n_symbols": 4, "n_observation_centers": 4,
              "decay": 0.5, "subsequence_length": 2}  # fmt: skip
TPSR_SETTINGS = {"features": "string", "n_components": 2}
HSEPSR_MODEL = {"ridge": 1e-3}
HSEPSR_SETTINGS = {"rank": 20, "n_components": 2}


def _fitted_psr(data, walks, seed=0):
    """The data set's PSR as its experiment's fit rule would give it (the catalogue's)."""
    if data == "inhand":
        params = {**TPSR_MODEL, "rank": TPSR_SETTINGS["n_components"]}
        return make_estimator(f"tpsr_{TPSR_SETTINGS['features']}", params, seed).fit(walks)
    params = {"rank": HSEPSR_SETTINGS["rank"], **HSEPSR_MODEL}
    return make_estimator("hsepsr", params, seed).fit(walks)


def _jittered(walks, seed=1):
    """The walks with continuous actions (a jittered step command), as the arm's HSE-PSR takes."""
    jitter = np.random.default_rng(seed).normal(0, 0.1, (len(walks), len(walks[0]), 1))
    return [Trajectory(t.actions[:, None] + noise, t.observations, t.labels)
            for t, noise in zip(walks, jitter, strict=True)]  # fmt: skip


def test_fit_prefix_keeps_the_episodes_of_the_first_samples_by_hand():
    # lengths 5, 1, 3, 6 with window 2 hold 4, 0, 2, 5 histories: cumulative 4, 4, 6, 11
    walks = [_walks(1, n, seed=n)[0] for n in (5, 1, 3, 6)]
    assert [len(fit_prefix(walks, 2, n)) for n in (1, 4, 5, 6, 7, 11, 12)] == [1, 1, 3, 3, 4, 4, 4]
    assert fit_prefix(walks, 2, None) is walks


@pytest.mark.parametrize("data", ["inhand", "wam"])
def test_batched_psr_states_are_the_per_trajectory_filter(data):
    walks = _walks(n_walks=5, n_steps=30)
    if data == "wam":
        walks = _jittered(walks)
    window, on_invalid = (1 if data == "wam" else 2), ON_INVALID[data]
    psr = _fitted_psr(data, walks[:3])
    # the per-step reference: each trajectory filtered alone, one update per step
    reference = np.concatenate([psr.filter(t, on_invalid=on_invalid)[window - 1 :] for t in walks])
    batched = psr_states(psr, walks, window, on_invalid)
    # the bound psr_states' docstring states: round-off of the batched products only
    np.testing.assert_allclose(batched, reference, rtol=0, atol=1e-9 * np.abs(reference).max())


def test_points_split_by_method_join_into_the_whole_point():
    walks = _walks(n_walks=8, n_steps=30)
    args = ("inhand", walks[:6], walks[6:], TPSR_SETTINGS, _fitted_psr("inhand", walks[:6]), 0,
            3, 6, 70)  # fmt: skip
    scores, states = run_point(*args)
    parts = [run_point(*args, methods=[method]) for method in METHODS[::-1]]
    joined_scores, joined_states = combine_methods(parts)
    pd.testing.assert_frame_equal(joined_scores, scores)
    assert list(joined_states) == list(states) == list(REPRESENTATIONS)
    for method in REPRESENTATIONS:
        np.testing.assert_array_equal(joined_states[method], states[method])
    # fit rows come last, as one call orders them
    assert list(scores["metric"].iloc[-4:]) == ["fit_converged", "fit_iterations"] * 2
    with pytest.raises(ValueError, match="method 'pca' is in more than one part"):
        combine_methods([parts[0], *parts[2:4], parts[2]])


def test_psr_states_of_a_point_are_its_filtered_prefix_reduced_by_pca():
    # max_fit_samples=70 of 30 histories per episode: only the first 3 fit episodes are
    # filtered, and PCA (rank 20 -> 2) is fitted on their first 70 states
    walks = _jittered(_walks(n_walks=8, n_steps=30))
    fit, evaluate = walks[:6], walks[6:]
    psr = _fitted_psr("wam", fit)
    _, states = run_point("wam", fit, evaluate, HSEPSR_SETTINGS, psr, 0, 3, 6, 70, methods="psr")
    fit_states, eval_states = (np.concatenate([psr.filter(t) for t in part])
                               for part in (fit, evaluate))  # fmt: skip
    expected = PCA(2, random_state=0).fit(fit_states[:70]).transform(eval_states)
    assert states["psr"].shape == (len(eval_states), 2)
    np.testing.assert_allclose(states["psr"], expected, rtol=0, atol=1e-7 * np.abs(expected).max())


@pytest.mark.parametrize(
    ("methods", "match"),
    [(["pca", "pca"], "distinct"), (["lle"], "distinct members"), ([], "at least one")],
)
def test_bad_methods_are_named(methods, match):
    with pytest.raises(ValueError, match=match):
        check_methods(methods)
    fit, evaluate = (history_inputs(p, 2, n_actions=2) for p in _halves(_walks()))
    with pytest.raises(ValueError, match="psr_states is None"):
        learned_representations(fit, evaluate, 2, random_state=0, methods=["psr"])


def test_whitened_knn_mse_ignores_an_invertible_map_of_the_states():
    rng = np.random.default_rng(0)
    states, truth = rng.normal(size=(300, 3)), rng.normal(size=(300, 2))
    truth[:, 0] += 3 * states[:, 0]  # the first state axis carries the truth
    mapped = states @ np.array([[5.0, 1.0, 0.0], [0.0, 0.1, 2.0], [0.3, 0.0, 20.0]]) + 7.0
    assert knn_mse(mapped, truth, k=5) != pytest.approx(knn_mse(states, truth, k=5))
    assert knn_mse(whitened(mapped), truth, k=5) == pytest.approx(
        knn_mse(whitened(states), truth, k=5)
    )
    white = whitened(np.column_stack([states, states[:, :1] * 2]))  # a dependent column
    assert white.shape == (300, 3)
    np.testing.assert_allclose(np.cov(white, rowvar=False), np.eye(3), atol=1e-9)


def test_the_psr_takes_its_experiments_validation_choice():
    config = {
        "inhand": {"features": ["rbf", "string"], "ranks": [5], "n_windows": [656, 1312],
                   "seeds": [0, 1]},
        "wam": {"methods": ["hsepsr", "nn"], "ranks": [1000], "train_sizes": [7500, 30000],
                "seeds": [0, 1, 2]},
        "srl": {"inhand": {"features": "string", "n_components": 5}, "wam": {"rank": 1000}},
    }  # fmt: skip
    assert selection_point("inhand", 1, config) == {
        "features": "string", "rank": 5, "n_windows": 1312, "seed": 1
    }  # fmt: skip
    assert selection_point("wam", 2, config) == {
        "method": "hsepsr", "train_size": 30000, "rank": 1000, "seed": 2
    }  # fmt: skip
    # an srl seed is a data seed: one the experiment lacks has no PSR or data of its own
    with pytest.raises(ValueError, match=r"srl.seeds holds 4, which must be one of wam.seeds"):
        selection_point("wam", 4, config)
    config["srl"]["inhand"]["n_components"] = 3
    with pytest.raises(ValueError, match=r"srl.inhand.n_components=3 must be one of inhand.ranks"):
        selection_point("inhand", 0, config)


def test_every_method_of_a_seed_fits_on_that_seeds_psr_data():
    pool = [Trajectory(np.zeros(20, int), np.full(20, i)) for i in range(8)]
    inhand = psr_training("inhand", pool, {"seed": 3, "n_windows": 24}, SimpleNamespace(window=2))
    # 17 windows of length 4 per 20-step episode: one whole episode and 7 windows of the next
    assert [len(t) for t in inhand] == [20, 10]
    order = np.random.default_rng(3).permutation(8)[:2]
    assert [int(t.observations[0]) for t in inhand] == order.tolist()
    wam = psr_training("wam", pool, {"seed": 3, "train_size": 50}, None)
    assert [int(t.observations[0]) for t in wam] == np.random.default_rng(3).permutation(8)[
        :3
    ].tolist()
    assert [len(t) for t in wam] == [20, 20, 10]
    with pytest.raises(ValueError, match="data='arm' must be one of"):
        psr_training("arm", pool, {"seed": 0}, None)


def test_progress_counts_every_stage_to_the_total():
    calls = []
    walks = _walks(n_walks=4, n_steps=20)
    args = ("inhand", walks[:3], walks[3:], TPSR_SETTINGS, _fitted_psr("inhand", walks[:3]), 0,
            3, 6, 40)  # fmt: skip
    run_point(*args, progress=lambda done, total: calls.append((done, total)), methods=["psr"])
    assert calls[-1][0] == calls[-1][1] == len(calls)


def test_compare_models_with_a_state_that_run_on_the_world_are_srl_methods():
    models = ["tpsr_indicator", "nn", "memoryless", "exact", "hsepsr", "kernel_regression"]
    assert catalogue_methods(models, "wam") == ["compare_tpsr_indicator", "compare_hsepsr"]


def test_a_compare_model_is_scored_on_the_samples_the_psr_is_scored_on():
    walks = _jittered(_walks(n_walks=8, n_steps=30))
    fit, evaluate = walks[:6], walks[6:]
    params = {"hsepsr_rank": 20, "action_symbols": 4, "observation_components": 2}
    model, _ = fit_model("hsepsr", World("walks", fit, [], []), params, 0)
    args = (fit, evaluate, HSEPSR_SETTINGS, _fitted_psr("wam", fit), 0, 3, 6, 70)
    scores, states = run_catalogue_point("wam", "compare_hsepsr", model, *args)
    _, psr = run_point("wam", *args, methods="psr")
    assert states["compare_hsepsr"].shape == psr["psr"].shape  # the same samples, reduced alike
    # the filtered states of the compare run (every step's: window 1), PCA-reduced on fit's
    run_fit, run_eval = (np.concatenate(model.run(part).states) for part in (fit, evaluate))
    expected = PCA(2, random_state=0).fit(run_fit[:70]).transform(run_eval)
    np.testing.assert_allclose(states["compare_hsepsr"], expected, atol=1e-9)
    assert list(scores["metric"]) == list(METRICS) and scores["value"].notna().all()
    assert set(scores["method"]) == {"compare_hsepsr"} and set(scores["data"]) == {"wam"}
    unfitted, none = run_catalogue_point("wam", "compare_hsepsr", None, *args, reason="no fit")
    assert none == {} and unfitted["value"].isna().all() and len(unfitted) == len(METRICS)


def _srl_config():
    """A small config: srl's data sets, the experiments they take their PSRs from, compare."""
    return {
        "inhand": {"features": ["rbf", "string"], "ranks": [3], "n_windows": [40, 80],
                   "seeds": [0, 1]},
        "wam": {"methods": ["hsepsr"], "ranks": [20], "train_sizes": [100], "seeds": [0, 1]},
        "compare": {"worlds": ["tiger", "wam"], "models": ["hsepsr", "nn", "exact"],
                    "seeds": [0, 1], "wam": {"train_sizes": [50, 100]}},
        "srl": {"seeds": [0, 1], "inhand": {"features": "string", "n_components": 3},
                "wam": {"rank": 20}},
    }  # fmt: skip


def test_the_srl_sweep_and_its_checks_come_from_the_module():
    config = _srl_config()
    swept = sweep(config)
    assert swept.test.values.tolist() == [["inhand", 0], ["inhand", 1], ["wam", 0], ["wam", 1]]
    methods = swept.named["methods"]
    # paper 002's methods everywhere; compare's stateful hsepsr on its world, the arm's
    assert methods.groupby(["data", "seed"]).size().tolist() == [6, 6, 7, 7]
    assert set(methods["method"]) - set(METHODS) == {"compare_hsepsr"}
    assert swept.named["figure"].values.tolist() == [["inhand", 0], ["wam", 0]]
    assert psr_point(config, "wam", 1) == {
        "method": "hsepsr", "train_size": 100, "rank": 20, "seed": 1, "variant": "selected"
    }  # fmt: skip
    assert compare_model_files(config, "wam", "compare_hsepsr", "1") == [
        "results/models/compare/world~wam/model~hsepsr/train_size~100/seed~1/model.npz"
    ]
    assert compare_model_files(config, "wam", "pca", "1") == []
    # srl's seeds are data seeds: compare's models of each are scored on its worlds
    config["srl"]["seeds"] = [0, 7]
    with pytest.raises(ValueError, match=r"srl.seeds=7 must be one of compare.seeds=\[0, 1\]"):
        check_config(config)
    # with no compare model on srl's data, each seed must still be one of its experiments'
    config["compare"]["worlds"] = ["tiger"]
    with pytest.raises(ValueError, match=r"srl.seeds holds 7, which must be one of inhand.seeds"):
        check_config(config)
    config["srl"]["seeds"] = [1]
    config["srl"]["wam"]["rank"] = 30
    with pytest.raises(ValueError, match=r"srl.wam.rank=30 must be one of wam.ranks=\[20\]"):
        check_config(config)

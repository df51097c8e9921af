"""The arm + depth camera experiment (paper 001) on a synthetic lagged arm, no Drake."""

import copy

import numpy as np
import pandas as pd
import pytest

from psrcore.baselines import NearestNeighbor
from psrcore.data import Trajectory
from psrcore.experiments.wam import (
    METHODS,
    MM2_PER_M2,
    check_config,
    error_table,
    evaluate,
    figure_images,
    figure_point,
    filter_starts,
    fit_method,
    per_start_metrics,
    seed_training,
    splits,
    start_points,
    summarise_metrics,
    summarise_steps,
    sweep,
    training_prefix,
    window_length,
)

N_PIXELS = 12
STEPS = {"filter_steps": 6, "burn_in": 4, "predict_steps": 5}
POINT = {"method": "hsepsr", "train_size": 200, "rank": 30, "seed": 0}


def _arm(n_steps, seed):
    """A joint tracking random 2-D commands with a lag, seen as a blob on a 12-pixel line."""
    rng = np.random.default_rng(seed)
    actions = np.repeat(rng.uniform(-1, 1, size=(n_steps // 5 + 1, 2)), 5, axis=0)[:n_steps]
    angle = np.zeros(n_steps)
    for t in range(1, n_steps):
        angle[t] = 0.7 * angle[t - 1] + 0.3 * actions[t].sum()
    pixels = np.linspace(-2, 2, N_PIXELS)
    depth = 1.5 - 0.5 * np.exp(-((pixels - angle[:, None]) ** 2) / 0.2)
    depth += 0.01 * rng.standard_normal(depth.shape)
    return Trajectory(actions, depth.astype(np.float32), angle[:, None])


@pytest.fixture(scope="module")
def chunks():
    return [_arm(120, seed) for seed in range(3)]


@pytest.fixture(scope="module")
def model(chunks):
    return fit_method("hsepsr", chunks[:2], 30, {"ridge": 1e-3, "bandwidth": "median"}, 0)


def test_each_seed_trains_on_its_own_chunks_of_the_pool(chunks):
    drawn = {s: seed_training(chunks, {"seed": s, "train_size": 150}) for s in range(6)}
    assert all([len(t) for t in train] == [120, 30] for train in drawn.values())
    firsts = {
        s: next(i for i, c in enumerate(chunks) if np.array_equal(c.labels, t[0].labels))
        for s, t in drawn.items()
    }
    assert firsts[0] == np.random.default_rng(0).permutation(3)[0]
    assert len(set(firsts.values())) > 1  # the seeds do not all start from one chunk


def test_training_prefix_cuts_the_last_chunk(chunks):
    prefix = training_prefix(chunks, 150)
    assert [len(t) for t in prefix] == [120, 30]
    np.testing.assert_array_equal(prefix[1].labels, chunks[1].labels[:30])
    assert [len(t) for t in training_prefix(chunks, 121)] == [120]  # 1-frame piece dropped
    with pytest.raises(ValueError, match="n_frames=400 must be in"):
        training_prefix(chunks, 400)


def test_start_points_fit_their_chunk_and_are_deterministic():
    lengths, length = [30, 10, 50], 12
    starts = start_points(lengths, 20, length, seed=3)
    assert starts.shape == (20, 2)
    assert set(starts[:, 0]) <= {0, 2}  # chunk 1 is shorter than a window
    assert np.all(starts[:, 1] + length <= np.asarray(lengths)[starts[:, 0]])
    assert len({tuple(s) for s in starts}) == 20  # without replacement
    np.testing.assert_array_equal(starts, start_points(lengths, 20, length, seed=3))
    assert not np.array_equal(starts, start_points(lengths, 20, length, seed=4))
    assert len(start_points([12, 13], 5, 12, seed=0)) == 5  # 3 windows: with replacement
    with pytest.raises(ValueError, match="holds 12 frames"):
        start_points([5, 11], 3, 12, seed=0)


def test_window_length():
    assert window_length(100, 100, 100) == 200
    assert window_length(100, 0, 50) == 100


def test_a_baseline_that_predicts_the_truth_scores_zero(chunks):
    tests = chunks[2:]
    truth = NearestNeighbor().fit(tests[0].actions, tests[0].observations)
    # every 5-step command block is unique, so 1-NN returns the first frame of each block
    blocks = np.repeat(np.arange(0, 120, 5), 5)
    exact = Trajectory(tests[0].actions, tests[0].observations[blocks])
    starts = start_points([120], 4, window_length(**STEPS), seed=0)
    errors = evaluate("nn", truth, [exact], starts, **STEPS)
    assert list(errors) == ["nn"]
    assert errors["nn"]["filtering"].shape == (4, 6)
    assert errors["nn"]["prediction"].shape == (4, 5)
    assert np.all(errors["nn"]["filtering"] == 0) and np.all(errors["nn"]["prediction"] == 0)


def test_baseline_errors_are_the_frames_mean_square_in_mm2(chunks):
    tests = chunks[1:]
    starts = np.array([[0, 3], [1, 7]])
    zeros = NearestNeighbor().fit(tests[0].actions, np.zeros((120, N_PIXELS)))
    errors = evaluate("kernel_regression", zeros, tests, starts, **STEPS)
    frame = [(t.observations.astype(float) ** 2).mean(axis=1) * MM2_PER_M2 for t in tests]
    np.testing.assert_allclose(errors["kernel_regression"]["filtering"][1], frame[1][7:13])
    np.testing.assert_allclose(errors["kernel_regression"]["prediction"][0], frame[0][7:12])


def _per_step(model, trajectory, n_steps, burn_in):
    """Per-step reference of filter_starts: both predicts, then the update, step by step."""
    state, burn_state = model.initial_state(), model.initial_state()
    predictions = {mode: [] for mode in ("expected", "map")}
    for step in range(n_steps):
        action, observation = trajectory.actions[step], trajectory.observations[step]
        for mode, rows in predictions.items():
            rows.append(model.predict(state, action, mode=mode))
        state = model.update(state, action, observation)
        if step + 1 == burn_in:
            burn_state = state
    return {mode: np.array(rows) for mode, rows in predictions.items()}, burn_state


def _per_start_errors(model, tests, starts, filter_steps, burn_in, predict_steps):
    """The per-start loop evaluate ran before batching, on the per-step reference."""
    errors = {mode: {"filtering": [], "prediction": []} for mode in ("expected", "map")}
    future = slice(burn_in, burn_in + predict_steps)
    for chunk, offset in starts:
        piece = Trajectory(tests[chunk].actions[offset:], tests[chunk].observations[offset:])
        predictions, state = _per_step(model, piece, max(filter_steps, burn_in), burn_in)
        for mode in errors:
            truth = piece.observations[:filter_steps].astype(float)
            errors[mode]["filtering"].append(
                ((predictions[mode][:filter_steps] - truth) ** 2).mean(axis=1) * MM2_PER_M2
            )
            long_range = model.predict_sequence(state, piece.actions[future], mode=mode)
            truth = piece.observations[future].astype(float)
            errors[mode]["prediction"].append(((long_range - truth) ** 2).mean(axis=1) * MM2_PER_M2)
    return errors


def test_filter_starts_equals_the_per_step_predict_and_update(model, chunks):
    """One prior per step for both modes and the update == two predicts and an update.

    Up to summation order (float32 images): 1e-5 relative on the predictions, 1e-6 on the
    states (HSEPSR.filter_predictors_many).
    """
    pieces, n_steps, burn_in = chunks[1:], 12, 5
    predictions, burn_states = filter_starts(model, pieces, n_steps, burn_in)
    for i, piece in enumerate(pieces):
        reference, burn_state = _per_step(model, piece, n_steps, burn_in)
        np.testing.assert_allclose(predictions["expected"][i], reference["expected"], rtol=1e-5)
        assert np.mean(np.all(predictions["map"][i] == reference["map"], axis=1)) >= 0.9
        np.testing.assert_allclose(burn_states[i], burn_state, rtol=0, atol=1e-6)
    _, stationary = filter_starts(model, pieces, 3, burn_in=0)
    np.testing.assert_array_equal(stationary, [model.initial_state()] * 2)


def test_batched_evaluation_matches_the_per_start_loop(model, chunks):
    """evaluate (all start points at once) == the per-start loop, up to summation order.

    Float32 images: expected-mode errors agree to 1e-5 relative; MAP picks the same
    training frames but for float32 near-ties (HSEPSR.filter_predictors_many).
    """
    starts = start_points([120, 120], 8, window_length(**STEPS), seed=1)
    batched = evaluate("hsepsr", model, chunks[1:], starts, **STEPS)
    loop = _per_start_errors(model, chunks[1:], starts, **STEPS)
    for phase in ("filtering", "prediction"):
        np.testing.assert_allclose(
            batched["hsepsr_expected"][phase], loop["expected"][phase], rtol=1e-5
        )
        same = batched["hsepsr_map"][phase] == np.array(loop["map"][phase])
        assert same.mean() >= 0.95


def test_hsepsr_tables_have_the_right_shapes(model, chunks):
    starts = start_points([120], 3, window_length(**STEPS), seed=0)
    errors = evaluate("hsepsr", model, chunks[2:], starts, **STEPS)
    assert set(errors) == set(METHODS["hsepsr"])
    table = error_table(errors, starts, POINT)
    assert list(table.columns[:5]) == ["experiment", "method", "train_size", "rank", "seed"]
    assert len(table) == 2 * 3 * (6 + 5)
    assert table["value"].notna().all() and (table["value"] >= 0).all()
    metrics = per_start_metrics(table)
    assert len(metrics) == 2 * 4 * 3  # predictors x metrics x starts
    late = metrics.query("metric == 'filtering_late_mse_mm2' and method == 'hsepsr_map'")
    by_hand = table.query("phase == 'filtering' and step > 3 and method == 'hsepsr_map'")
    np.testing.assert_allclose(late["value"], by_hand.groupby("start")["value"].mean())
    summary = summarise_metrics(metrics)
    assert len(summary) == 2 * 4 and (summary["n"] == 3).all()
    assert (summary["ci95_low"] <= summary["mean"]).all()
    steps = summarise_steps(table)
    assert len(steps) == 2 * (6 + 5)


def test_summaries_pool_start_points_and_seeds():
    rows = pd.DataFrame(
        {
            "method": "nn",
            "train_size": 10,
            "rank": 0,
            "seed": [0, 0, 1, 1],
            "start": [0, 1, 0, 1],
            "metric": "filtering_mse_mm2",
            "value": [1.0, 2.0, 3.0, 4.0],
        }
    )
    summary = summarise_metrics(rows)
    assert summary["n"].item() == 4 and summary["mean"].item() == 2.5


def test_figure_images(model, chunks):
    images = figure_images(
        model, chunks[2:], (0, 5), [1, 2, 4], [3, 20], burn_in=4, predict_steps=5
    )
    assert images["fig4_expected"].shape == (2, N_PIXELS) == images["fig4_map"].shape
    np.testing.assert_array_equal(images["fig4_actual"], chunks[2].observations[[2, 19]])
    assert images["fig5c_expected"].shape == (3, N_PIXELS) == images["fig5d_expected"].shape
    np.testing.assert_array_equal(images["fig5d_actual"], chunks[2].observations[[9, 10, 12]])
    assert all(v.dtype != np.float64 for v in images.values())


def test_fit_method_rejects_unknown_methods(chunks):
    with pytest.raises(ValueError, match="method='svm' must be one of"):
        fit_method("svm", chunks[:1], 0, {}, 0)


# a config section of the shape of config/config.yaml's, small: 2 x 60 training frames
CONFIG = {
    "wam": {
        "data": {"seed": 7, "validation_seed": 1007, "test_seed": 2007, "chunk_frames": 60,
                 "train_chunks": 2, "validation_chunks": 1, "test_chunks": 3},
        "methods": ["hsepsr", "kernel_regression", "nn"],
        "train_sizes": [50, 100],
        "ranks": [10, 20],
        "seeds": [0, 1],
        "model": {"ridge": 1e-3},
        "tune": {"observation_ridge": [1e-3, 1e-6]},
        "paper_rules": ["observation_ridge"],
        "evaluation": {"seed": 0, "n_starts": 3, "filter_steps": 10, "burn_in": 10,
                       "predict_steps": 10},
        "figures": {"train_size": 100, "rank": 20, "seed": 1, "fig4_steps": [5, 30],
                    "image_steps": [1, 2, 4, 8]},
    }
}  # fmt: skip


def _config(path, value):
    """CONFIG with ``wam.<path>`` (keys) set to ``value``."""
    config = copy.deepcopy(CONFIG)
    *parents, last = path
    node = config["wam"]
    for key in parents:
        node = node[key]
    node[last] = value
    return config


def test_sweep_points_per_method_variant_and_candidate():
    swept = sweep(CONFIG)
    test = swept.test
    assert list(test.columns) == ["method", "train_size", "rank", "seed", "variant"]
    # HSE-PSR: 2 sizes x 2 ranks x 2 seeds x (selected, paper_observation_ridge); each
    # baseline: 2 sizes x rank 0 x 2 seeds, selected only (the paper rule is HSE-PSR's)
    assert test["method"].value_counts().to_dict() == {"hsepsr": 16, "kernel_regression": 4,
                                                        "nn": 4}  # fmt: skip
    assert set(test.loc[test["method"] != "hsepsr", "rank"]) == {0}
    assert set(test["variant"]) == {"selected", "paper_observation_ridge"}
    assert test.iloc[0].tolist() == ["hsepsr", 50, 10, 0, "selected"]
    validation = swept.validation
    assert list(validation.columns) == ["method", "train_size", "rank", "seed", "observation_ridge"]
    assert len(validation) == 16 and set(validation["method"]) == {"hsepsr"}
    assert swept.named["figure"].to_dict("records") == [figure_point(CONFIG["wam"])]
    assert figure_point(CONFIG["wam"]) == {"method": "hsepsr", "train_size": 100, "rank": 20,
                                           "seed": 1, "variant": "selected"}  # fmt: skip


def test_splits_give_each_split_its_world_seed_and_chunks():
    assert splits(CONFIG["wam"]) == {"train": (7, 2), "validation": (1007, 1), "test": (2007, 3)}


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (["tune", "observation_ridge"], [0], "candidate 0 must be a number > 0"),
        (["paper_rules"], ["decay"], "wam.paper_rules: 'decay' must be one of"),
        (["data", "test_seed"], 7, r"wam test seeds \[7, 8\) overlap the train seeds"),
        (["train_sizes"], [50, 500], r"wam.train_sizes=500 must be <= 120"),
        (["evaluation", "predict_steps"], 55, r"burn_in \+ predict_steps\)=65 must be <= wam.d"),
        (["figures", "image_steps"], [1, 16], r"wam.figures.image_steps=\[1, 16\] must be <= 10"),
        (["figures", "fig4_steps"], [5, 61], r"wam.figures.fig4_steps=\[5, 61\] must be <= 60"),
        (["figures", "rank"], 30, r"wam.figures.rank=30 must be one of wam.ranks=\[10, 20\]"),
        (["figures", "seed"], 2, r"wam.figures.seed=2 must be one of wam.seeds"),
        (["methods"], ["nn"], r"wam.methods=\['nn'\] must include 'hsepsr'"),
    ],
)
def test_check_config_names_the_bad_key(path, value, message):
    config = _config(path, value)
    with pytest.raises(ValueError, match=message):
        check_config(config)
    with pytest.raises(ValueError, match=message):
        sweep(config)

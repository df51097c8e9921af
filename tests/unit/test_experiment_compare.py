"""The comparison matrix's cells against known answers: exact filters, references, reasons."""

import numpy as np
import pandas as pd
import pytest

from psrcore.adapters import (
    COUNTED_PSEUDO_COUNT,
    CountedFilter,
    Memoryless,
    long_run_belief,
    open_loop_starts,
)
from psrcore.artifacts import load_model, save_model
from psrcore.data import Trajectory
from psrcore.domains.pomdp_file import load_domain
from psrcore.encodings import Encodings
from psrcore.experiments import compare, compare_sweep
from psrcore.experiments.compare import NO_MODEL
from psrcore.experiments.compare_worlds import World, pomdp_world, segments, training_prefix
from psrcore.models import fit_model
from psrcore.utils import make_rng

KNN = {"k": 3, "n_queries": 300}
PARAMS = {"window": 2, "n_centers": 60, "rank": 2, "hsepsr_rank": 50, "test_length": 1}


def _domain_world(name, n_train):
    domain = load_domain(name)
    splits = {
        split: domain.sample(n, make_rng(seed))
        for split, (seed, n) in {"validation": (2, 600), "test": (3, 1500)}.items()
    }
    splits["train"] = {0: domain.sample(n_train, make_rng(1))}
    return pomdp_world(name, domain, splits, segment_steps=50).training(0, n_train)


@pytest.fixture(scope="module")
def tiger():
    return _domain_world("tiger", 20000)


@pytest.fixture(scope="module")
def cheese():
    return _domain_world("cheese", 20000)


def _values(rows):
    return dict(zip(rows["metric"], rows["value"], strict=True))


def _reasons(rows):
    return dict(zip(rows["metric"], rows["reason"], strict=True))


def test_long_run_belief_of_a_two_state_chain_is_its_stationary_distribution():
    # P(0 -> 1) = 0.3, P(1 -> 0) = 0.1: stationary (0.25, 0.75), whatever the action
    class Chain:
        n_states, n_actions = 2, 2
        start = np.array([1.0, 0.0])
        T = np.array([[[0.7, 0.3], [0.1, 0.9]]] * 2)

    np.testing.assert_allclose(long_run_belief(Chain()), [0.25, 0.75], atol=2e-3)


def test_segments_and_training_prefix_cut_in_order():
    long = Trajectory(np.arange(10) % 2, np.arange(10) % 3, labels=np.arange(10))
    pieces = segments([long, long], 4)
    assert [p.labels.tolist() for p in pieces] == [[0, 1, 2, 3], [4, 5, 6, 7]] * 2
    assert len(segments([long], 4, max_segments=1)) == 1
    prefix = training_prefix([long, long], 13)
    assert [len(p) for p in prefix] == [10, 3]
    with pytest.raises(ValueError, match="train_size=21"):
        training_prefix([long, long], 21)
    with pytest.raises(ValueError, match="segment of 11 steps"):
        segments([long], 11)


def test_exact_filter_is_at_zero_distance_and_memoryless_at_ratio_one(tiger):
    exact = _values(compare.evaluate_cell("exact", tiger, PARAMS, 0, tiger.test, KNN))
    assert exact["tv_exact"] == pytest.approx(0.0, abs=1e-12)
    assert exact["restart_rate"] == 0.0
    # listening informs about the tiger: the exact filter beats the action alone
    assert exact["normalised_error"] < 0.99
    memoryless = _values(compare.evaluate_cell("memoryless", tiger, PARAMS, 0, tiger.test, KNN))
    assert memoryless["normalised_error"] == pytest.approx(1.0)
    assert memoryless["tv_exact_ratio"] == pytest.approx(1.0)


def test_counted_filter_counts_the_hidden_states_on_the_domains_support():
    tiger = load_domain("tiger")  # states left, right; actions listen, open-left, open-right
    # hidden states after each step: listen in state 0 (hear 0, 0, 1), open-left -> state 1
    run = Trajectory([0, 0, 0, 1], [0, 0, 1, 0], labels=[0, 0, 0, 1])
    counted = CountedFilter(tiger).fit([run]).domain
    e = COUNTED_PSEUDO_COUNT
    # T[listen, 0, :]: listening keeps the state, so 0 -> 1 is off the support and stays 0
    np.testing.assert_allclose(counted.T[0, 0], [1.0, 0.0])
    # T[open-left, 0, :]: one 0 -> 1 step; opening resets to either state (both on support)
    np.testing.assert_allclose(counted.T[1, 0], [e / (1 + 2 * e), (1 + e) / (1 + 2 * e)])
    np.testing.assert_allclose(counted.T[2, 1], [0.5, 0.5])  # never seen: uniform on support
    # O[listen, 0, :]: heard 0 twice and 1 once (the first step counts: its state is known)
    np.testing.assert_allclose(counted.O[0, 0], [(2 + e) / (3 + 2 * e), (1 + e) / (3 + 2 * e)])
    np.testing.assert_allclose(counted.O[1, 1], [(1 + e) / (1 + 2 * e), e / (1 + 2 * e)])
    assert (counted.T[tiger.T == 0] == 0).all() and (counted.O[tiger.O == 0] == 0).all()


def test_counted_filter_nears_the_exact_filter_with_data(tiger):
    rows = [compare.evaluate_cell("counted", tiger, PARAMS, 0, tiger.test, KNN)]
    short = _domain_world("tiger", 2000)
    rows.append(compare.evaluate_cell("counted", short, PARAMS, 0, short.test, KNN))
    ratios = [_values(r)["tv_exact_ratio"] for r in rows]
    assert ratios[0] < ratios[1] < 1.0
    assert compare.cannot_run("counted", "inhand") == NO_MODEL


def test_memoryless_of_tiger_is_the_per_action_frequency(tiger):
    model = Memoryless(Encodings(tiger, 0)(False)).fit(tiger.train)
    train = tiger.train[0]
    listen = tiger.domain.actions.index("listen")
    at_listen = train.observations[train.actions == listen]
    expected = np.bincount(at_listen, minlength=2) / len(at_listen)
    np.testing.assert_allclose(model.table_[listen], expected)


@pytest.mark.parametrize("model", ["tpsr_string", "tpsr_rbf", "tpsr_indicator", "hsepsr"])
def test_psrs_on_cheese_are_far_closer_to_the_exact_filter_than_memoryless(cheese, model):
    params = {**PARAMS, "rank": 8, "n_centers": 150, "test_length": 2, "bandwidth": 1.0}
    rows = compare.evaluate_cell(model, cheese, params, 0, cheese.test, KNN)
    values = _values(rows)
    assert values["tv_exact_ratio"] < 0.5, values
    assert values["normalised_error"] < 1.0
    assert np.isfinite(values["state_knn_mse"]) and np.isfinite(values["fit_seconds"])


def test_predictions_of_discrete_observations_are_distributions(tiger):
    for name in ("hsepsr", "kernel_regression", "nn", "tpsr_rbf"):
        model, _ = fit_model(name, tiger, PARAMS, 0)
        run = model.run(tiger.test[:3])
        predicted = np.concatenate(run.predictions)
        finite = predicted[np.all(np.isfinite(predicted), axis=1)]
        assert finite.shape[1] == tiger.domain.n_observations
        np.testing.assert_allclose(finite.sum(axis=1), 1.0, err_msg=name)
        assert (finite >= 0).all()


def test_history_free_models_and_unknown_worlds_have_reasons_not_gaps(tiger):
    rows = compare.evaluate_cell("nn", tiger, PARAMS, 0, tiger.test, KNN)
    assert np.isnan(_values(rows)["state_knn_mse"])
    assert _reasons(rows)["state_knn_mse"] == compare.NO_STATE
    simulated = World("sim", tiger.train, tiger.validation, tiger.test)
    rows = compare.evaluate_cell("exact", simulated, PARAMS, 0, simulated.test, KNN)
    assert rows["value"].isna().all() and (rows["reason"] == NO_MODEL).all()
    assert compare.cannot_run("exact", "wam") == NO_MODEL
    assert compare.cannot_run("exact", "pomdp") is None
    cells = [{"world": "wam", "model": "exact", "train_size": 10, "reason": NO_MODEL}]
    table = compare.reason_rows(cells, seeds=[0, 1])
    assert len(table) == 2 * len(compare.METRICS) and table["value"].isna().all()
    assert sorted(set(table["seed"])) == [0, 1]


def _continuous_world(rng, n_steps=600):
    """A linear system driven by 2-D actions, observed in noise: memory helps."""

    def trajectory(n):
        actions = rng.normal(size=(n, 2))
        state, observations = np.zeros(2), np.empty((n, 2))
        for t, action in enumerate(actions):
            state = 0.9 * state + 0.5 * action
            observations[t] = state + 0.1 * rng.normal(size=2)
        return Trajectory(actions, observations, labels=observations.copy())

    train = [trajectory(n_steps)]
    return World("linear", train, segments([trajectory(200)], 50), segments([trajectory(200)], 50))


def test_continuous_actions_enter_tpsr_and_memoryless_as_symbols():
    world = _continuous_world(np.random.default_rng(0))
    params = {**PARAMS, "rank": 3, "action_symbols": 4, "n_symbols": 4, "n_observation_centers": 6}
    rows = compare.evaluate_cell("tpsr_string", world, params, 0, world.test, KNN)
    values, reasons = _values(rows), _reasons(rows)
    assert np.isfinite(values["normalised_error"]) and values["prediction_error"] > 0
    assert reasons["tv_exact"] == NO_MODEL
    model, _ = fit_model("memoryless", world, params, 0)
    encoding = model.encoding
    symbols = encoding.symbolizer.predict(world.train[0].actions)
    expected = world.train[0].observations[symbols == 0].mean(axis=0)
    np.testing.assert_allclose(model.table_[0], expected)


def test_a_shared_training_set_scores_as_separate_fits():
    """Candidates sharing encodings and reference runs get the rows of their own fits."""
    world = _continuous_world(np.random.default_rng(1))
    params = {**PARAMS, "rank": 3, "action_symbols": 4, "n_symbols": 4, "n_observation_centers": 6,
              "observation_components": 1}  # fmt: skip
    shared = compare.TrainingSet(world, 0, world.test)
    for name, rank in [("tpsr_rbf", 2), ("tpsr_rbf", 3), ("memoryless", 3)]:
        settings = {**params, "rank": rank}
        alone = _values(compare.evaluate_cell(name, world, settings, 0, world.test, KNN))
        together = _values(shared.evaluate(name, settings, KNN))
        for metric in set(alone) - {"fit_seconds", "ms_per_step"}:
            np.testing.assert_array_equal(together[metric], alone[metric], err_msg=metric)
    # one k-means of the actions and one PCA serve every candidate
    first, second = shared.encodings(False, 4, 1), shared.encodings(False, 4, 1)
    assert first.symbolizer is second.symbolizer and first.projection is second.projection
    assert first.projection.n_components_ == 1
    memoryless = shared.reference_run("memoryless", params)
    assert shared.reference_run("memoryless", params) is memoryless


def test_summary_keeps_reasons_and_averages_over_seeds():
    rows = pd.DataFrame(
        {
            "world": "w",
            "model": ["m", "m", "m", "m"],
            "train_size": 10,
            "seed": [0, 1, 0, 1],
            "metric": ["normalised_error", "normalised_error", "tv_exact", "tv_exact"],
            "value": [0.2, 0.4, np.nan, np.nan],
            "reason": [np.nan, np.nan, NO_MODEL, NO_MODEL],
        }
    )
    summary = compare.summarise(rows)
    error = summary[summary["metric"] == "normalised_error"].iloc[0]
    assert error["mean"] == pytest.approx(0.3) and error["n"] == 2
    assert summary.loc[summary["metric"] == "tv_exact", "reason"].iloc[0] == NO_MODEL


def test_each_seed_of_a_classic_domain_trains_on_its_own_sample():
    domain = load_domain("tiger")
    samples = {seed: domain.sample(50, make_rng(seed)) for seed in (0, 1)}
    held_out = domain.sample(40, make_rng(9))
    world = pomdp_world(
        "tiger", domain, {"train": samples, "validation": held_out, "test": held_out}, 20
    )
    for seed in (0, 1):
        cell = world.training(seed, 30)
        np.testing.assert_array_equal(cell.train[0].observations, samples[seed].observations[:30])
    with pytest.raises(ValueError, match="seed=2 has no training sample"):
        world.training(2, 30)


def test_each_seed_of_a_drake_world_draws_its_own_episodes_from_the_pool():
    pool = [Trajectory(np.zeros(10, int), np.full(10, i)) for i in range(6)]
    world = World("inhand", pool, pool[:1], pool[:1])
    drawn = {s: [int(t.observations[0]) for t in world.training(s, 25).train] for s in (0, 1)}
    assert drawn[0] == np.random.default_rng(0).permutation(6)[:3].tolist()
    assert drawn[0] != drawn[1]
    assert [len(t) for t in world.training(1, 25).train] == [10, 10, 5]


def test_a_cell_without_a_fitted_candidate_reports_why(tiger):
    point = {"world": "tiger", "model": "tpsr_string"}
    fitted = {(100, 0): compare.fit_key(tiger, point, PARAMS, None, 0, 100),
              (200, 0): compare.fit_key(tiger, point, PARAMS, {"rank": 2}, 0, 200)}  # fmt: skip
    assert fitted[100, 0][0] is None and fitted[100, 0][1]["reason"] == compare.NO_CANDIDATE
    rows = compare.run_point(tiger, point, KNN, fitted, {}, [0], [100, 200])
    failed = rows[rows["train_size"] == 100]
    assert failed["value"].isna().all() and (failed["reason"] == compare.NO_CANDIDATE).all()
    assert len(failed) == len(compare.METRICS)
    ran = rows[rows["train_size"] == 200].set_index("metric")
    assert np.isfinite(ran.loc["normalised_error", "value"])


def test_a_point_scores_saved_models_as_it_scores_fresh_fits(tiger, tmp_path, monkeypatch):
    """Fitted once (rule compare_fit): the point on the saved model and saved references
    fits nothing and gives the rows of fitting all three afresh (the timings aside)."""
    loaded = {}
    for name in ("tpsr_indicator", "memoryless", "exact"):
        point = {"world": "tiger", "model": name}
        model, metadata = compare.fit_key(tiger, point, PARAMS, {}, 0, 300)
        save_model(tmp_path / f"{name}.npz", model, metadata)
        loaded[name] = load_model(tmp_path / f"{name}.npz")
    references = {(300, 0): {name: loaded[name][0] for name in ("memoryless", "exact")}}
    point = {"world": "tiger", "model": "tpsr_indicator"}
    fresh = compare.evaluate_cell("tpsr_indicator", tiger.training(0, 300), PARAMS, 0,
                                  tiger.test, KNN, open_loop=True)  # fmt: skip

    def no_refit(*args, **kwargs):
        raise AssertionError("the point fitted a model it was given")

    monkeypatch.setattr(compare, "fit_model", no_refit)
    rows = compare.run_point(tiger, point, KNN, {(300, 0): loaded["tpsr_indicator"]}, references,
                             [0], [300])  # fmt: skip
    monkeypatch.undo()
    timed = rows["metric"].isin(["fit_seconds", "ms_per_step"])
    assert loaded["tpsr_indicator"][1]["fit_seconds"] == rows.set_index("metric").loc[
        "fit_seconds", "value"]  # fmt: skip
    kept = ~timed.to_numpy()
    np.testing.assert_array_equal(rows["value"].to_numpy()[kept], fresh["value"].to_numpy()[kept])


def test_validation_scores_every_candidate_at_every_training_size(tiger):
    point = {"world": "tiger", "model": "tpsr_indicator"}
    rows = compare.run_validation(tiger, point, PARAMS, KNN, {"rank": [2, 3]}, [0], [300, 600])
    scores = rows[rows["metric"] == "normalised_squared_error"]
    assert sorted(zip(scores["train_size"], scores["rank"], strict=True)) == [
        (300, 2), (300, 3), (600, 2), (600, 3)
    ]  # fmt: skip
    assert set(rows["method"]) == {"tpsr_indicator"}


def test_selection_sees_every_training_size():
    metric = compare.DECLARATION.metric(compare.DECLARATION.selection_metric)
    assert metric.where is None  # a query here would drop training sizes from selection
    assert compare.DECLARATION.inner_axes == ("train_size",)


def test_open_loop_one_step_ahead_is_the_filters_next_prediction(cheese):
    exact, _ = fit_model("exact", cheese, PARAMS, 0)
    run = exact.run(cheese.test)
    ahead = exact.open_loop(cheese.test, run, horizon=3, stride=10)
    starts = open_loop_starts(cheese.test, 3, 10)
    assert len(ahead) == len(starts) and starts[0] == (0, 9)
    # k = 1: the belief after step t through a_{t+1} is the filter's prediction of o_{t+1}
    expected = np.stack([run.predictions[i][t + 1] for i, t in starts])
    np.testing.assert_allclose(ahead[:, 0], expected, atol=1e-12)
    np.testing.assert_allclose(ahead.sum(axis=2), 1.0)
    # further ahead the prediction forgets the history: closer to the memoryless one
    memoryless, _ = fit_model("memoryless", cheese, PARAMS, 0)
    blind = memoryless.open_loop(cheese.test, memoryless.run(cheese.test), 3, 10)
    gaps = 0.5 * np.abs(ahead - blind).sum(axis=2).mean(axis=0)
    assert gaps[0] > gaps[2]


def test_open_loop_ratios_are_zero_for_the_exact_filter_and_one_for_memoryless(tiger):
    names = compare.OPEN_LOOP_METRICS
    for model, expected in (("exact", 0.0), ("memoryless", 1.0)):
        rows = compare.evaluate_cell(model, tiger, PARAMS, 0, tiger.test, KNN, open_loop=True)
        values = _values(rows)
        np.testing.assert_allclose([values[n] for n in names], expected, atol=1e-12)
    rows = compare.evaluate_cell("counted", tiger, PARAMS, 0, tiger.test, KNN)  # validation
    assert set(_reasons(rows)[n] for n in names) == {compare.NOT_ON_VALIDATION}


def test_an_open_loop_start_whose_state_turns_invalid_is_nan_not_the_whole_cell(tiger):
    """A model whose marginalised state fails from some starts: those starts only are NaN."""
    from psrcore.adapters import ProtocolModel, Run
    from psrcore.exceptions import InvalidStateError

    class FailsFromOddStarts:
        def initial_state(self):
            return np.zeros(1)

        def predict(self, state, action):
            return np.array([0.5, 0.5])

        def predict_sequence_many(self, states, actions, predictors):
            raise InvalidStateError("one of the starts fails")

        def predict_sequence(self, state, actions):
            if state[0] % 2:
                raise InvalidStateError("normaliser <= 0")
            return np.full((len(actions), 2), 0.5)

    segments = tiger.test[:2]
    states = [np.arange(len(s), dtype=float)[:, None] for s in segments]
    run = Run([], states, [], 0.0)
    model = ProtocolModel(FailsFromOddStarts(), Encodings(tiger, 0)(False))
    predicted = model.open_loop(segments, run, horizon=3, stride=10)
    # starts t = 9, 19, ...: every state is odd, so every start is NaN, and no error escapes
    assert np.isnan(predicted).all() and predicted.shape == (len(predicted), 3, 2)
    states = [np.arange(1, len(s) + 1, dtype=float)[:, None] for s in segments]  # even at t=9
    predicted = model.open_loop(segments, Run([], states, [], 0.0), horizon=3, stride=10)
    np.testing.assert_allclose(predicted, 0.5)


def _compare_config(**changes):
    """A small config: tiger and the arm world, a learned model and the references."""
    section = {
        "worlds": ["tiger", "wam"], "models": ["tpsr_string", "memoryless", "exact"],
        "seeds": [0, 1], "tune": {"rank": [2, 3]},
        "pomdp": {"train_sizes": [100, 200], "data": {
            "seed": 40, "validation_seed": 50, "test_seed": 60, "validation_steps": 100,
            "test_steps": 100}},
        "wam": {"train_sizes": [50]}, "inhand": {"train_sizes": [40]},
    }  # fmt: skip
    section.update(changes)
    return {"compare": section, "wam": {"data": {"train_chunks": 2, "chunk_frames": 60}}}


def test_the_cells_and_their_files_come_from_the_module():
    config = _compare_config()
    swept = compare_sweep.sweep(config)
    # every world x model but the exact filter on the arm world (no known POMDP)
    assert swept.test.values.tolist() == [
        ["tiger", "tpsr_string"], ["tiger", "memoryless"], ["tiger", "exact"],
        ["wam", "tpsr_string"], ["wam", "memoryless"],
    ]  # fmt: skip
    assert swept.validation.values.tolist() == [["tiger", "tpsr_string"], ["wam", "tpsr_string"]]
    section = config["compare"]
    assert compare_sweep.skipped_cells(section) == [
        {"world": "wam", "model": "exact", "train_size": 50, "reason": NO_MODEL}
    ]
    assert compare_sweep.fit_keys(section, "tiger") == [(100, 0), (100, 1), (200, 0), (200, 1)]
    assert compare_sweep.model_files(section, "wam", "exact") == []
    assert compare_sweep.model_files(section, "wam", "tpsr_string") == [
        f"results/models/compare/world~wam/model~tpsr_string/train_size~50/seed~{s}/model.npz"
        for s in (0, 1)
    ]
    arm = {"train": ["a.npz"]}
    assert compare_sweep.data_files(section, "wam", {"wam": {"split_data": arm}}) is arm
    folder = "results/compare/data/tiger"
    assert compare_sweep.data_files(section, "tiger", {}) == {
        "train": [f"{folder}/train~0.npz", f"{folder}/train~1.npz"],
        "validation": [f"{folder}/validation~0.npz"],
        "test": [f"{folder}/test~0.npz"],
    }
    assert compare_sweep.sample_seed(section, "train", "1") == 41
    assert compare_sweep.validation_seeds(section) == [0]


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"tune": {"rank": [0]}}, "compare.tune.rank: candidate 0 must be an integer >= 1"),
        ({"worlds": ["tiger", "mars"]}, "compare.worlds='mars' must be one of the shipped"),
        ({"models": ["oracle"]}, "compare.models='oracle' must be one of the catalogue's"),
        ({"tune": {}}, "compare.tune.rank is missing: model 'tpsr_string' is tuned on it"),
        ({"validation_seeds": [5]}, r"compare.validation_seeds=5 must be one of compare.seeds"),
        ({"wam": {"train_sizes": [121]}}, r"compare.wam.train_sizes=121 must be <= 120 \(the"),
        ({"pomdp": {"train_sizes": [100], "data": {
            "seed": 40, "validation_seed": 50, "test_seed": 40, "validation_steps": 100,
            "test_steps": 100}}}, r"compare test seeds \[40, 41\) overlap the train seeds"),
        ({"seeds": [0, 10]}, r"compare validation seeds \[50, 51\) overlap the train seeds"),
    ],
)  # fmt: skip
def test_a_bad_compare_config_is_named_before_any_job(changes, match):
    with pytest.raises(ValueError, match=match):
        compare_sweep.sweep(_compare_config(**changes))


def test_the_training_sizes_of_a_drake_world_are_bounded_by_its_recorded_steps():
    config = {"inhand": {"data": {"train_chunks": 1, "episodes_per_chunk": 2,
                                  "actions_per_episode": 20}}}  # fmt: skip
    assert compare_sweep.drake_train_steps(config, "inhand") == 40
    config = _compare_config(worlds=["inhand"], models=["memoryless"]) | config
    config["compare"]["inhand"]["train_sizes"] = [41]
    with pytest.raises(ValueError, match=r"compare.inhand.train_sizes=41 must be <= 40"):
        compare_sweep.check_config(config)

"""The model catalogue: one place builds every model, and a new model needs only its entry."""

import re
from pathlib import Path

import numpy as np
import pytest

from psrcore import models
from psrcore.adapters import Memoryless
from psrcore.baselines import KernelRegression, NearestNeighbor
from psrcore.data import Trajectory
from psrcore.domains.pomdp_file import load_domain
from psrcore.exceptions import NotApplicableError, UnknownModelError
from psrcore.experiments import compare
from psrcore.experiments.compare_worlds import KIND_TRAITS, World, pomdp_world, segments
from psrcore.models import Hyperparameter, ModelEntry, fit_model, model_entry, register
from psrcore.utils import make_rng
from psrcore.utils.validation import is_positive_integer

KNN = {"k": 3, "n_queries": 200}
BUILT_IN = ("tpsr_string", "tpsr_rbf", "tpsr_indicator", "hsepsr", "kernel_regression", "nn",
            "ngram", "iohmm", "memoryless", "exact", "counted")  # fmt: skip


@pytest.fixture(scope="module")
def tiger():
    domain = load_domain("tiger")
    splits = {
        "validation": domain.sample(400, make_rng(2)),
        "test": domain.sample(600, make_rng(3)),
    }
    splits["train"] = {0: domain.sample(3000, make_rng(1))}
    return pomdp_world("tiger", domain, splits, segment_steps=50).training(0, 3000)


@pytest.fixture
def catalogue(monkeypatch):
    """The catalogue with room for a test's own entries, restored afterwards."""
    monkeypatch.setattr(models, "_CATALOGUE", dict(models._CATALOGUE))
    return models


def test_every_built_in_model_is_in_the_catalogue_with_its_grid():
    assert models.model_names() == BUILT_IN
    for name in BUILT_IN:
        entry = model_entry(name)
        assert entry.learned == (name not in ("memoryless", "exact", "counted"))
        for parameter in entry.hyperparameters:
            assert len(parameter.grid) >= 2, (name, parameter.name)
            assert all(parameter.is_valid(value) for value in parameter.grid)
        # every learned model is tuned on validation: it declares what
        assert bool(entry.hyperparameters) == entry.learned


def test_an_unknown_model_names_the_catalogue():
    with pytest.raises(UnknownModelError, match=r"model='lstm' must be one of \['tpsr_string'"):
        model_entry("lstm")


def test_a_name_registers_once_and_requirements_are_known(catalogue):
    entry = ModelEntry("toy", "a toy", lambda *args: None)
    assert register(entry) is entry and register(entry) is entry  # the same entry again: fine
    with pytest.raises(ValueError, match="'toy' is registered already"):
        register(ModelEntry("toy", "another toy", lambda *args: None))
    with pytest.raises(ValueError, match="requirement 'images' must be one of"):
        register(ModelEntry("toy2", "", lambda *args: None, requires=("images",)))
    with pytest.raises(TypeError, match="must be a ModelEntry"):
        register({"name": "toy3"})


def test_models_say_on_which_worlds_they_run():
    for name in ("exact", "counted"):
        assert compare.cannot_run(name, "wam") == models.REQUIREMENTS["known_pomdp"]
    for name in BUILT_IN:
        assert compare.cannot_run(name, "pomdp") is None
        # the count models read continuous observations as k-means symbols
        if name not in ("exact", "counted"):
            assert compare.cannot_run(name, "inhand") is None
    assert set(KIND_TRAITS["pomdp"]) == set(models.REQUIREMENTS)


def test_fitting_a_model_that_cannot_run_raises_its_reason(tiger):
    simulated = World("sim", tiger.train, tiger.validation, tiger.test)
    with pytest.raises(NotApplicableError, match="no known POMDP"):
        fit_model("counted", simulated, {}, 0)


def test_a_registered_model_is_in_compares_methods_tunables_and_rows(catalogue, tiger):
    """A toy model (memoryless with a tuned, unused setting) through compare alone."""
    register(
        ModelEntry(
            "toy_memoryless",
            "memoryless, registered by a test",
            lambda world, params, seed, encodings: Memoryless(encodings(False)),
            (Hyperparameter("toy_level", "an integer >= 1", is_positive_integer, (1, 2)),),
        )
    )
    assert "toy_memoryless" in compare.DECLARATION.methods
    assert compare.DECLARATION.tunable("toy_level").methods == ("toy_memoryless",)
    point = {"world": "tiger", "model": "toy_memoryless"}
    rows = compare.run_validation(tiger, point, {}, KNN, {"toy_level": [1, 2]}, [0], [3000])
    scores = rows[rows["metric"] == "normalised_squared_error"]
    assert scores["toy_level"].tolist() == [1, 2]
    np.testing.assert_allclose(scores["value"], 1.0)  # it is the memoryless predictor


def test_a_learned_model_without_its_grid_is_a_config_error():
    section = {"models": ["hsepsr", "memoryless"], "tune": {"hsepsr_rank": [10]}}
    with pytest.raises(
        ValueError, match=r"compare.tune.observation_ridge is missing: model 'hsepsr'"
    ):
        compare.check_models(section)
    compare.check_models({**section, "tune": {"hsepsr_rank": [10], "observation_ridge": [1e-3]}})


@pytest.mark.parametrize("name", ["ngram", "iohmm"])
def test_the_count_baselines_come_closer_to_the_exact_filter_than_memoryless(name):
    domain = load_domain("tiger")
    splits = {
        "validation": domain.sample(100, make_rng(2)),
        "test": domain.sample(2000, make_rng(3)),
    }
    splits["train"] = {0: domain.sample(30000, make_rng(1))}
    world = pomdp_world("tiger", domain, splits, segment_steps=50).training(0, 30000)
    # order 1 and the known 2 states (a look at seeds 1, 3: ratios 0.55 and 0.42)
    rows = compare.evaluate_cell(name, world, {"order": 1, "n_states": "known"}, 0, world.test, KNN)
    values = dict(zip(rows["metric"], rows["value"], strict=True))
    assert values["tv_exact_ratio"] < 0.7, values
    assert 0 < values["log_loss_bits"] < 1.0 and values["floored_share"] == 0.0


def test_log_loss_is_in_bits_and_floors_impossible_outcomes(tiger):
    rows = compare.evaluate_cell("exact", tiger, {}, 0, tiger.test, KNN)
    values = dict(zip(rows["metric"], rows["value"], strict=True))
    # tiger's observations are binary: the exact filter's log-loss is below one bit
    assert 0.0 < values["log_loss_bits"] < 1.0
    predicted = np.array([[0.5, 0.5], [1.0, 0.0], [0.25, 0.75]])
    losses = compare._log_loss(predicted, np.array([0, 1, 1]), discrete=True)
    expected = (1.0 - np.log2(compare.LOG_LOSS_FLOOR) - np.log2(0.75)) / 3
    assert losses["log_loss_bits"][0] == pytest.approx(expected)
    assert losses["floored_share"][0] == pytest.approx(1 / 3)
    assert np.isnan(
        compare._log_loss(predicted, np.zeros((3, 2)), discrete=False)["log_loss_bits"][0]
    )


def test_k_nearest_neighbours_average_the_k_closest_outputs():
    X = np.array([[0.0], [1.0], [2.0], [10.0]])
    y = np.array([1.0, 2.0, 4.0, 8.0])
    np.testing.assert_allclose(NearestNeighbor().fit(X, y).predict([[0.9]]), [2.0])
    np.testing.assert_allclose(NearestNeighbor(n_neighbors=3).fit(X, y).predict([[0.9]]), [7 / 3])
    with pytest.raises(ValueError, match="n_neighbors=0 must be >= 1"):
        NearestNeighbor(n_neighbors=0).fit(X, y)


def test_kernel_regression_scales_its_width():
    X, y = np.arange(6.0)[:, None], np.arange(6.0)
    plain = KernelRegression(bandwidth=2.0).fit(X, y)
    assert KernelRegression(bandwidth=2.0, bandwidth_scale=0.5).fit(X, y).bandwidth_ == 1.0
    assert plain.bandwidth_ == 2.0
    with pytest.raises(ValueError, match=r"bandwidth_scale=0 must be in \(0"):
        KernelRegression(bandwidth_scale=0).fit(X, y)


def test_catalogue_models_fit_trajectories_of_the_world(tiger):
    """Each learned model fits through its entry and predicts distributions of tiger."""
    params = {"rank": 2, "window": 2, "n_centers": 30, "hsepsr_rank": 30, "order": 1,
              "n_states": "known", "n_neighbors": 5}  # fmt: skip
    segments = [Trajectory(s.actions, s.observations, s.labels) for s in tiger.test[:2]]
    for name in BUILT_IN:
        model, _ = fit_model(name, tiger, params, 0)
        run = model.run(segments)
        predicted = np.concatenate(run.predictions)
        finite = predicted[np.all(np.isfinite(predicted), axis=1)]
        assert finite.shape[1] == 2, name
        np.testing.assert_allclose(finite.sum(axis=1), 1.0, err_msg=name)


def test_no_experiment_calls_a_models_constructor():
    """Experiments build models through the catalogue only (make_estimator, fit_model)."""
    needed = {"iohmm": {"n_states": 2}}  # IOHMM has no default number of states
    classes = {
        type(models.make_estimator(name, needed.get(name))).__name__ for name in BUILT_IN[:8]
    }
    classes |= {"Memoryless", "ExactFilter", "CountedFilter", "ProtocolModel"}
    pattern = re.compile(rf"\b({'|'.join(sorted(classes))})\(")
    folder = Path(compare.__file__).parent
    calls = [
        f"{path.name}:{number}: {line.strip()}"
        for path in sorted(folder.glob("*.py"))
        for number, line in enumerate(path.read_text().splitlines(), 1)
        if pattern.search(line)
    ]
    assert len(classes) == 10 and calls == []


def test_count_models_read_continuous_observations_as_symbols():
    """On a linear system observed in noise the n-gram and IO-HMM predict centres' means."""
    rng = np.random.default_rng(0)

    def trajectory(n):
        actions = rng.integers(2, size=n)
        state, observations = 0.0, np.empty((n, 2))
        for t, action in enumerate(actions):
            state = 0.8 * state + (1.0 if action else -1.0)
            observations[t] = [state, -state] + 0.05 * rng.normal(size=2)
        return Trajectory(actions, observations, labels=observations[:, :1].copy())

    pieces = segments([trajectory(600)], 50)
    world = World("linear", [trajectory(3000)], pieces[:4], pieces[4:])
    params = {"order": 2, "n_states": 6, "observation_symbols": 8, "n_restarts": 2}
    for name in ("ngram", "iohmm"):
        model, _ = fit_model(name, world, params, 0)
        assert model.encoding.n_model_symbols == 8
        centres = model.encoding.observation_symbols.cluster_centers_
        predicted = np.concatenate(model.run(world.test).predictions)
        assert predicted.shape[1] == 2 and np.isfinite(predicted).all()
        # every prediction is a mean of the centres: inside their bounding box
        assert (predicted >= centres.min(axis=0) - 1e-9).all()
        assert (predicted <= centres.max(axis=0) + 1e-9).all()
        rows = compare.evaluate_cell(name, world, params, 0, world.test, KNN)
        values = dict(zip(rows["metric"], rows["value"], strict=True))
        assert values["normalised_error"] < 0.5, (name, values)  # history tells the state

"""Fitted models as files: every catalogue model loads back and predicts bit for bit alike."""

import json

import numpy as np
import pytest

from psrcore.artifacts import load_model, save_model
from psrcore.data import Trajectory
from psrcore.domains.pomdp_file import load_domain
from psrcore.exceptions import ArtifactError
from psrcore.experiments.compare_worlds import World, pomdp_world, segments
from psrcore.models import fit_model, import_plugins, model_names
from psrcore.utils import make_rng

PARAMS = {"rank": 2, "window": 2, "n_centers": 30, "hsepsr_rank": 30, "order": 1,
          "n_states": "known", "n_neighbors": 5, "action_symbols": 4, "n_symbols": 4,
          "n_observation_centers": 6, "observation_components": 2}  # fmt: skip


def _tiger():
    domain = load_domain("tiger")
    splits = {"validation": domain.sample(50, make_rng(2)), "test": domain.sample(200, make_rng(3))}
    splits["train"] = {0: domain.sample(1500, make_rng(1))}
    return pomdp_world("tiger", domain, splits, segment_steps=50).training(0, 1500)


def _continuous():
    """2-D actions, 3-D observations of a linear system (k-means symbols, PCA components)."""
    rng = np.random.default_rng(0)
    actions = rng.normal(size=(400, 2))
    observations = np.cumsum(actions @ rng.normal(size=(2, 3)), axis=0) * 0.1
    trajectory = Trajectory(actions, observations, labels=observations[:, :1])
    pieces = segments([trajectory], 50)
    return World("linear", [trajectory], pieces[:2], pieces[2:])


def _same_runs(first, second, segments):
    a, b = first.run(segments), second.run(segments)
    for x, y in zip(a.predictions, b.predictions, strict=True):
        np.testing.assert_array_equal(x, y)
    for x, y in zip(a.states or [], b.states or [], strict=True):
        np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("world", [_tiger(), _continuous()], ids=["tiger", "continuous"])
def test_every_model_loads_back_with_identical_predictions(world, tmp_path):
    for name in model_names():
        try:
            model, _ = fit_model(name, world, PARAMS, 0)
        except ValueError:  # a model that cannot run on the world (its reason is tested apart)
            continue
        path = tmp_path / f"{name}.npz"
        save_model(path, model, {"model": name, "params": PARAMS})
        loaded, metadata = load_model(path)
        assert type(loaded) is type(model) and metadata == {"model": name, "params": PARAMS}
        _same_runs(model, loaded, world.test)


def test_what_needs_pickle_is_refused_and_nothing_is_written(tmp_path):
    path = tmp_path / "bad.npz"
    with pytest.raises(ArtifactError, match=r"model\[0\]: a builtins.function cannot be stored"):
        save_model(path, [lambda: 0])
    with pytest.raises(ArtifactError, match="an object array needs pickle"):
        save_model(path, {"x": np.array([None, 1])})
    assert not path.exists()


def test_a_file_naming_an_untrusted_class_is_not_loaded(tmp_path):
    path = tmp_path / "model.npz"
    save_model(path, {"x": np.arange(3)})
    loaded, _ = load_model(path)
    np.testing.assert_array_equal(loaded["x"], np.arange(3))
    sidecar = json.loads(path.with_suffix(".json").read_text())
    sidecar["metadata"]["structure"] = {"__object__": "os:system", "state": {}}
    path.with_suffix(".json").write_text(json.dumps(sidecar))
    with pytest.raises(ArtifactError, match="'os:system' is not of the trusted packages"):
        load_model(path)
    del sidecar["metadata"]["structure"]
    path.with_suffix(".json").write_text(json.dumps(sidecar))
    with pytest.raises(ArtifactError, match="not a model artifact"):
        load_model(path)


def test_a_plugin_model_is_stored_once_its_module_is_imported_as_a_plugin(tmp_path, monkeypatch):
    (tmp_path / "artifact_plugin_toy.py").write_text(
        "class Toy:\n    def __init__(self):\n        self.weights = [1.5, 2.5]\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    import artifact_plugin_toy

    with pytest.raises(ArtifactError, match="a artifact_plugin_toy.Toy cannot be stored"):
        save_model(tmp_path / "toy.npz", artifact_plugin_toy.Toy())
    import_plugins(["artifact_plugin_toy"])  # what compare.model_plugins does
    save_model(tmp_path / "toy.npz", artifact_plugin_toy.Toy())
    loaded, _ = load_model(tmp_path / "toy.npz")
    assert type(loaded) is artifact_plugin_toy.Toy and loaded.weights == [1.5, 2.5]

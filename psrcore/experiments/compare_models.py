"""The models of the comparison matrix, each run the same way on every world.

Every model is fitted to a world's training steps and then filters each test segment from
its initial state, predicting every observation before it arrives (the model protocol's
``filter_predictors``, :mod:`psrcore.base`). What a model gets is encoded for it here:

* discrete observations enter the HSE-PSR and the regressions one-hot (their expected
  prediction is then a distribution over the symbols), and TPSR through its delta kernel;
* continuous actions (the arm's 7-D joint commands) enter TPSR and the memoryless predictor
  through k-means action symbols (:class:`~psrcore.features.Symbolizer`);
* high-dimensional observations (the arm's depth images) enter TPSR as their leading
  principal components on the training steps (``observation_components``), and its
  predictions are mapped back to images (the map is linear, so the expected observation is
  the map of the expected components); its k-means symbols and centres are then found in a
  few dimensions instead of thousands;
* predictions of discrete observations are distributions over the world's symbols,
  predictions of continuous ones are vectors.

The references are the memoryless predictor (:class:`Memoryless`, the observation's
distribution or mean given only the action) and, where the world is a known POMDP, the exact
Bayes filter (:class:`ExactFilter`) and the Bayes filter of the POMDP counted from the
training run's hidden states (:class:`CountedFilter`): a learner that knew the domain's
structure and saw its hidden states, so the distance to the exact filter that the training
sample leaves any learner.
"""

import time
from dataclasses import dataclass, replace

import numpy as np
from sklearn.decomposition import PCA

from psrcore.baselines import KernelRegression, NearestNeighbor
from psrcore.data import Trajectory
from psrcore.experiments.compare_worlds import long_run_belief
from psrcore.features import Symbolizer
from psrcore.hsepsr import HSEPSR
from psrcore.tpsr import TPSR

__all__ = [
    "MODELS",
    "NO_MODEL",
    "REFERENCES",
    "TPSR_FEATURES",
    "CannotRun",
    "Encodings",
    "Run",
    "fit_model",
]

REFERENCES = ("memoryless", "exact", "counted")
# the references that need a known POMDP
POMDP_REFERENCES = ("exact", "counted")
# TPSR's features per model: paper 000's string kernel, the RBF baseline of its [1], and
# indicators of distinct windows with the scaled Hankel matrix (the consistent spectral
# algorithm of Boots, Siddiqi & Gordon 2011 / Hsu, Kakade & Zhang 2012, psrcore.tpsr)
TPSR_FEATURES = {"tpsr_string": "string", "tpsr_rbf": "rbf", "tpsr_indicator": "delta"}
MODELS = (*TPSR_FEATURES, "hsepsr", "kernel_regression", "nn", *REFERENCES)
NO_MODEL = "no known POMDP: the world is simulated"
# pseudo-count of every transition and observation entry of CountedFilter (Krichevsky-
# Trofimov): no observation the data never showed gets probability 0
_PSEUDO_COUNT = 0.5
# the kernel width of one-hot inputs: different symbols are sqrt(2) apart, so K = e^-4
_ONE_HOT_BANDWIDTH = 0.5


class CannotRun(Exception):
    """A cell of the matrix that cannot run; its message is the table's ``reason``."""


@dataclass
class Run:
    """One model's pass over the test segments.

    ``predictions`` and ``states`` hold one array per segment (NaN rows: restarted steps);
    ``states`` is None for a history-free model.
    """

    predictions: list
    states: list | None
    restarted: list
    seconds: float

    @property
    def n_steps(self):
        return sum(len(p) for p in self.predictions)


def _distribution(values, n_symbols):
    """Predicted one-hot expectations as distributions: clipped at 0, rows sum to 1."""
    values = np.clip(np.asarray(values, dtype=float), 0.0, None)
    padded = np.zeros((len(values), n_symbols))
    padded[:, : values.shape[1]] = values[:, :n_symbols]
    total = padded.sum(axis=1, keepdims=True)
    rows = np.all(np.isfinite(padded), axis=1, keepdims=True) & (total > 0)
    return np.where(rows, padded / np.where(total > 0, total, 1.0), np.nan)


class _Encoding:
    """How a model reads a world: one-hot observations, action symbols, or both as given.

    ``symbolizer`` (fitted k-means action symbols) and ``projection`` (fitted PCA of the
    observations) come from :class:`Encodings`, which fits each once per training set.
    """

    def __init__(self, world, one_hot_observations, symbolizer=None, projection=None):
        self.n_symbols = world.n_observations if world.discrete_observations else None
        self.one_hot = one_hot_observations and self.n_symbols is not None
        self.symbolizer, self.projection = symbolizer, projection

    def trajectory(self, trajectory):
        actions, observations = trajectory.actions, trajectory.observations
        if self.symbolizer is not None:
            actions = self.symbolizer.predict(actions)
        if self.one_hot:
            observations = np.eye(self.n_symbols)[observations]
        if self.projection is not None:
            observations = self.projection.transform(observations)
        return Trajectory(actions, observations, trajectory.labels)

    def prediction(self, values):
        values = np.asarray(values, dtype=float)
        if self.projection is not None:
            rows = np.all(np.isfinite(values), axis=1)
            images = np.full((len(values), self.projection.n_features_in_), np.nan)
            images[rows] = self.projection.inverse_transform(values[rows])
            return images
        if self.n_symbols is None:
            return values
        return _distribution(values, self.n_symbols)


class Encodings:
    """The encodings of one training set and seed; each k-means and PCA fitted once.

    The candidates of a validation job share them (the arm's PCA of 30,000 depth images
    takes seconds, more than a TPSR fit).
    """

    def __init__(self, world, seed):
        self.world, self.seed, self._fitted = world, seed, {}

    def __call__(self, one_hot_observations, action_symbols=None, components=None):
        """The :class:`_Encoding` of the world with these settings."""
        world, symbolizer, projection = self.world, None, None
        if action_symbols and not world.discrete_actions:
            symbolizer = self._fit(("symbols", action_symbols), self._symbolizer)
        if components and not world.discrete_observations:
            projection = self._fit(("components", components), self._projection)
        return _Encoding(world, one_hot_observations, symbolizer, projection)

    def _fit(self, key, fit):
        if key not in self._fitted:
            self._fitted[key] = fit(key[1])
        return self._fitted[key]

    def _symbolizer(self, n_symbols):
        actions = np.concatenate([t.actions for t in self.world.train])
        return Symbolizer(n_symbols, random_state=self.seed).fit(actions)

    def _projection(self, components):
        observations = np.concatenate([t.observations for t in self.world.train])
        if observations.shape[1] <= components:
            return None
        return PCA(components, random_state=self.seed).fit(observations)


class _ProtocolModel:
    """A model of the protocol (:mod:`psrcore.base`) with its encoding of the world."""

    def __init__(self, model, encoding, has_state=True, options=None):
        self.model, self.encoding, self.has_state = model, encoding, has_state
        self.options = options or {}

    def fit(self, train):
        self.model.fit([self.encoding.trajectory(t) for t in train])
        return self

    def run(self, segments):
        """Every segment filtered from the initial state, all at once (the batched form)."""
        start = time.perf_counter()
        predicted, states, restarted = self.model.filter_predictors_many(
            [self.encoding.trajectory(segment) for segment in segments],
            {"prediction": self.options},
            on_invalid="restart",
            return_restarts=True,
            return_states=True,
        )
        predictions = [self.encoding.prediction(values) for values in predicted["prediction"]]
        seconds = time.perf_counter() - start
        return Run(predictions, states if self.has_state else None, restarted, seconds)


class Memoryless:
    """The observation's distribution (discrete) or mean (continuous) given only the action.

    Actions are the world's symbols or the encoding's k-means symbols; an action never seen
    in training gets the distribution or mean over all training steps.
    """

    def __init__(self, encoding):
        self.encoding = encoding

    def fit(self, train):
        steps = [self.encoding.trajectory(t) for t in train]
        actions = np.concatenate([t.actions for t in steps])
        observations = np.concatenate([t.observations for t in steps])
        if self.encoding.n_symbols is not None:
            observations = np.eye(self.encoding.n_symbols)[observations]
        observations = observations.reshape(len(observations), -1).astype(float)
        n_actions = int(actions.max()) + 1
        counts = np.bincount(actions, minlength=n_actions).astype(float)
        sums = np.zeros((n_actions, observations.shape[1]))
        np.add.at(sums, actions, observations)
        overall = observations.mean(axis=0)
        self.table_ = np.where(counts[:, None] > 0, sums / np.maximum(counts, 1)[:, None], overall)
        self.overall_ = overall
        return self

    def predict_actions(self, actions):
        actions = np.asarray(actions)
        seen = actions < len(self.table_)
        return np.where(seen[:, None], self.table_[np.where(seen, actions, 0)], self.overall_)

    def run(self, segments):
        start = time.perf_counter()
        encoded = [self.encoding.trajectory(s) for s in segments]
        predictions = [self.predict_actions(s.actions) for s in encoded]
        seconds = time.perf_counter() - start
        restarted = [np.zeros(len(s), dtype=bool) for s in segments]
        return Run(predictions, None, restarted, seconds)


class ExactFilter:
    """The Bayes filter of a known POMDP, from the long-run belief of each segment."""

    def __init__(self, domain, initial_belief):
        self.domain, self.initial_belief = domain, initial_belief

    def fit(self, train):
        return self

    def run(self, segments):
        start = time.perf_counter()
        runs = [self.domain.filter_predict(s, self.initial_belief) for s in segments]
        seconds = time.perf_counter() - start
        restarted = [np.zeros(len(s), dtype=bool) for s in segments]
        return Run([r[1] for r in runs], [r[0] for r in runs], restarted, seconds)


class CountedFilter(ExactFilter):
    """The Bayes filter of ``domain`` with T and O counted from the training hidden states.

    ``T[a, s, s']`` counts each step's action with the states before and after it (the
    labels of consecutive steps), ``O[a, s', z]`` each action with the state reached and the
    observation, every entry plus ``_PSEUDO_COUNT``; each segment starts from the long-run
    belief of the counted POMDP. No learner that sees only actions and observations of the
    same sample is expected to come closer to the exact filter.
    """

    def __init__(self, domain):
        super().__init__(domain, None)

    def fit(self, train):
        true = self.domain
        T, O = np.full(true.T.shape, _PSEUDO_COUNT), np.full(true.O.shape, _PSEUDO_COUNT)  # noqa: E741
        for trajectory in train:
            states = np.asarray(trajectory.labels, dtype=np.int64)
            actions, observations = trajectory.actions, trajectory.observations
            np.add.at(T, (actions[1:], states[:-1], states[1:]), 1.0)
            np.add.at(O, (actions, states, observations), 1.0)
        self.domain = replace(
            true, T=T / T.sum(axis=2, keepdims=True), O=O / O.sum(axis=2, keepdims=True)
        )
        self.initial_belief = long_run_belief(self.domain)
        return self


def _tpsr(world, features, params, seed, encodings):
    discrete = world.discrete_observations
    indicators = features == "delta"
    model = TPSR(
        rank=params["rank"],
        window=params["window"],
        features=features,
        n_centers=params.get("indicator_centers", 1000) if indicators else params["n_centers"],
        hankel_scaling="sqrt" if indicators else None,
        indicator_lengths=params.get("indicator_lengths", "window") if indicators else "window",
        n_symbols=params.get("n_symbols", 12),
        decay=params.get("decay", 0.5),
        subsequence_length=params.get("subsequence_length", 3),
        obs_kernel="delta" if discrete else "rbf",
        bandwidth=params.get("bandwidth", "median"),
        n_observation_centers=params.get("n_observation_centers", 12),
        observation_bandwidth=params.get("observation_bandwidth"),
        random_state=seed,
    )
    encoding = encodings(False, params.get("action_symbols"), params.get("observation_components"))
    return _ProtocolModel(model, encoding)


def _hsepsr(world, params, seed, encodings):
    model = HSEPSR(
        rank=params["hsepsr_rank"],
        ridge=params.get("ridge", 1e-3),
        observation_ridge=params.get("observation_ridge"),
        bandwidth=_hsepsr_bandwidth(world),
        test_length=params.get("test_length", 1),
        random_state=seed,
    )
    return _ProtocolModel(model, encodings(True))


def _hsepsr_bandwidth(world):
    """(action, observation) widths: the one-hot width for discrete inputs, else the median."""
    action = _ONE_HOT_BANDWIDTH if world.discrete_actions else "median"
    observation = _ONE_HOT_BANDWIDTH if world.discrete_observations else "median"
    return (action, observation)


def fit_model(name, world, params, seed, encodings=None):
    """Model ``name`` fitted to ``world.train`` (list of Trajectory); returns (model, seconds).

    ``params`` holds the world's model settings (rank, window, n_centers, ... see
    config/README.md, ``compare``); ``encodings`` (:class:`Encodings` of ``world`` and
    ``seed``) may be shared by several fits. Raises :class:`CannotRun` for a cell that
    cannot run.
    """
    if name in POMDP_REFERENCES and world.domain is None:
        raise CannotRun(NO_MODEL)
    encodings = Encodings(world, seed) if encodings is None else encodings
    if name in TPSR_FEATURES:
        model = _tpsr(world, TPSR_FEATURES[name], params, seed, encodings)
    elif name == "hsepsr":
        model = _hsepsr(world, params, seed, encodings)
    elif name == "kernel_regression":
        width = _ONE_HOT_BANDWIDTH if world.discrete_actions else "median"
        model = _ProtocolModel(
            KernelRegression(bandwidth=width, random_state=seed), encodings(True), has_state=False
        )
    elif name == "nn":
        model = _ProtocolModel(NearestNeighbor(), encodings(True), has_state=False)
    elif name == "memoryless":
        model = Memoryless(encodings(False, params.get("action_symbols")))
    elif name == "exact":
        model = ExactFilter(world.domain, world.initial_belief)
    elif name == "counted":
        model = CountedFilter(world.domain)
    else:
        raise ValueError(f"model={name!r} must be one of {MODELS}")
    start = time.perf_counter()
    model.fit(world.train)
    return model, time.perf_counter() - start

"""Every model on every world: one comparison matrix (issue 15).

A cell of the matrix is one model of the catalogue (:mod:`psrcore.models`) fitted to the
first ``train_size`` training steps of one world (:mod:`psrcore.experiments.compare_worlds`)
with one seed, then filtering every test segment from its initial state. Every learned model
is tuned on the validation segments with its own grid (``compare.tune``: the hyperparameters
its catalogue entry declares). Its metrics, all over the same steps (those where the model
did not restart):

``prediction_error``
    One-step prediction error while filtering: the total variation between the predicted
    distribution of o_t and the observed o_t, ``1 - p(o_t)``, for discrete observations;
    the mean squared error over the observation's components for continuous ones.
``normalised_error``
    ``prediction_error`` divided by the memoryless predictor's on the same steps (1: no
    better than knowing the action alone; below 1: the history helps).
``normalised_squared_error``
    The squared error between the prediction and the observation (one-hot for discrete
    observations: the Brier score), divided by the memoryless predictor's. A proper score:
    its expectation is smallest for the true predictive distribution, which ``1 - p(o_t)``
    does not reward (it favours putting all mass on the likeliest symbol), so it is the one
    that selects on validation.
``log_loss_bits``, ``floored_share``
    Discrete observations: the mean of ``-log2 p(o_t)`` (bits per step), with ``p(o_t)``
    floored at :data:`LOG_LOSS_FLOOR` (a model whose predicted mass of the outcome is 0 or
    below, as a spectral model's can be, would otherwise score infinity), and the share of
    steps that were floored.
``tv_exact``, ``tv_exact_ratio``
    Known POMDPs: the mean total variation ``1/2 ||p - p*||_1`` between the predicted and
    the exact Bayes filter's distribution of o_t, and its ratio to the memoryless
    predictor's.
``open_loop_tv_ratio_k<k>``, k = 1..10
    Known POMDPs, test only: from the state after step t (every 10th step of a segment), the
    prediction of o_{t+k} from the actions a_{t+1..t+k} alone (each unknown observation
    marginalised, the protocol's ``predict_sequence_many``); its mean total variation to the
    exact filter's open-loop prediction, divided by the memoryless predictor's. A start whose
    marginalised state becomes invalid (a spectral model's normaliser <= 0) is left out, and
    ``open_loop_failed_share`` is the share of such starts.
``state_knn_mse``
    KNN-MSE (paper 002, eq. 6) of the filtered states against the ground truth after each
    step: the hidden state (one-hot) of a POMDP, the marker angle in-hand, the joint angles
    of the arm.
``fit_seconds``, ``ms_per_step``
    Wall time of the fit and of one filter step (prediction and update).
``restart_rate``
    Fraction of steps on which the filter restarted (:mod:`psrcore.base`).

A metric a cell cannot have (no state, no exact filter, a model that cannot run on the
world) is a NaN row whose ``reason`` says why; nothing is left out silently.
"""

import itertools
from collections.abc import Sequence

import numpy as np
import pandas as pd

from psrcore.encodings import Encodings
from psrcore.exceptions import NotApplicableError
from psrcore.experiments.compare_worlds import KIND_TRAITS
from psrcore.experiments.declaration import Experiment, Metric, Tunable
from psrcore.metrics import knn_mse
from psrcore.models import (
    REQUIREMENTS,
    catalogue_names,
    fit_model,
    model_entry,
    model_names,
)
from psrcore.selection import candidate_grid
from psrcore.utils.stats import group_intervals
from psrcore.utils.tables import prepend_columns

__all__ = [
    "DECLARATION",
    "LOG_LOSS_FLOOR",
    "METRICS",
    "TrainingSet",
    "fit_key",
    "run_point",
    "run_validation",
    "summarise",
]

EXPERIMENT = "compare"
# open-loop predictions: steps ahead, and one start every this many steps of a segment
OPEN_LOOP_HORIZON, OPEN_LOOP_STRIDE = 10, 10
OPEN_LOOP_METRICS = tuple(f"open_loop_tv_ratio_k{k}" for k in range(1, OPEN_LOOP_HORIZON + 1))
METRICS = (
    "prediction_error",
    "normalised_error",
    "normalised_squared_error",
    "log_loss_bits",
    "floored_share",
    "tv_exact",
    "tv_exact_ratio",
    *OPEN_LOOP_METRICS,
    "open_loop_failed_share",
    "state_knn_mse",
    "fit_seconds",
    "ms_per_step",
    "restart_rate",
)
# the probability of the outcome below which log_loss_bits counts the step as floored
LOG_LOSS_FLOOR = 1e-6
NO_MODEL = REQUIREMENTS["known_pomdp"]
NO_LIKELIHOOD = "continuous observations: no likelihood of the outcome"
NOT_ON_VALIDATION = "open-loop predictions are scored on test only"


class _CatalogueTunables(Sequence):
    """compare's tunables: the hyperparameters of the catalogue's models, read at each use
    (a plug-in model registered after this module was imported is in them)."""

    def _tunables(self):
        tunables = {}
        for name in model_names():
            for parameter in model_entry(name).hyperparameters:
                known = tunables.get(parameter.name)
                methods = (*known.methods, name) if known else (name,)
                tunables[parameter.name] = Tunable(
                    parameter.name, "model", parameter.allowed, parameter.is_valid, methods
                )
        return tuple(tunables.values())

    def __getitem__(self, index):
        return self._tunables()[index]

    def __iter__(self):
        return iter(self._tunables())

    def __len__(self):
        return len(self._tunables())


# the run index's columns (means over the job's training sizes and seeds): the metrics every
# cell that runs has (the others are in compare.csv)
_INDEXED = (
    "normalised_error",
    "normalised_squared_error",
    "prediction_error",
    "fit_seconds",
    "ms_per_step",
    "restart_rate",
)
DECLARATION = Experiment(
    name=EXPERIMENT,
    category="Every model on every world",
    method_axis="model",
    methods=catalogue_names,
    point_rule="compare_point",
    metrics=tuple(Metric(name, "scores.csv") for name in _INDEXED),
    selection_metric="normalised_squared_error",
    tunables=_CatalogueTunables(),
    allow_unscored=True,
    inner_axes=("train_size",),
    targets=(
        "results/tables/compare.csv",
        "results/tables/compare_summary.md",
        "results/tables/compare_selection.csv",
        "results/figures/compare_heatmap.png",
        "results/figures/compare_learning_curves.png",
    ),
)
NO_STATE = "history-free model: no state"
NO_LABELS = "the world has no ground-truth labels"
NO_CANDIDATE = "no tuned candidate could be fitted on validation (compare_selection.csv)"


def cannot_run(model, kind):
    """Why ``model`` cannot run on a world of ``kind`` ("pomdp" or a Drake world), or None.

    Such cells get no job; :func:`reason_rows` puts them in the table with the reason.
    """
    return model_entry(model).cannot_run(KIND_TRAITS[kind])


def check_models(section):
    """Reject a learned model of ``compare.models`` without its validation grid.

    ``section`` is ``config["compare"]``: every hyperparameter of every learned model in
    ``models`` must have candidates in ``tune`` (one candidate: fixed, but still chosen by
    the same rule). A tuned value overrides the world's ``model`` setting of the same name
    for the models that tune it only (``window`` of ``tpsr_indicator``).
    """
    tune = section.get("tune", {})
    for name in section["models"]:
        for parameter in model_entry(name).hyperparameters:
            if parameter.name not in tune:
                raise ValueError(
                    f"config key compare.tune.{parameter.name} is missing: model {name!r} is "
                    f"tuned on it (a list of candidates, e.g. {list(parameter.grid)})"
                )


def reason_rows(cells, seeds):
    """Tidy rows of cells that cannot run: ``cells`` is a list of dicts of the point columns
    (world, model, train_size) and ``reason``; one row per seed and metric."""
    rows = []
    for cell in cells:
        point = {key: value for key, value in cell.items() if key != "reason"}
        for seed, metric in itertools.product(seeds, METRICS):
            rows.append({"experiment": EXPERIMENT, **point, "seed": seed, "metric": metric,
                         "value": np.nan, "reason": cell["reason"]})  # fmt: skip
    return pd.DataFrame(rows)


def _concatenated(arrays, valid):
    return np.concatenate(arrays)[valid]


def _step_errors(predicted, observations, discrete):
    """Per-step error: 1 - p(o_t) (total variation to the outcome), or the mean squared error."""
    if discrete:
        return 1.0 - predicted[np.arange(len(observations)), observations]
    return _squared_errors(predicted, observations, discrete)


def _squared_errors(predicted, observations, discrete):
    """Per-step squared error to the observation, one-hot if discrete (the Brier score)."""
    if discrete:
        observations = np.eye(predicted.shape[1])[observations]
    flat = observations.reshape(len(observations), -1)
    return np.mean((predicted - flat) ** 2, axis=1)


def _ground_truth(labels, domain):
    """Labels as KNN-MSE ground truth: one-hot hidden states for a POMDP, else as given."""
    if domain is not None:
        return np.eye(domain.n_states)[labels]
    return labels.reshape(len(labels), -1).astype(float)


def cell_metrics(run, reference, exact, segments, world, knn):
    """Metric -> (value, reason) of one model's ``run`` against the references' runs.

    ``reference`` is the memoryless predictor's run, ``exact`` the exact filter's (or None);
    ``knn`` holds ``k`` and ``n_queries`` of the KNN-MSE.
    """
    predicted = np.concatenate(run.predictions)
    valid = np.all(np.isfinite(predicted), axis=1)
    observations = _concatenated([s.observations for s in segments], valid)
    discrete = world.discrete_observations
    memoryless = _concatenated(reference.predictions, valid)
    error = _step_errors(predicted[valid], observations, discrete)
    baseline = _step_errors(memoryless, observations, discrete)
    squared = _squared_errors(predicted[valid], observations, discrete)
    squared_baseline = _squared_errors(memoryless, observations, discrete)
    values = {
        "prediction_error": (error.mean(), ""),
        "normalised_error": (error.mean() / baseline.mean(), ""),
        "normalised_squared_error": (squared.mean() / squared_baseline.mean(), ""),
        "ms_per_step": (1000.0 * run.seconds / run.n_steps, ""),
        "restart_rate": (1.0 - valid.mean(), ""),
    }
    if exact is None:
        values["tv_exact"] = values["tv_exact_ratio"] = (np.nan, NO_MODEL)
    else:
        truth = _concatenated(exact.predictions, valid)
        distance = _total_variation_rows(predicted[valid], truth).mean()
        reference_distance = _total_variation_rows(memoryless, truth).mean()
        values["tv_exact"] = (distance, "")
        values["tv_exact_ratio"] = (distance / reference_distance, "")
    values.update(_log_loss(predicted[valid], observations, discrete))
    values["state_knn_mse"] = _state_quality(run, segments, world, valid, knn)
    return values


def _log_loss(predicted, observations, discrete):
    """``log_loss_bits`` and ``floored_share`` (module docstring) of discrete predictions."""
    if not discrete:
        return {"log_loss_bits": (np.nan, NO_LIKELIHOOD), "floored_share": (np.nan, NO_LIKELIHOOD)}
    outcome = predicted[np.arange(len(observations)), observations]
    floored = outcome < LOG_LOSS_FLOOR
    bits = -np.log2(np.where(floored, LOG_LOSS_FLOOR, outcome))
    return {"log_loss_bits": (bits.mean(), ""), "floored_share": (floored.mean(), "")}


def _state_quality(run, segments, world, valid, knn):
    if run.states is None:
        return np.nan, NO_STATE
    if segments[0].labels is None:
        return np.nan, NO_LABELS
    states = np.concatenate(run.states)[valid]
    truth = _ground_truth(_concatenated([s.labels for s in segments], valid), world.domain)
    n_queries = min(knn["n_queries"], len(states))
    return knn_mse(states, truth, k=knn["k"], n_queries=n_queries, random_state=0), ""


def _rows(values):
    return pd.DataFrame(
        [(name, *values[name]) for name in METRICS], columns=["metric", "value", "reason"]
    )


class TrainingSet:
    """What every model fitted to one training set and seed shares, each computed once.

    The encodings (:class:`~psrcore.encodings.Encodings`) and the runs of
    the references on ``segments``: the memoryless predictor (per action-symbol count, its
    only setting) and the exact filter. A validation job scores every candidate against
    the same references instead of refitting them per candidate.
    """

    def __init__(self, world, seed, segments, references=None):
        self.world, self.seed, self.segments = world, seed, segments
        self.encodings = Encodings(world, seed)
        self._references = {}
        # reference name -> its model fitted by rule compare_fit on this training set
        self._fitted_references = dict(references or {})

    def fit(self, model_name, params):
        """``fit_model`` on this training set: (model, fit seconds)."""
        return fit_model(model_name, self.world, params, self.seed, self.encodings)

    def reference(self, model_name, params):
        """(model, run on the segments) of reference ``model_name`` ("memoryless", "exact")."""
        key = (model_name, params.get("action_symbols"))
        if key not in self._references:
            model = self._fitted_references.get(model_name) or self.fit(model_name, params)[0]
            self._references[key] = model, model.run(self.segments)
        return self._references[key]

    def reference_run(self, model_name, params):
        """The run on the segments of reference ``model_name`` ("memoryless" or "exact")."""
        return self.reference(model_name, params)[1]

    def evaluate(self, model_name, params, knn, open_loop=False):
        """Fit ``model_name`` on this training set and score it on the segments: tidy rows.

        ``open_loop`` adds the open-loop metrics (test jobs; validation chooses by the
        one-step score). Returns a DataFrame ``[metric, value, reason]``, one row per metric
        of :data:`METRICS`.
        """
        model, fit_seconds, reason = self.try_fit(model_name, params)
        if model is None:
            return _rows({name: (np.nan, reason) for name in METRICS})
        return self.score(model_name, model, fit_seconds, params, knn, open_loop)

    def try_fit(self, model_name, params):
        """(model, fit seconds, "") or, when the fit fails, (None, nan, the reason)."""
        try:
            model, fit_seconds = self.fit(model_name, params)
        except NotApplicableError as error:
            return None, np.nan, str(error)
        except ValueError as error:  # e.g. a rank above the data's numerical rank
            return None, np.nan, f"fit failed: {type(error).__name__}: {error}"
        return model, fit_seconds, ""

    def score(self, model_name, model, fit_seconds, params, knn, open_loop=False):
        """Tidy rows of fitted ``model`` (of ``model_name``, fitted with ``params`` in
        ``fit_seconds``) on the segments; ``open_loop`` as in :meth:`evaluate`."""
        run = model.run(self.segments)
        reference = run if model_name == "memoryless" else self.reference_run("memoryless", params)
        exact = None if self.world.domain is None else self.reference_run("exact", params)
        values = cell_metrics(run, reference, exact, self.segments, self.world, knn)
        values["fit_seconds"] = (fit_seconds, "")
        if open_loop:
            values.update(self._open_loop(model, run, params))
        else:
            skipped = (*OPEN_LOOP_METRICS, "open_loop_failed_share")
            values.update({name: (np.nan, NOT_ON_VALIDATION) for name in skipped})
        return _rows(values)

    def _open_loop(self, model, run, params):
        """``open_loop_tv_ratio_k<k>`` (module docstring) of ``model`` and its ``run``."""
        names = (*OPEN_LOOP_METRICS, "open_loop_failed_share")
        if self.world.domain is None:
            return {name: (np.nan, NO_MODEL) for name in names}
        try:
            predicted = model.open_loop(self.segments, run, OPEN_LOOP_HORIZON, OPEN_LOOP_STRIDE)
        except (ValueError, NotImplementedError) as error:
            reason = f"open loop failed: {type(error).__name__}: {error}"
            return {name: (np.nan, reason) for name in names}
        truth, baseline = (
            self._reference_open_loop(name, params) for name in ("exact", "memoryless")
        )
        starts = np.all(np.isfinite(predicted), axis=(1, 2))
        distance = _total_variation_rows(predicted[starts], truth[starts]).mean(axis=0)
        reference = _total_variation_rows(baseline[starts], truth[starts]).mean(axis=0)
        values = {
            name: (distance[k] / reference[k], "") for k, name in enumerate(OPEN_LOOP_METRICS)
        }
        return {**values, "open_loop_failed_share": (1.0 - starts.mean(), "")}

    def _reference_open_loop(self, model_name, params):
        model, run = self.reference(model_name, params)
        return model.open_loop(self.segments, run, OPEN_LOOP_HORIZON, OPEN_LOOP_STRIDE)


def _total_variation_rows(p, q):
    """1/2 ||p - q||_1 over the last axis."""
    return 0.5 * np.abs(p - q).sum(axis=-1)


def evaluate_cell(model_name, world, params, seed, segments, knn, open_loop=False):
    """Fit ``model_name`` on ``world.train`` with ``seed`` and score it on ``segments``.

    One cell on its own (:meth:`TrainingSet.evaluate`); tidy rows ``[metric, value, reason]``.
    """
    return TrainingSet(world, seed, segments).evaluate(model_name, params, knn, open_loop)


def point_model_params(point, params, chosen):
    """The world's model settings with the tuned values ``chosen`` (name -> value)."""
    return DECLARATION.point_parameters(point, {"model": params}, chosen)["model"]


def run_validation(world, point, params, knn, tune, seeds, train_sizes):
    """Validation scores of every candidate of ``tune`` for one cell (rule compare_validate).

    One job per world and model runs every training size and candidate (each its own fit):
    a job's start-up costs more than the fit of a classic domain. A candidate's score is its
    mean over ``seeds`` (the config's validation seeds), and one choice per training size
    serves every seed on test. Rows: the point's columns, ``train_size``, the candidate's,
    then ``metric`` and ``value``.
    """
    tuned = DECLARATION.tuned_names(point["model"], tune)
    candidates = candidate_grid({name: tune[name] for name in tuned})
    tables = []
    for train_size in train_sizes:
        shared = [
            TrainingSet(world.training(seed, train_size), seed, world.validation) for seed in seeds
        ]
        for candidate in candidates:
            settings = point_model_params(point, params, candidate)
            per_seed = [training.evaluate(point["model"], settings, knn) for training in shared]
            values = np.mean([rows["value"].to_numpy(dtype=float) for rows in per_seed], axis=0)
            columns = {**DECLARATION.table_point(point), "train_size": train_size, **candidate}
            tables.append(
                prepend_columns(
                    per_seed[0].assign(value=values), {"experiment": EXPERIMENT, **columns}
                )
            )
    return pd.concat(tables, ignore_index=True)


def fit_key(world, point, params, values, seed, train_size):
    """The model of one compare key fitted with its chosen ``values`` (rule compare_fit).

    ``values`` maps the tuned names to the values chosen on validation, or is None when no
    candidate could be fitted there. Returns (model or None, metadata): the metadata holds
    the key, the settings, ``fit_seconds`` and ``reason`` (empty, or why there is no model).
    """
    key = {**DECLARATION.table_point(point), "train_size": train_size, "seed": seed}
    metadata = {"experiment": EXPERIMENT, **key, "chosen": values}
    if values is None:
        return None, {**metadata, "params": None, "fit_seconds": np.nan, "reason": NO_CANDIDATE}
    settings = point_model_params(point, params, values)
    training = TrainingSet(world.training(seed, train_size), seed, [])
    model, fit_seconds, reason = training.try_fit(point["model"], settings)
    return model, {**metadata, "params": settings, "fit_seconds": fit_seconds, "reason": reason}


def run_point(world, point, knn, fitted, references, seeds, train_sizes):
    """One model on one world with its fitted models on the test segments (rule compare_point).

    ``fitted`` maps (train_size, seed) to the (model or None, metadata) of :func:`fit_key`
    (loaded from rule compare_fit's artifacts); ``references`` maps (train_size, seed) to
    {reference name: model} of the memoryless and exact cells' artifacts of the same
    training set (those the point need not fit again). Rows per training size and seed.
    """
    tables = []
    for train_size, seed in itertools.product(train_sizes, seeds):
        model, metadata = fitted[train_size, seed]
        columns = {**DECLARATION.table_point(point), "train_size": train_size, "seed": seed}
        if model is None:
            rows = _rows({name: (np.nan, metadata["reason"]) for name in METRICS})
        else:
            training = TrainingSet(world.training(seed, train_size), seed, world.test,
                                   references.get((train_size, seed)))  # fmt: skip
            rows = training.score(point["model"], model, metadata["fit_seconds"],
                                  metadata["params"], knn, open_loop=True)  # fmt: skip
        tables.append(prepend_columns(rows, {"experiment": EXPERIMENT, **columns}))
    return pd.concat(tables, ignore_index=True)


def summarise(table):
    """Mean and 95% t interval over seeds per world, model, training size and metric.

    ``table`` is ``compare.csv`` (the method column named ``model``).
    A metric with a reason (NaN values) keeps its reason in the summary.
    """
    keys = ["world", "model", "train_size", "metric"]
    finite = table[np.isfinite(table["value"].astype(float))]
    summary = group_intervals(finite, keys) if len(finite) else pd.DataFrame(columns=keys)
    reasons = (
        table[table["reason"].fillna("") != ""]
        .groupby(keys, sort=True)["reason"]
        .first()
        .reset_index()
    )
    summary = pd.concat([summary, reasons], ignore_index=True).sort_values(keys, kind="stable")
    return summary.assign(reason=summary["reason"].fillna(""))

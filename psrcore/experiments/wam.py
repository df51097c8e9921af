"""The arm + depth camera experiment of paper 001 (§V-VI, Figs. 4-6): fit, filter, predict.

Workflow scripts load the motor-babbling chunks of the Drake world (``envs_drake.wam``) as
:class:`~psrcore.data.Trajectory` objects (actions: 7-D joint commands, observations: depth
images in m, labels: true joint angles) and call these functions; nothing here needs Drake,
so the tests run them on synthetic data.

One sweep point fits one method on the first ``train_size`` training frames and evaluates it on
the same seeded start points of the held-out chunks:

* filtering (Fig. 5A): from the stationary state (eq. 17), the one-step prediction of ``o_t``
  from ``a_t`` and the history, for ``filter_steps`` steps, then the update (eqs. 18-20);
* long-range prediction (Fig. 5B): after filtering ``burn_in`` steps, ``predict_steps``
  observations predicted from the actions alone (``HSEPSR.predict_sequence``);
* all start points of a point are evaluated at once, through the batched forms of the model
  protocol (``filter_predictors_many``, ``predict_sequence_many``, :mod:`psrcore.base`);
* HSE-PSR predicts in both modes, ``"expected"`` and ``"map"`` (§V-B.3, eq. 21; Fig. 6);
  the regression baselines (kernel regression, 1-NN) map each action to an observation with
  no history, so their filtering and long-range errors are the same per-frame errors.

Errors are the squared difference between predicted and true depth maps averaged over pixels
(paper 001, Figs. 5-6), in mm^2 (depth in mm, as the paper's ~10^4 values suggest).
"""

import logging
import time

import numpy as np
import pandas as pd

from psrcore.data import Trajectory, data_seed_order, load_chunk
from psrcore.experiments.declaration import (
    SELECTED_VARIANT,
    Experiment,
    Metric,
    PaperRule,
    Tunable,
    paper_or,
)
from psrcore.experiments.sweeps import (
    Sweep,
    check_splits,
    points,
    require_member,
    select_points,
    with_candidates,
    with_variants,
)
from psrcore.models import make_estimator
from psrcore.utils import make_rng
from psrcore.utils.stats import group_intervals
from psrcore.utils.tables import prepend_columns
from psrcore.utils.validation import is_positive_number

__all__ = [
    "EXPERIMENT",
    "METHODS",
    "PHASES",
    "check_config",
    "error_table",
    "evaluate",
    "figure_images",
    "figure_point",
    "filter_starts",
    "fit_method",
    "fit_point",
    "load_chunk",
    "per_start_metrics",
    "seed_training",
    "splits",
    "start_points",
    "summarise_metrics",
    "summarise_steps",
    "sweep",
    "training_prefix",
    "window_length",
]

EXPERIMENT = "wam"
# the predictors each method contributes to the tables (method column of the tidy rows) and
# their options of the model protocol's predict (psrcore.base)
PREDICTORS = {
    "hsepsr": {"hsepsr_expected": {"mode": "expected"}, "hsepsr_map": {"mode": "map"}},
    "kernel_regression": {"kernel_regression": {}},
    "nn": {"nn": {}},
}
METHODS = {method: tuple(predictors) for method, predictors in PREDICTORS.items()}
HSEPSR_MODES = {"expected": {"mode": "expected"}, "map": {"mode": "map"}}
PHASES = ("filtering", "prediction")
MM2_PER_M2 = 1e6
_LOG = logging.getLogger(__name__)
_EXPECTED = "method != 'hsepsr_map'"  # HSE-PSR in expected mode (eq. 21); MAP in the summary

DECLARATION = Experiment(
    name=EXPERIMENT,
    category="Arm + depth camera HSE-PSR (paper 001)",
    method_axis="method",
    methods=tuple(METHODS),
    methods_key="methods",
    point_rule="wam_point",
    metrics=(
        Metric("filtering_mse_mm2", "metrics.csv", where=_EXPECTED),
        Metric("filtering_late_mse_mm2", "metrics.csv", where=_EXPECTED),
        Metric("prediction_mse_mm2", "metrics.csv", where=_EXPECTED),
        Metric("prediction_final_mse_mm2", "metrics.csv", where=_EXPECTED),
    ),
    selection_metric="filtering_mse_mm2",
    # the kernel Bayes rule's own lambda (eq. 20); the paper uses one lambda for eqs. 18-20
    tunables=(
        Tunable("observation_ridge", "model", "a number > 0", is_positive_number, ("hsepsr",)),
    ),
    paper_rules=(PaperRule("observation_ridge", "model", None, ("hsepsr",)),),
    targets=(
        "results/tables/wam_errors.csv",
        "results/tables/wam_summary.csv",
        "results/tables/wam_summary.md",
        "results/tables/wam_steps.csv",
        "results/tables/wam_selection.csv",
        "results/figures/wam_fig3a_encoder.png",
        "results/figures/wam_fig4_images.png",
        "results/figures/wam_fig5ab_mse.png",
        "results/figures/wam_fig5cd_images.png",
        "results/figures/wam_fig6_one_step.png",
    ),
)
# split -> the config keys (wam.data) of its world seed and of its number of chunks
SPLIT_KEYS = {
    "train": ("seed", "train_chunks"),
    "validation": ("validation_seed", "validation_chunks"),
    "test": ("test_seed", "test_chunks"),
}
# the sweep columns; the baselines have no rank: they get rank 0
SWEEP_AXES = ["method", "train_size", "rank", "seed"]


def splits(section):
    """``{split: (world seed, number of chunks)}`` of config ``wam.data``.

    Each split's chunks are streams of its one world seed (``envs_drake.wam.chunk_rng``).
    """
    data = section["data"]
    return {split: (data[seed], data[count]) for split, (seed, count) in SPLIT_KEYS.items()}


def figure_point(section):
    """The sweep point (column -> value) of Figs. 4 and 5C-D: HSE-PSR at config
    ``wam.figures``' training size, rank and seed, its selected variant."""
    figures = section["figures"]
    values = {key: figures[key] for key in ("train_size", "rank", "seed")}
    return {"method": "hsepsr", **values, "variant": SELECTED_VARIANT}


def train_steps(section):
    """The frames of the training pool every seed draws from: ``train_chunks`` x
    ``chunk_frames`` of config ``wam.data``."""
    return section["data"]["train_chunks"] * section["data"]["chunk_frames"]


def check_config(config):
    """The cross-key checks of config ``wam`` (the schema checks each key alone).

    Raises ValueError naming the key: the declaration's tuning and paper-rule keys, disjoint
    split seeds, training sizes and evaluation windows the chunks hold, figure steps and the
    figure point within the sweep (paper 001, Figs. 4-6 show HSE-PSR). The world overrides
    are checked by their dataclass in the workflow (``check_world`` of common.smk).
    """
    section = config["wam"]
    data, evaluation, figures = section["data"], section["evaluation"], section["figures"]
    DECLARATION.check_config(section)
    check_splits("wam", {split: (seed, 1) for split, (seed, _) in splits(section).items()})
    train_frames = train_steps(section)
    for size in section["train_sizes"]:
        if size > train_frames:
            raise ValueError(
                f"config key wam.train_sizes={size} must be <= {train_frames} (the frames that "
                "wam.data.train_chunks x wam.data.chunk_frames give)"
            )
    window = window_length(
        *(evaluation[key] for key in ("filter_steps", "burn_in", "predict_steps"))
    )
    if window > data["chunk_frames"]:
        raise ValueError(
            f"config key wam.evaluation: max(filter_steps, burn_in + predict_steps)={window}"
            f" must be <= wam.data.chunk_frames={data['chunk_frames']} (a held-out chunk)"
        )
    for key, limit, source in (
        ("image_steps", min(evaluation["filter_steps"], evaluation["predict_steps"]),
         "wam.evaluation.filter_steps and predict_steps"),
        ("fig4_steps", data["chunk_frames"], "wam.data.chunk_frames"),
    ):  # fmt: skip
        if max(figures[key]) > limit:
            raise ValueError(
                f"config key wam.figures.{key}={figures[key]} must be <= {limit} ({source})"
            )
    for key, plural in (("train_size", "train_sizes"), ("rank", "ranks"), ("seed", "seeds")):
        require_member(f"wam.figures.{key}", figures[key], f"wam.{plural}", section[plural])
    if "hsepsr" not in section["methods"]:
        raise ValueError(
            f"config key wam.methods={section['methods']} must include 'hsepsr' (Figs. 4-6 show it)"
        )


def sweep(config):
    """The points of config ``wam``, checked first (:func:`check_config`).

    Returns a :class:`~psrcore.experiments.sweeps.Sweep`: ``test``, every method x training
    size x rank (HSE-PSR's; 0 for the baselines) x seed x variant; ``validation``, the
    HSE-PSR points x each tuned candidate; ``named["figure"]``, :func:`figure_point`.
    """
    check_config(config)
    section = config["wam"]
    rows = [
        (method, train_size, rank, seed)
        for method in section["methods"]
        for train_size in section["train_sizes"]
        for rank in (section["ranks"] if method == "hsepsr" else [0])
        for seed in section["seeds"]
    ]
    frame = points(rows, SWEEP_AXES)
    test = with_variants(DECLARATION, frame, section)
    figure = select_points(test, **figure_point(section))
    return Sweep(test, with_candidates(DECLARATION, frame, section), {"figure": figure})


def training_prefix(trajectories, n_frames):
    """The first ``n_frames`` frames of the training chunks, in order, one Trajectory per chunk.

    Chunks are independent babbling episodes (``envs_drake.wam.simulate_babbling``), so each
    stays its own trajectory; the last chunk used is cut. A sweep point passes the pool in its
    data seed's order (:func:`seed_training`).
    """
    trajectories = [trajectories] if isinstance(trajectories, Trajectory) else list(trajectories)
    available = sum(len(t) for t in trajectories)
    if not 2 <= n_frames <= available:
        raise ValueError(f"n_frames={n_frames} must be in [2, {available}] (the training frames)")
    prefix, missing = [], n_frames
    for trajectory in trajectories:
        take = min(missing, len(trajectory))
        if take < 2:  # a 1-frame piece holds no training sample: drop it
            break
        labels = None if trajectory.labels is None else trajectory.labels[:take]
        prefix.append(Trajectory(trajectory.actions[:take], trajectory.observations[:take], labels))
        missing -= take
        if missing <= 0:
            break
    return prefix


def seed_training(train_chunks, point):
    """The point's training frames: the first ``train_size`` of the pool of training chunks
    in the order of its data seed, the point's seed (:func:`psrcore.data.data_seed_order`)."""
    return training_prefix(data_seed_order(train_chunks, point["seed"]), point["train_size"])


def window_length(filter_steps, burn_in, predict_steps):
    """Frames one start point uses: ``max(filter_steps, burn_in + predict_steps)``."""
    return max(filter_steps, burn_in + predict_steps)


def start_points(lengths, n_starts, length, seed):
    """Seeded start points ``(chunk, offset)`` whose window of ``length`` frames fits a chunk.

    Drawn uniformly without replacement (with replacement only if there are fewer valid
    windows than ``n_starts``) from ``make_rng(seed)``; sorted, so the result depends only on
    the arguments.

    Returns
    -------
    ndarray of int64, shape (n_starts, 2)
    """
    counts = np.maximum(np.asarray(lengths, dtype=np.int64) - length + 1, 0)
    total = int(counts.sum())
    if total == 0:
        raise ValueError(f"no held-out chunk (lengths {list(lengths)}) holds {length} frames")
    draws = np.sort(make_rng(seed).choice(total, size=n_starts, replace=n_starts > total))
    chunk = np.searchsorted(np.cumsum(counts), draws, side="right")
    offset = draws - np.concatenate([[0], np.cumsum(counts)[:-1]])[chunk]
    return np.stack([chunk, offset], axis=1).astype(np.int64)


def fit_method(method, train, rank, model_params, seed):
    """HSE-PSR (eqs. 13-17) or a regression baseline fitted to ``train`` (list of Trajectory).

    ``model_params`` (ridge, observation_ridge, bandwidth, test_length) apply to the HSE-PSR;
    kernel regression sets its bandwidth by the median trick like the HSE-PSR's default; 1-NN
    has none.
    """
    if method not in METHODS:
        raise ValueError(f"method={method!r} must be one of {sorted(METHODS)}")
    params = {"rank": rank, **model_params} if method == "hsepsr" else {}
    return make_estimator(method, params, seed).fit(train)


def _squared_error(predictions, truth):
    """Per-frame MSE over pixels in mm^2; ``predictions`` and ``truth`` in m, (..., P)."""
    difference = np.asarray(predictions, dtype=np.float64) - truth
    return (difference**2).mean(axis=-1) * MM2_PER_M2


def filter_starts(model, pieces, n_steps, burn_in=0, predictors=HSEPSR_MODES):
    """Filter ``n_steps`` steps of every piece from the initial state with every predictor.

    Row t of each piece's predictions is the one-step prediction of ``o_t`` from ``a_t`` and
    ``o_<t``; the state is then updated with ``o_t``. All pieces advance one step at a time
    (:meth:`~psrcore.base.SequenceModel.filter_predictors_many`): HSE-PSR computes one prior
    (eqs. 18-19) per step for all predictors (its two modes of eq. 21, MAP scored for all
    pieces in one product) and the update (eq. 20), over the first ``burn_in`` steps and then
    the rest. Results differ from a per-piece loop of ``filter_predictors`` only by
    summation order, within the bounds stated by
    :meth:`psrcore.hsepsr.HSEPSR._filter_batch`.

    Parameters
    ----------
    model : fitted model of the protocol (:mod:`psrcore.base`)
    pieces : list of Trajectory
        At least ``n_steps`` steps each.
    n_steps, burn_in : int
    predictors : dict of name to dict, default both HSE-PSR modes
        Predict options per predictor.

    Returns
    -------
    predictions : dict of name to ndarray of shape (n_pieces, n_steps, n_features)
    states : ndarray of shape (n_pieces, n_state)
        The states after ``burn_in`` steps (<= ``n_steps``); 0 gives the initial states.
    """
    states, parts = None, []
    for start, stop in ((0, burn_in), (burn_in, n_steps)):
        if stop > start:
            steps = slice(start, stop)
            window = [Trajectory(p.actions[steps], p.observations[steps]) for p in pieces]
            predictions, ends = model.filter_predictors_many(window, predictors, states=states)
            parts.append({name: np.stack(values) for name, values in predictions.items()})
            if stop == burn_in:  # the second part continues from, and keeps, these states
                states = ends
    if states is None:
        states = np.stack([model.initial_state()] * len(pieces))
    return {name: np.concatenate([p[name] for p in parts], axis=1) for name in predictors}, states


def evaluate(method, model, tests, starts, filter_steps, burn_in, predict_steps):
    """Per start point and step: one-step filtering and long-range MSE (Figs. 5A, 5B, 6).

    Every method goes through the model protocol (:mod:`psrcore.base`), batched over the
    start points: from the initial state (eq. 17 for HSE-PSR), :func:`filter_starts` over
    ``max(filter_steps, burn_in)`` steps, then ``predict_sequence_many`` of
    ``predict_steps`` actions from the states after ``burn_in`` steps. The history-free
    baselines answer each of those with one regression of the actions.

    Parameters
    ----------
    method : {"hsepsr", "kernel_regression", "nn"}
    model : fitted model of the protocol
    tests : list of Trajectory
        Held-out chunks.
    starts : ndarray of shape (n_starts, 2)
        ``(chunk, offset)`` from :func:`start_points`.
    filter_steps, burn_in, predict_steps : int

    Returns
    -------
    dict of predictor name to dict of phase to ndarray of shape (n_starts, n_steps)
        MSE in mm^2; phases ``"filtering"`` (``filter_steps`` columns) and ``"prediction"``
        (``predict_steps`` columns).
    """
    starts = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
    predictors = PREDICTORS[method]
    pieces = _pieces(tests, starts, window_length(filter_steps, burn_in, predict_steps))
    begin = time.perf_counter()
    predictions, states = filter_starts(
        model, pieces, max(filter_steps, burn_in), burn_in, predictors
    )
    truth = np.stack([piece.observations[:filter_steps] for piece in pieces])
    errors = {
        name: {"filtering": _squared_error(values[:, :filter_steps], truth)}
        for name, values in predictions.items()
    }
    del predictions
    _LOG.info("filtered %d start points in %.1f s", len(pieces), time.perf_counter() - begin)
    future = slice(burn_in, burn_in + predict_steps)
    long_range = model.predict_sequence_many(
        states, [p.actions[future] for p in pieces], predictors
    )
    truth = np.stack([piece.observations[future] for piece in pieces])
    for name, values in long_range.items():
        errors[name]["prediction"] = _squared_error(np.stack(values), truth)
    _LOG.info("evaluated %d start points in %.1f s", len(pieces), time.perf_counter() - begin)
    return errors


def error_table(errors, starts, point):
    """Tidy per-step rows: ``experiment, method, <point params>, phase, start, chunk, offset,
    step, metric, value`` with metric ``mse_mm2``; ``step`` counts from 1.
    """
    starts = np.asarray(starts, dtype=np.int64).reshape(-1, 2)
    tables = []
    for name, phases in errors.items():
        for phase, values in phases.items():
            n_starts, n_steps = values.shape
            table = pd.DataFrame(
                {
                    "method": name,
                    "phase": phase,
                    "start": np.repeat(np.arange(n_starts), n_steps),
                    "chunk": np.repeat(starts[:, 0], n_steps),
                    "offset": np.repeat(starts[:, 1], n_steps),
                    "step": np.tile(np.arange(1, n_steps + 1), n_starts),
                    "metric": "mse_mm2",
                    "value": values.ravel(),
                }
            )
            tables.append(table)
    table = pd.concat(tables, ignore_index=True)
    return _with_point(table, point)


def _with_point(table, point):
    columns = {"experiment": EXPERIMENT, "method": table.pop("method")}
    columns.update({key: value for key, value in point.items() if key != "method"})
    return prepend_columns(table, columns)


def per_start_metrics(steps):
    """Per predictor, sweep point and start point: the summary metrics of Figs. 5-6.

    ``filtering_mse_mm2`` is the mean one-step error over the filtering steps (Fig. 6),
    ``filtering_late_mse_mm2`` the mean over its second half (tracking),
    ``prediction_mse_mm2`` the mean long-range error and ``prediction_final_mse_mm2`` the
    error at the last predicted step (Fig. 5B's right end).
    """
    keys = [c for c in steps.columns if c not in ("phase", "step", "metric", "value")]
    last = steps.groupby("phase")["step"].transform("max")
    selections = {
        "filtering_mse_mm2": steps["phase"] == "filtering",
        "filtering_late_mse_mm2": (steps["phase"] == "filtering") & (2 * steps["step"] > last),
        "prediction_mse_mm2": steps["phase"] == "prediction",
        "prediction_final_mse_mm2": (steps["phase"] == "prediction") & (steps["step"] == last),
    }
    tables = []
    for metric, rows in selections.items():
        table = steps[rows].groupby(keys, sort=True)["value"].mean().reset_index()
        table.insert(len(keys), "metric", metric)
        tables.append(table)
    return pd.concat(tables, ignore_index=True)


def summarise_metrics(metrics):
    """Mean and 95% CI over start points and seeds of every per-start metric (MSE >= 0)."""
    return group_intervals(metrics, [*_summary_keys(metrics), "metric"], bounds=(0, None))


def summarise_steps(steps):
    """Per step (Figs. 5A, 5B): mean and 95% CI over start points and seeds (MSE >= 0)."""
    return group_intervals(steps, [*_summary_keys(steps), "phase", "step"], bounds=(0, None))


def _summary_keys(table):
    return [key for key in ("method", "variant", "train_size", "rank") if key in table]


def figure_images(model, tests, start, image_steps, fig4_steps, burn_in, predict_steps):
    """Images of Figs. 4, 5C and 5D from one fitted HSE-PSR, as flat float32 arrays (m).

    * Fig. 4: expected and MAP predictions after filtering ``fig4_steps`` steps from the
      first frame of ``tests[0]`` (paper: 195 and 930), beside the actual observation;
    * Fig. 5C: expected predictions at steps ``image_steps`` (paper: 1, 2, 4, 8, 16) while
      filtering from the stationary state at ``start = (chunk, offset)``;
    * Fig. 5D: expected predictions ``image_steps`` steps ahead, from actions only, after
      filtering ``burn_in`` steps from ``start``.
    """
    rows = np.asarray(fig4_steps) - 1
    predictions, _ = filter_starts(model, tests[:1], int(rows.max()) + 1)
    predictions = {name: values[0] for name, values in predictions.items()}
    images = {
        "fig4_steps": np.asarray(fig4_steps, dtype=np.int64),
        "fig4_expected": predictions["expected"][rows],
        "fig4_map": predictions["map"][rows],
        "fig4_actual": tests[0].observations[rows],
        "image_steps": np.asarray(image_steps, dtype=np.int64),
    }
    cols = np.asarray(image_steps) - 1
    n_filter = max(int(cols.max()) + 1, burn_in)
    chunk, offset = (int(v) for v in start)
    window = slice(offset, offset + max(n_filter, burn_in + predict_steps))
    piece = Trajectory(tests[chunk].actions[window], tests[chunk].observations[window])
    predictions, states = filter_starts(model, [piece], n_filter, burn_in)
    future = piece.actions[burn_in : burn_in + predict_steps]
    long_range = model.predict_sequence(states[0], future, mode="expected")
    images.update(
        fig5c_expected=predictions["expected"][0, cols],
        fig5c_actual=piece.observations[cols],
        fig5d_expected=long_range[cols],
        fig5d_actual=piece.observations[burn_in + cols],
    )
    return {k: v.astype(np.float32) if v.dtype.kind == "f" else v for k, v in images.items()}


def point_model_params(point, model, chosen=None):
    """HSE-PSR parameters of a sweep point: config ``model``, tuned values, the point's variant.

    ``chosen`` (name -> value) defaults to the point's own tuned columns (a validation
    candidate); a variant ``paper_<name>`` reverts that departure to the paper's value.
    """
    return DECLARATION.point_parameters(point, {"model": model}, chosen)["model"]


def _pieces(tests, starts, length):
    return [
        Trajectory(tests[c].actions[o : o + length], tests[c].observations[o : o + length])
        for c, o in starts
    ]


def run_validation(train_chunks, validation, point, model, evaluation):
    """Validation score of one HSE-PSR candidate: mean one-step filtering MSE (mm^2).

    Fitted on the point's training frames (:func:`seed_training`), filtered from the
    stationary state over ``filter_steps`` steps of each seeded start point of the validation
    chunks (all at once, :func:`filter_starts`), predicting in expected mode (eq. 21). Returns
    one tidy row (``filtering_mse_mm2``).
    """
    train = seed_training(train_chunks, point)
    fitted = fit_method(
        point["method"], train, point["rank"], point_model_params(point, model), point["seed"]
    )
    steps = evaluation["filter_steps"]
    starts = start_points([len(t) for t in validation], evaluation["n_starts"], steps,
                          evaluation["seed"])  # fmt: skip
    pieces = _pieces(validation, starts, steps)
    expected = {"expected": HSEPSR_MODES["expected"]}
    predictions, _ = filter_starts(fitted, pieces, steps, predictors=expected)
    truth = np.stack([piece.observations for piece in pieces])
    error = np.mean(_squared_error(predictions["expected"], truth))
    table = pd.DataFrame({"metric": ["filtering_mse_mm2"], "value": [error]})
    return prepend_columns(table, {"experiment": EXPERIMENT, **point})


def fit_point(train_chunks, point, model, chosen):
    """The point's method fitted on its training prefix with the chosen values (rule wam_fit).

    Returns ``(fitted, params)``: the estimator and the HSE-PSR parameters it was given.
    """
    params = point_model_params(point, model, chosen)
    train = seed_training(train_chunks, point)
    fitted = fit_method(point["method"], train, point["rank"], params, point["seed"])
    _LOG.info("fitted %s on %d frames", point["method"], point["train_size"])
    return fitted, params


def _test_starts(tests, evaluation):
    """The evaluation's step counts and its seeded start points on the held-out chunks."""
    steps = {k: evaluation[k] for k in ("filter_steps", "burn_in", "predict_steps")}
    starts = start_points(
        [len(t) for t in tests], evaluation["n_starts"], window_length(**steps), evaluation["seed"]
    )
    return steps, starts


def run_point(fitted, params, tests, point, evaluation):
    """One test sweep point: the point's fitted method (:func:`fit_point`), :func:`evaluate`d.

    ``params`` are the HSE-PSR parameters it was fitted with. Returns ``(steps, metrics)``:
    the tidy per-step errors (:func:`error_table`) and the per-start summaries
    (:func:`per_start_metrics`), with the tuned values used as columns.
    """
    steps, starts = _test_starts(tests, evaluation)
    used = {
        t.name: paper_or(params.get(t.name))
        for t in DECLARATION.tunables
        if not t.methods or point["method"] in t.methods
    }
    errors = evaluate(point["method"], fitted, tests, starts, **steps)
    table = error_table(errors, starts, {**point, **used})
    return table, per_start_metrics(table)


def run_figure_images(fitted, tests, evaluation, image_steps, fig4_steps):
    """:func:`figure_images` of the figure point's fitted HSE-PSR (:func:`fit_point`).

    The first start point of the held-out evaluation (:func:`start_points`) is Fig. 5's.
    """
    steps, starts = _test_starts(tests, evaluation)
    return figure_images(
        fitted, tests, starts[0], image_steps, fig4_steps, steps["burn_in"], steps["predict_steps"]
    )

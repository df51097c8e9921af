"""State-representation evaluation of paper 002 applied to the workbench's experiments.

Every method turns the same inputs into states of one dimension ``n_components``, fitted on
the experiment's training split; the states of its test split are scored against the ground
truth with KNN-MSE, NIEQA (local and global) and GTC (paper 002, §§"Evaluation metrics"). Methods:

* ``ground_truth``: the ground truth itself, the floor of KNN-MSE;
* ``supervised``: a random forest from inputs to ground truth, the upper reference;
* ``psr``: the states of the experiment's own selected, fitted PSR (rules inhand_fit and
  wam_fit), reduced by PCA when the PSR state is larger than ``n_components``;
* ``chance``: the PSR's states permuted over the scored steps (a seeded permutation): the
  same states, no longer tied to the ground truth, so the score a representation must beat
  (computed with ``psr``, by its job);
* ``pca``, ``autoencoder``, ``robotic_priors``: unsupervised baselines fitted on the inputs;
* ``compare_<model>``: the filtered states of compare's fitted model ``<model>`` on the
  experiment's world (rule compare_fit; every model of ``compare.models`` with a state that
  runs there, a plug-in's among them), reduced by PCA as the PSR's
  (:func:`run_catalogue_point`).

``knn_mse_whitened`` is KNN-MSE on each representation's states whitened (centred and
rotated onto their principal axes with unit variance, directions of no variance dropped):
unchanged by any invertible linear map of the states, such as the arbitrary coordinates of a
PSR's state (paper 000 eq. 12 fixes them only up to one), beside the raw ``knn_mse``.

Inputs are histories: the last ``window`` steps' actions (one-hot when discrete) and
observations, flattened, so that the baselines see what the PSR's features see.

No method depends on another's fit: :func:`run_point` computes any subset (``methods=``; the
workflow runs one job per method) and :func:`combine_methods` joins the parts into the
point that one call with every method returns.
"""

import contextlib
import functools
import itertools
import logging
import time
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd
from sklearn.decomposition import PCA
from sklearn.ensemble import RandomForestRegressor
from sklearn.exceptions import ConvergenceWarning
from sklearn.preprocessing import StandardScaler

from psrcore.data import as_trajectory_list
from psrcore.experiments.compare import cannot_run
from psrcore.experiments.compare_sweep import MODEL_FILE as COMPARE_MODEL_FILE
from psrcore.experiments.declaration import SELECTED_VARIANT, Experiment, Metric
from psrcore.experiments.inhand import point_training
from psrcore.experiments.sweeps import Sweep, points, require_member, select_points
from psrcore.experiments.wam import seed_training
from psrcore.metrics import gtc, knn_mse, nieqa
from psrcore.models import import_plugins, model_entry
from psrcore.srl import AutoEncoder, RoboticPriors
from psrcore.utils.plotting import pyplot
from psrcore.utils.stats import group_intervals

METHODS = ("ground_truth", "supervised", "psr", "pca", "autoencoder", "robotic_priors")
# the scored representations, in table order: the methods and the chance row of the PSR's
REPRESENTATIONS = ("ground_truth", "supervised", "psr", "chance", *METHODS[3:])
METRICS = ("knn_mse", "knn_mse_whitened", "nieqa_local", "nieqa_global", "gtc")
# the baselines fitted by iterative optimisation: how each fit ended is a row of the scores
FITTED = ("autoencoder", "robotic_priors")
FIT_METRICS = ("fit_converged", "fit_iterations")
# what they are given to converge at paper scale (5000 samples x 3079 arm features): a budget of
# iterations L-BFGS-B does not reach, and early stopping on the last tenth of the fit samples
BASELINE_FIT = {
    "max_iter": 5000,
    "early_stopping": True,
    "validation_fraction": 0.1,
    "n_iter_no_change": 20,
    "validation_tol": 1e-4,
}
# the values each metric takes (KNN-MSE >= 0; NIEQA and GTC in [0, 1])
METRIC_RANGES = {
    "knn_mse": (0, None),
    "knn_mse_whitened": (0, None),
    "nieqa_local": (0, 1),
    "nieqa_global": (0, 1),
    "gtc": (0, 1),
}
# the srl method of compare's model <name>: CATALOGUE_PREFIX + name
CATALOGUE_PREFIX = "compare_"
_ACTION_CLUSTERS = 16
_CHANCE_STREAM = 7  # the permutation of the chance row: its own stream of the point's seed
_LOG = logging.getLogger(__name__)
DATA = ("inhand", "wam")
DECLARATION = Experiment(
    name="srl",
    category="State representations (paper 002)",
    method_axis="data",
    methods=DATA,
    point_rule="srl_point",
    # one run index column per scored representation and metric of paper 002
    metrics=tuple(
        Metric(
            f"{method}_{metric}",
            "scores.csv",
            lower_is_better=metric != "gtc",
            metric=metric,
            where=f"method == '{method}'",
        )
        for method in REPRESENTATIONS
        if method != "ground_truth"
        for metric in METRICS
    )
    + tuple(
        Metric(
            f"{method}_fit_converged",
            "scores.csv",
            lower_is_better=False,
            metric="fit_converged",
            where=f"method == '{method}'",
        )
        for method in FITTED
    ),
    targets=(
        "results/tables/srl_scores.csv",
        "results/tables/srl_table.md",
        "results/figures/srl_projections.png",
    ),
)


@dataclass(frozen=True)
class HistoryInputs:
    """Flattened histories of every step that has ``window`` steps behind it.

    Attributes
    ----------
    X : ndarray of shape (n_samples, window * (n_action_features + n_observation_features))
    ground_truth : ndarray of shape (n_samples, n_truth_dims)
    actions : ndarray of shape (n_samples,) or (n_samples, n_action_dims)
        The last action of each history.
    episode_starts : ndarray of bool, shape (n_samples,)
        True at the first sample of each trajectory.
    steps : ndarray of shape (n_samples,)
        Index of each sample's last step in its own trajectory.
    """

    X: np.ndarray
    ground_truth: np.ndarray
    actions: np.ndarray
    episode_starts: np.ndarray
    steps: np.ndarray


def history_inputs(trajectories, window, n_actions=None):
    """:class:`HistoryInputs` of labelled trajectories (labels are the ground truth).

    Parameters
    ----------
    trajectories : Trajectory or list of Trajectory
    window : int
        Steps per history, >= 1.
    n_actions : int or None
        Discrete actions are one-hot encoded over ``n_actions``; None keeps them as numbers.
    """
    if isinstance(window, bool) or not isinstance(window, int | np.integer) or window < 1:
        raise ValueError(f"window={window!r} must be an int >= 1")
    parts = [_history_part(t, window, n_actions) for t in as_trajectory_list(trajectories)]
    parts = [part for part in parts if part is not None]
    if not parts:
        raise ValueError(f"no trajectory has the window={window} steps a history needs")
    return HistoryInputs(*(np.concatenate(arrays) for arrays in zip(*parts, strict=True)))


def _history_part(trajectory, window, n_actions):
    if trajectory.labels is None:
        raise ValueError("history_inputs needs trajectories with labels (the ground truth)")
    n_steps = len(trajectory)
    if n_steps < window:
        return None
    actions = trajectory.actions
    action_features = (
        np.eye(n_actions)[actions] if n_actions is not None else actions.reshape(n_steps, -1)
    )
    per_step = np.hstack([action_features, trajectory.observations.reshape(n_steps, -1)])
    last = np.arange(window - 1, n_steps)
    X = per_step[last[:, None] - np.arange(window)[::-1]].reshape(len(last), -1)
    truth = trajectory.labels.reshape(n_steps, -1)[last].astype(float)
    starts = np.zeros(len(last), dtype=bool)
    starts[0] = True
    return X, truth, actions[last], starts, last


def fit_prefix(trajectories, window, max_samples):
    """The first trajectories that hold the first ``max_samples`` histories (all if None).

    The baselines fit on the first ``max_fit_samples`` histories and the PSR's states enter
    only for those samples (:func:`learned_representations`): the later fit episodes need
    neither histories nor filtering, only the PSR's fit.
    """
    if max_samples is None:
        return trajectories
    counts = np.cumsum([max(len(t) - window + 1, 0) for t in trajectories])
    return trajectories[: int(np.searchsorted(counts, max_samples)) + 1]


@dataclass
class _Problem:
    """What every representation is computed from: the histories, standardised by the fit part.

    The standardised inputs are computed on first use (the ground truth and the PSR need none).
    """

    fit: HistoryInputs
    evaluate: HistoryInputs
    n_components: int
    random_state: int
    psr_states: tuple | None

    @functools.cached_property
    def _scaler(self):
        return StandardScaler().fit(self.fit.X)

    @functools.cached_property
    def X_fit(self):
        return self._scaler.transform(self.fit.X)

    @functools.cached_property
    def X_eval(self):
        return self._scaler.transform(self.evaluate.X)


def _ground_truth(problem):
    return problem.evaluate.ground_truth, None


def _supervised(problem):
    forest = RandomForestRegressor(
        n_estimators=100, max_features=0.3, random_state=problem.random_state
    )
    truth = problem.fit.ground_truth
    forest.fit(problem.X_fit, truth.ravel() if truth.shape[1] == 1 else truth)
    return forest.predict(problem.X_eval).reshape(len(problem.X_eval), -1), None


def _psr(problem):
    fit_states, eval_states = problem.psr_states
    return _at_most(fit_states, eval_states, problem.n_components, problem.random_state), None


def _pca(problem):
    pca = PCA(problem.n_components, random_state=problem.random_state).fit(problem.X_fit)
    return pca.transform(problem.X_eval), None


def _autoencoder(problem):
    autoencoder = AutoEncoder(
        n_components=problem.n_components, random_state=problem.random_state, **BASELINE_FIT
    )
    with _convergence_recorded():
        states = autoencoder.fit(problem.X_fit).transform(problem.X_eval)
    return states, autoencoder


def _robotic_priors(problem):
    fit = problem.fit
    # continuous actions (the arm's commands) are grouped into k-means clusters for the
    # priors' same-action pairs
    clusters = _ACTION_CLUSTERS if fit.actions.ndim > 1 else None
    priors = RoboticPriors(
        n_components=problem.n_components, n_action_clusters=clusters,
        random_state=problem.random_state, **BASELINE_FIT,
    )  # fmt: skip
    with _convergence_recorded():
        priors.fit(problem.X_fit, actions=fit.actions, episode_starts=fit.episode_starts)
    return priors.transform(problem.X_eval), priors


# how each method of METHODS turns a _Problem into (states of the scored samples, the fitted
# estimator whose fit_rows are recorded, or None)
_REPRESENTATIONS = {
    "ground_truth": _ground_truth,
    "supervised": _supervised,
    "psr": _psr,
    "pca": _pca,
    "autoencoder": _autoencoder,
    "robotic_priors": _robotic_priors,
}


def check_methods(methods, with_psr=True):
    """``methods`` as a tuple in :data:`METHODS` order; None: all (``psr`` only ``with_psr``).

    Raises ValueError naming a method that is not in :data:`METHODS` or a repeated one.
    """
    if methods is None:
        return tuple(m for m in METHODS if with_psr or m != "psr")
    methods = (methods,) if isinstance(methods, str) else tuple(methods)
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods or len(set(methods)) < len(methods):
        raise ValueError(
            f"methods={list(methods)!r} must be distinct members of {METHODS} (at least one)"
        )
    return tuple(m for m in METHODS if m in methods)


def learned_representations(
    fit, evaluate, n_components, random_state, psr_states=None, max_fit_samples=None,
    progress=None, methods=None,
):  # fmt: skip
    """States of the ``evaluate`` samples from the methods of :data:`METHODS`.

    Each method depends only on the inputs and ``random_state`` (never on another method's
    fit), so any subset of them, computed in separate jobs, gives the same states.

    Parameters
    ----------
    fit, evaluate : HistoryInputs
    n_components : int
        Dimension of every unsupervised representation.
    random_state : int
    psr_states : tuple of 2 ndarrays or None
        PSR states of the ``fit`` and ``evaluate`` samples; None leaves ``psr`` out of the
        default ``methods``.
    max_fit_samples : int or None
        The baselines are fitted on at most the first this many ``fit`` samples (a prefix,
        so that the robotic priors keep their transitions); the PSR sees all of them.
    progress : callable or None
        Called with the method's name after each representation is computed.
    methods : str, sequence of str or None
        The methods to compute (:func:`check_methods`); ``psr`` needs ``psr_states``.

    Returns
    -------
    states : dict of str to ndarray of shape (n_eval_samples, n_dims)
        In :data:`METHODS` order.
    fits : pandas.DataFrame
        :func:`fit_rows` of the auto-encoder and the robotic priors among ``methods``
        (fitted with :data:`BASELINE_FIT`).
    """
    methods = check_methods(methods, with_psr=psr_states is not None)
    if "psr" in methods and psr_states is None:
        raise ValueError("methods include 'psr' but psr_states is None")
    if psr_states is not None and max_fit_samples is not None:
        psr_states = (psr_states[0][:max_fit_samples], psr_states[1])
    fit = HistoryInputs(*(array[:max_fit_samples] for array in vars(fit).values()))
    problem = _Problem(fit, evaluate, n_components, random_state, psr_states)
    report = progress or (lambda method: None)
    states, fitted = {}, {}
    for method in methods:
        states[method], estimator = _REPRESENTATIONS[method](problem)
        if estimator is not None:
            fitted[method] = estimator
        if method == "psr":
            order = np.random.default_rng([random_state, _CHANCE_STREAM]).permutation(
                len(states["psr"])
            )
            states["chance"] = states["psr"][order]
        report(method)
    return states, fit_rows(fitted)


def whitened(states):
    """``states`` centred and rotated onto their principal axes with unit variance.

    Directions whose variance is below 1e-12 of the largest are dropped, so the result does
    not depend on an invertible linear map of ``states`` (up to the round-off of the
    eigendecomposition and the sign of each axis, which distances do not see).
    """
    centred = states - states.mean(axis=0)
    variances, axes = np.linalg.eigh(np.cov(centred, rowvar=False).reshape(states.shape[1], -1))
    keep = variances > 1e-12 * max(variances.max(), 0.0)
    if not keep.any():
        return centred[:, :1] * 0.0
    return centred @ (axes[:, keep] / np.sqrt(variances[keep]))


@contextlib.contextmanager
def _convergence_recorded():
    """A baseline's ConvergenceWarning goes to the log: the scores table records the fit."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ConvergenceWarning)
        yield
    for warning in caught:
        _LOG.warning("%s (flagged in the scores table)", warning.message)


def fit_rows(fitted):
    """Tidy rows (method, metric, value) of how each fit ended: :data:`FIT_METRICS`."""
    rows = []
    for method, estimator in fitted.items():
        _LOG.info("%s: %s after %d iterations", method, estimator.stop_reason_, estimator.n_iter_)
        rows += [
            (method, "fit_converged", float(estimator.converged_)),
            (method, "fit_iterations", float(estimator.n_iter_)),
        ]
    return pd.DataFrame(rows, columns=["method", "metric", "value"]).astype({"value": float})


def _at_most(fit_states, eval_states, n_components, random_state):
    """``eval_states`` reduced to ``n_components`` by PCA on ``fit_states`` if larger."""
    if fit_states.shape[1] <= n_components:
        return eval_states
    return PCA(n_components, random_state=random_state).fit(fit_states).transform(eval_states)


def score_rows(states, ground_truth, k=5, n_neighbors=10, random_state=0, progress=None):
    """Tidy rows (method, metric, value) of :data:`METRICS` for every representation.

    ``progress(method)`` is called after each representation is scored.
    """
    rows = []
    for method, learned in states.items():
        quality = nieqa(learned, ground_truth, n_neighbors=n_neighbors, random_state=random_state)
        values = (
            knn_mse(learned, ground_truth, k=k),
            knn_mse(whitened(learned), ground_truth, k=k),
            quality.local_measure,
            quality.global_measure,
            gtc(learned, ground_truth).mean,
        )
        rows.extend((method, metric, float(v)) for metric, v in zip(METRICS, values, strict=True))
        if progress is not None:
            progress(method)
    return pd.DataFrame(rows, columns=["method", "metric", "value"])


def representation_order(method):
    """Table position of ``method``: :data:`REPRESENTATIONS` order, compare's models after."""
    return REPRESENTATIONS.index(method) if method in REPRESENTATIONS else len(REPRESENTATIONS)


def summarise_scores(tidy):
    """Per data set, method and metric: mean and 95% CI over seeds, one column per metric.

    Each interval stays inside its metric's range (:data:`METRIC_RANGES`); one seed has none.
    The table's ``flag`` column names a baseline whose fit did not converge in some seeds
    (:func:`fit_rows`): its scores are those of an unfinished fit.
    """
    keys = ["data", "method", "metric"]
    summary = pd.concat(
        [
            group_intervals(tidy[tidy["metric"] == metric], keys, bounds=METRIC_RANGES[metric])
            for metric in METRICS
            if (tidy["metric"] == metric).any()
        ],
        ignore_index=True,
    ).rename(columns={"n": "seeds", "ci95_low": "low", "ci95_high": "high"})
    summary["cell"] = [
        f"{m:.4g} [{lo:.4g}, {hi:.4g}]" if np.isfinite(lo) else f"{m:.4g} (one seed)"
        for m, lo, hi in summary[["mean", "low", "high"]].itertuples(index=False)
    ]
    table = summary.pivot_table(
        index=["data", "method"], columns="metric", values="cell", aggfunc="first"
    ).reset_index()
    table["_order"] = table["method"].map(representation_order)
    table = table.sort_values(["data", "_order"]).drop(columns="_order")
    table["flag"] = [
        _fit_flag(tidy, data, method) for data, method in table[["data", "method"]].values
    ]
    return summary.drop(columns="cell"), table[["data", "method", *METRICS, "flag"]]


def _fit_flag(tidy, data, method):
    """``"not converged in k of n seeds"`` for a baseline whose fit did not converge, else ""."""
    rows = tidy[(tidy["data"] == data) & (tidy["method"] == method)]
    converged = rows.loc[rows["metric"] == "fit_converged", "value"]
    failed = int((converged == 0).sum())
    return f"NOT CONVERGED in {failed} of {len(converged)} seeds" if failed else ""


def plot_projections(panels, path):
    """One row per data set: 2-D projections (PCA beyond 2 dimensions) of each
    representation, coloured by the first ground-truth dimension.

    ``panels`` is a list of ``(experiment, states, ground_truth)`` with ``states`` a dict
    method -> (n_samples, n_dims).
    """
    plt = pyplot()
    n_columns = max(len(states) for _, states, _ in panels)
    fig, axes = plt.subplots(
        len(panels), n_columns, figsize=(2.6 * n_columns, 2.8 * len(panels)), squeeze=False
    )
    for row, (experiment, states, ground_truth) in zip(axes, panels, strict=True):
        for ax in row[len(states) :]:
            ax.set_axis_off()
        for ax, (method, learned) in zip(row, states.items(), strict=False):
            learned = learned.reshape(len(learned), -1)
            if learned.shape[1] > 2:
                learned = PCA(2, random_state=0).fit_transform(learned)
            y = learned[:, 1] if learned.shape[1] > 1 else np.zeros(len(learned))
            ax.scatter(learned[:, 0], y, c=ground_truth.reshape(len(learned), -1)[:, 0], s=3)
            ax.set_title(f"{experiment}: {method}", fontsize=8)
            ax.set_xticks([])
            ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def psr_training(data, pool, point, psr):
    """The training episodes srl's PSR of experiment ``point`` was fitted on (rules inhand_fit,
    wam_fit): the pool of the experiment's training split in the point's data-seed order, cut
    where the point's training set ends. The baselines fit on these episodes too, so every
    representation of one seed learns from that seed's data."""
    if data == "inhand":
        return point_training(pool, point, psr.window)
    if data == "wam":
        return seed_training(pool, point)
    raise ValueError(f"data={data!r} must be one of {DATA}")


def history_window(data, psr, fit):
    """``(window, n_actions)`` of the data set's histories: what its PSR's features see.

    In-hand: the window m of the experiment's fitted TPSR ``psr``, its discrete actions
    one-hot over the actions of the ``fit`` episodes (as the TPSR counts them). Arm: one
    frame, continuous actions.
    """
    if data == "inhand":
        return psr.window, int(max(t.actions.max() for t in fit)) + 1
    if data == "wam":
        return 1, None
    raise ValueError(f"data={data!r} must be one of {DATA}")


def selection_point(data, seed, config):
    """The point of ``data``'s experiment whose validation choice srl's PSR of ``seed`` takes.

    In-hand: the TPSR of ``srl.inhand.features`` and rank ``n_components`` at the largest
    ``inhand.n_windows``; arm: the HSE-PSR of rank ``srl.wam.rank`` at the largest
    ``wam.train_sizes``; the experiment's seed ``seed``: srl's seeds are data seeds, so each
    must be one of the experiment's. Raises ValueError naming the srl key when the experiment
    has no such point.
    """
    section, settings = config[data], config["srl"][data]
    if data == "inhand":
        point = {"features": settings["features"], "rank": settings["n_components"],
                 "n_windows": max(section["n_windows"])}  # fmt: skip
        swept = {"features": section["features"], "rank": section["ranks"]}
        keys = {"features": "features", "rank": "n_components"}
    elif data == "wam":
        point = {"method": "hsepsr", "train_size": max(section["train_sizes"]),
                 "rank": settings["rank"]}  # fmt: skip
        swept = {"rank": section["ranks"]}  # wam.smk requires hsepsr among wam.methods
        keys = {"rank": "rank"}
    else:
        raise ValueError(f"data={data!r} must be one of {DATA}")
    for column, values in swept.items():
        if point[column] not in values:
            raise ValueError(
                f"config key srl.{data}.{keys[column]}={point[column]!r} must be one of "
                f"{data}.{'ranks' if column == 'rank' else column}={values} (srl's PSR takes "
                f"that experiment's validation choice)"
            )
    if seed not in section["seeds"]:
        raise ValueError(
            f"config key srl.seeds holds {seed}, which must be one of {data}.seeds="
            f"{section['seeds']} (srl scores that seed's PSR, on that seed's training data)"
        )
    return {**point, "seed": seed}


def check_config(config):
    """The cross-key checks of config ``srl`` (the schema checks each key alone).

    srl's seeds are data seeds: when a data set is one of compare's worlds, compare's models
    of each seed are scored on it, so each must be one of ``compare.seeds``; and each data
    set's PSR of each seed must be a point of its experiment (:func:`selection_point`).
    Raises ValueError naming the key.
    """
    section, compare = config["srl"], config["compare"]
    if set(DATA) & set(compare["worlds"]):
        for seed in section["seeds"]:
            require_member("srl.seeds", seed, "compare.seeds", compare["seeds"])
    for data, seed in itertools.product(DATA, section["seeds"]):
        selection_point(data, seed, config)


def sweep(config):
    """The points of srl: test, every data set x seed (joined by rule srl_point); ``methods``,
    each of those x every representation, one srl_represent job each (:data:`METHODS` and
    the ``compare_<model>`` of compare's models on the data set's world, fitted by rule
    compare_fit, a plug-in's of ``compare.model_plugins`` among them); ``figure``, the
    first seed's points (one row each in the projections figure)."""
    check_config(config)
    section, compare = config["srl"], config["compare"]
    import_plugins(compare.get("model_plugins", []))
    test = points(itertools.product(DATA, section["seeds"]), ["data", "seed"])
    rows = [
        (data, seed, method)
        for data, seed in itertools.product(DATA, section["seeds"])
        for method in [
            *METHODS,
            *catalogue_methods(compare["models"] if data in compare["worlds"] else [], data),
        ]
    ]
    figure = select_points(test, seed=section["seeds"][0])
    methods = points(rows, ["data", "seed", "method"])
    return Sweep(test, named={"methods": methods, "figure": figure})


def psr_point(config, data, seed):
    """The point of ``data``'s experiment whose fitted model is srl's PSR of ``seed``: its
    selected variant at :func:`selection_point` (rules inhand_fit and wam_fit)."""
    return {**selection_point(data, seed, config), "variant": SELECTED_VARIANT}


def compare_model_files(config, data, method, seed):
    """The file of compare's fitted model that srl ``method`` of ``data`` and ``seed`` reads
    (rule compare_fit): for a ``compare_<model>`` method, ``<model>`` on world ``data`` at
    its largest training size and seed ``seed`` (one of compare's: :func:`check_config`);
    none for another method."""
    if not method.startswith(CATALOGUE_PREFIX):
        return []
    model_file = COMPARE_MODEL_FILE.format(
        world=data, model=method.removeprefix(CATALOGUE_PREFIX),
        train_size=max(config["compare"][data]["train_sizes"]), seed=seed,
    )  # fmt: skip
    return [model_file]


# how each data set's PSR filter meets a step it cannot update: the TPSR restarts (counted
# nowhere: the states are what is scored), the HSE-PSR raises
ON_INVALID = {"inhand": "restart", "wam": "raise"}


def psr_states(psr, trajectories, window, on_invalid):
    """PSR states of the steps :func:`history_inputs` keeps (those with a full history).

    Every trajectory is filtered from the initial state in one batch: the model protocol's
    ``filter_many``, where all sequences advance together and each step is one product over
    the batch (TPSR eqs. 15-16; HSE-PSR eqs. 18-19, its eq. 20 per sequence). The states equal
    per-trajectory ``filter`` up to round-off in those products, within 1e-9 of the largest
    state entry (``tests/unit/test_experiment_srl.py`` checks it against per-trajectory filtering;
    the scores, written with 6 significant digits, do not move).

    Returns
    -------
    ndarray of shape (n_samples, rank)
    """
    kept = [t for t in as_trajectory_list(trajectories) if len(t) >= window]
    states = psr.filter_many(kept, on_invalid=on_invalid)
    return np.concatenate([part[window - 1 :] for part in states])


def run_point(data, fit, evaluate, settings, psr, seed, k, n_neighbors, max_fit_samples,
              progress=None, methods=None):  # fmt: skip
    """One data set and seed: the experiment's PSR states and every baseline, scored (paper 002).

    ``fit`` and ``evaluate`` are the PSR's training episodes (:func:`psr_training`) and the
    experiment's test split, ``psr`` its
    selected, fitted PSR (rules inhand_fit and wam_fit; its window sets every method's
    history). The baselines are fitted on ``fit`` and everything is scored on ``evaluate``.
    ``methods`` (:func:`check_methods`, default all of :data:`METHODS`) computes only some of
    them: each method's rows and states do not depend on the others, so the workflow runs one
    job per method and :func:`combine_methods` joins them into what one call with every
    method returns. Only the episodes that hold the first ``max_fit_samples`` fit histories
    (:func:`fit_prefix`) are turned into histories or filtered.

    Returns ``(scores, states)``: tidy score rows (``experiment, method, data, seed,
    metric, value``) and the states of the scored samples by method; the scores include
    :func:`fit_rows` (how the auto-encoder's and the robotic priors' fits ended).
    ``progress(done, total)`` is called after the PSR's filtering, each representation and
    each representation's scores (``log_progress``).
    """
    methods = check_methods(methods)
    # the PSR filter, then each representation and its scores (the PSR's chance row: its scores)
    total = 2 * len(methods) + 2 * ("psr" in methods)
    steps = iter(range(1, total + 1))
    clock = [time.perf_counter(), time.process_time()]

    def report(stage):
        # CPU seconds beside wall seconds: on a shared machine the wall time measures the load
        now = [time.perf_counter(), time.process_time()]
        wall, cpu = (a - b for a, b in zip(now, clock, strict=True))
        _LOG.info("srl %s seed %s: %s done (%.1f s, %.1f s CPU)", data, seed, stage, wall, cpu)
        clock[:] = now
        if progress is not None:
            progress(next(steps), total)

    fit, evaluate = as_trajectory_list(fit), as_trajectory_list(evaluate)
    _LOG.info("%s: %d episodes to fit on, %d to score on", data, len(fit), len(evaluate))
    window, n_actions = history_window(data, psr, fit)
    prefix = fit_prefix(fit, window, max_fit_samples)
    states_of_psr = None
    if "psr" in methods:
        states_of_psr = tuple(
            psr_states(psr, part, window, ON_INVALID[data]) for part in (prefix, evaluate)
        )
        report(f"PSR filter of {len(prefix) + len(evaluate)} episodes")
    fit_inputs, eval_inputs = (history_inputs(p, window, n_actions) for p in (prefix, evaluate))
    states, fits = learned_representations(
        fit_inputs, eval_inputs, settings["n_components"], seed, psr_states=states_of_psr,
        max_fit_samples=max_fit_samples, progress=report, methods=methods,
    )  # fmt: skip
    scores = score_rows(
        states, eval_inputs.ground_truth, k, n_neighbors, seed,
        progress=lambda method: report(f"scores of {method}"),
    )  # fmt: skip
    scores = pd.concat([scores, fits], ignore_index=True) if len(fits) else scores
    return _labelled(scores, data, seed), states


def _labelled(scores, data, seed):
    """Score rows (method, metric, value) with the point's columns, as the tables read them."""
    _LOG.info("scores:\n%s", scores)
    scores.insert(0, "experiment", DECLARATION.name)
    scores.insert(2, "data", data)
    scores.insert(3, "seed", seed)
    return scores


def catalogue_methods(models, data):
    """The srl methods of compare's ``models`` with a state that run on world ``data``."""
    return [
        CATALOGUE_PREFIX + name
        for name in models
        if model_entry(name).has_state and cannot_run(name, data) is None
    ]


def catalogue_states(model, trajectories, window):
    """States of compare's fitted ``model`` (:mod:`psrcore.adapters`) after every step
    :func:`history_inputs` keeps; the filter restarts as the PSR's does (a step it cannot
    update takes the initial state)."""
    kept = [t for t in as_trajectory_list(trajectories) if len(t) >= window]
    run = model.run(kept)
    initial = model.model.initial_state()
    parts = [np.where(np.isnan(part), initial, part)[window - 1 :] for part in run.states]
    return np.concatenate(parts)


def run_catalogue_point(data, method, model, fit, evaluate, settings, psr, seed, k,
                        n_neighbors, max_fit_samples, progress=None, reason=""):  # fmt: skip
    """One data set and seed: the states of compare's fitted ``model`` (srl ``method``), scored.

    The samples and ground truth are :func:`run_point`'s (the histories of the experiment's
    PSR ``psr``); the states are reduced to ``settings["n_components"]`` by PCA fitted on the
    first ``max_fit_samples`` states of ``fit``, as the PSR's. Returns ``(scores, states)``
    as :func:`run_point` does for one method; a key compare could not fit (``model`` None,
    ``reason`` why) gives NaN scores and no states. ``progress(done, total)`` is called after
    the states and after their scores.
    """
    report = progress or (lambda done, total: None)
    if model is None:
        _LOG.warning("%s on %s has no fitted model: %s", method, data, reason)
        rows = pd.DataFrame({"method": method, "metric": METRICS, "value": np.nan})
        report(2, 2)
        return _labelled(rows, data, seed), {}
    fit, evaluate = as_trajectory_list(fit), as_trajectory_list(evaluate)
    window, n_actions = history_window(data, psr, fit)
    fit_states = catalogue_states(model, fit_prefix(fit, window, max_fit_samples), window)
    eval_states = catalogue_states(model, evaluate, window)
    states = {method: _at_most(fit_states[:max_fit_samples], eval_states,
                               settings["n_components"], seed)}  # fmt: skip
    report(1, 2)
    truth = history_inputs(evaluate, window, n_actions).ground_truth
    scores = score_rows(states, truth, k, n_neighbors, seed)
    report(2, 2)
    return _labelled(scores, data, seed), states


def combine_methods(parts):
    """One point's ``(scores, states)`` from :func:`run_point` results of disjoint methods.

    The score rows of every representation in :data:`REPRESENTATIONS` order, then the
    :data:`FIT_METRICS` rows, as one :func:`run_point` call with all those methods orders
    them; the states in :data:`REPRESENTATIONS` order.
    """
    states = {}
    for _, part_states in parts:
        for method in part_states:
            if method in states:
                raise ValueError(f"method {method!r} is in more than one part")
        states.update(part_states)
    scores = pd.concat([part for part, _ in parts], ignore_index=True)
    is_fit = scores["metric"].isin(FIT_METRICS)
    rank = scores["method"].map(representation_order) + (len(REPRESENTATIONS) + 1) * is_fit
    scores = scores.iloc[np.argsort(rank.to_numpy(), kind="stable")].reset_index(drop=True)
    return scores, {method: states[method] for method in sorted(states, key=representation_order)}

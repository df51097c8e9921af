"""The in-hand manipulation experiment of paper 000: fit, embed, filter, plan, execute.

Workflow scripts call these functions with trajectories from the Drake world
(``envs_drake.inhand``) and, for the closed loop, the world itself; psrcore only
needs an object with ``step(action) -> (observation, label)``, so the same code
runs on any simulator (the tests use a known POMDP).
"""

import itertools
import logging
from dataclasses import dataclass

import numpy as np
import pandas as pd

from psrcore.data import Trajectory, data_seed_order
from psrcore.experiments.declaration import (
    PAPER_ALL_VARIANT,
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
    product_points,
    require_member,
    select_points,
    split_files,
    with_candidates,
    with_variants,
)
from psrcore.models import make_estimator
from psrcore.planning.calibrating import OraclePolicy, RandomPolicy
from psrcore.planning.embedded import BeliefSpace
from psrcore.planning.informative import InformativePolicy, end_hypotheses
from psrcore.selection import read_chosen, select
from psrcore.utils.random import make_rng
from psrcore.utils.stats import group_intervals
from psrcore.utils.tables import prepend_columns
from psrcore.utils.validation import is_positive_integer, is_positive_number, is_positive_or_median

EXPERIMENT = "inhand"
_LOG = logging.getLogger(__name__)
_OVERALL = "step.isna()"

GOALS_TABLE = "goals.csv"  # the closed loop's tidy goal rows of a test point
DECLARATION = Experiment(
    name=EXPERIMENT,
    category="In-hand TPSR (paper 000)",
    method_axis="features",
    methods=("rbf", "string"),
    methods_key="features",
    point_rule="inhand_point",
    metrics=(
        Metric("mean_abs_error_deg", "filtering.csv", where=_OVERALL),
        Metric("mean_axis_error_deg", "filtering.csv", where=_OVERALL),
        Metric("filter_restarts", "filtering.csv", metric="restarts", where=_OVERALL),
        Metric("goal_success_rate", GOALS_TABLE, lower_is_better=False, metric="success"),
    ),
    selection_metric="mean_abs_error_deg",
    # eqs. 14/16's kernel width: the paper uses the features' width (the median trick)
    tunables=(
        Tunable(
            "observation_bandwidth",
            "model",
            "'median' or a number > 0 (mm^2)",
            is_positive_or_median,
        ),
    ),
    paper_rules=(
        # paper 000 gives no width: the median trick is paper 001's rule (its eq. 9)
        PaperRule("observation_bandwidth", "model", None, source="paper 001's median rule"),
        PaperRule("transition_label_gap", "space", None),  # §IV-C: every neighbour lends
        PaperRule("learn_transitions", "space", False),  # §V-C: one plan per goal
    ),
    # §IV-C leaves N(b) and the pooling open: chosen by closed loops on validation worlds
    plan_tunables=(
        Tunable("n_neighbors", "space", "an integer >= 1", is_positive_integer),
        Tunable("policy_neighbors", "space", "an integer >= 1", is_positive_integer),
        Tunable("transition_label_gap", "space", "a number > 0 (degrees)", is_positive_number),
        Tunable("uncertainty_threshold", "space", "a number > 0 (degrees)", is_positive_number),
        Tunable(
            "learn_transitions", "space", "true or false", lambda value: isinstance(value, bool)
        ),
    ),
    plan_metric=Metric("new_goal_success_rate", "scores.csv", lower_is_better=False),
    plan_keys=("method", "rank", "n_windows"),
    targets=(
        "results/tables/inhand_filtering.csv",
        "results/tables/inhand_goals.csv",
        "results/tables/inhand_selection.csv",
        "results/tables/inhand_plan_selection.csv",
        "results/figures/inhand_fig2c_features.png",
        "results/figures/inhand_fig3_bspace.png",
        "results/figures/inhand_fig4_filtering.png",
        "results/figures/inhand_fig5_values.png",
    ),
)

# The closed loop's action rules (config inhand.policies): "paper" is §V-C's greedy action of
# the nearest embedded state, "averaged" averages Q over the ``space.policy_neighbors``
# nearest, "informative" pushes for information where the marker's end is uncertain
# (psrcore.planning.informative) and acts as "averaged" elsewhere. "random" and "oracle"
# calibrate them (psrcore.planning.calibrating): uniform pushes, and the same value
# iteration acting on the true angle.
POLICIES = ("paper", "averaged", "informative", "random", "oracle")
_RANDOM_POLICY_STREAM = 7  # make_rng key of the random policy's pushes (after the seed)
# the policy whose validation closed loops choose the plan settings (config inhand.plan_tune)
PLAN_POLICY = "informative"
# angles past which the closed loop counts confusions of the marker's two ends, degrees
END_CONFUSION_FROM_DEG = 60.0


@dataclass(frozen=True)
class Goal:
    """A target set of vision labels (marker angles in degrees), paper 000 §V-C."""

    name: str
    low: float = -np.inf
    high: float = np.inf

    def __call__(self, labels):
        labels = np.asarray(labels, dtype=float)
        return (labels > self.low) & (labels < self.high)


# Paper 000, §V-C, in the order they are commanded.
PAPER_GOALS = (
    Goal("below -45", high=-45.0),
    Goal("over +60", low=60.0),
    Goal("between -5 and +5", low=-5.0, high=5.0),
    Goal("over +85", low=85.0),
)


def windows_per_episode(n_steps, window):
    """Suffix windows of length ``2 window`` in an episode of ``n_steps`` steps (Alg. 1)."""
    return max(n_steps - 2 * window + 1, 0)


def training_prefix(trajectories, n_windows, window):
    """The first steps of the exploration chunks, in order, that give ``n_windows`` windows.

    Each chunk of ``n`` steps yields ``n - 2 window + 1`` suffix windows; the
    last chunk used is cut so that the total is exactly ``n_windows``.
    """
    trajectories = [trajectories] if isinstance(trajectories, Trajectory) else list(trajectories)
    available = sum(windows_per_episode(len(t), window) for t in trajectories)
    if n_windows > available:
        raise ValueError(f"n_windows={n_windows} exceeds the {available} windows of the trace")
    prefix, missing = [], n_windows
    for trajectory in trajectories:
        if missing <= 0:
            break
        take = min(missing, windows_per_episode(len(trajectory), window))
        if take <= 0:
            continue
        n_steps = take + 2 * window - 1
        labels = None if trajectory.labels is None else trajectory.labels[:n_steps]
        prefix.append(
            Trajectory(trajectory.actions[:n_steps], trajectory.observations[:n_steps], labels)
        )
        missing -= take
    return prefix


def fit_tpsr(train, model_params):
    """The catalogue's TPSR of ``model_params["features"]`` (``tpsr_<features>``, Alg. 1)
    fitted on ``train``; the other entries are its parameters, ``random_state`` its seed."""
    params = dict(model_params)
    name, seed = f"tpsr_{params.pop('features')}", params.pop("random_state", None)
    return make_estimator(name, params, seed).fit(train)


def fit_model_and_space(train, model_params, space_params):
    """TPSR (Alg. 1) on ``train`` and the B-space populated from it (§IV-C)."""
    model = fit_tpsr(train, model_params)
    return model, BeliefSpace(**space_params).populate(model, train)


def point_training(trace, point, window):
    """A sweep point's training episodes: those that give its first ``n_windows`` windows of
    length ``2 window``, from the pool ``trace`` in the order of the point's data seed
    (:func:`psrcore.data.data_seed_order`)."""
    return training_prefix(data_seed_order(trace, point["seed"]), point["n_windows"], window)


def _point_training(trace, point, model, space, chosen):
    """The point's TPSR and B-space parameters and its training windows."""
    model_params, space_params = point_settings(point, model, space, chosen)
    return model_params, space_params, point_training(trace, point, model_params["window"])


def fit_point(trace, point, model, space, chosen=None):
    """The TPSR and populated B-space of a sweep point (:func:`point_settings`), fitted on
    the first ``point["n_windows"]`` windows of the pool ``trace`` in the point's data-seed
    order (:func:`psrcore.data.data_seed_order`)."""
    fitted, _ = fit_point_model(trace, point, model, space, chosen)
    return fitted, populate_point(fitted, trace, point, model, space, chosen)


def fit_point_model(trace, point, model, space, chosen=None):
    """The TPSR of a sweep point alone (rule inhand_fit): ``(fitted, model_params)``.

    The plan settings shape only the B-space, so one TPSR serves every plan candidate.
    """
    model_params, _, train = _point_training(trace, point, model, space, chosen)
    return fit_tpsr(train, model_params), model_params


def populate_point(fitted, trace, point, model, space, chosen=None):
    """The B-space of a sweep point (§IV-C) populated from its training windows by the
    point's ``fitted`` TPSR (:func:`fit_point_model`)."""
    _, space_params, train = _point_training(trace, point, model, space, chosen)
    embedded = BeliefSpace(**space_params).populate(fitted, train)
    _LOG.info("TPSR rank %d, %d embedded states", fitted.rank_, len(embedded.states_))
    return embedded


def filtering_table(model, space, tests):
    """Label of the nearest embedded state vs ground truth after every step (§V-B, Fig. 4).

    Returns one row per held-out sequence and step with ``true_label``,
    ``embedded_label``, ``abs_error``, ``axis_error`` and ``restarted``: spectral estimates
    can give an observed event a non-positive probability, and a short training set may
    lack an action; the filter then restarts from b_star (``on_invalid="restart"`` of
    :mod:`psrcore.base`) and the step is flagged. ``axis_error`` is the error of the marker's
    axis, i.e. modulo 180 degrees: the pressure moments of a pen and of the same pen turned
    end over end are the same (Fig. 2(b)), so it separates tracking the axis from telling
    the ends apart.
    """
    tables = []
    all_states, all_restarts = model.filter_many(tests, on_invalid="restart", return_restarts=True)
    for sequence, (trajectory, states, restarts) in enumerate(
        zip(tests, all_states, all_restarts, strict=True)
    ):
        tables.append(
            pd.DataFrame(
                {
                    "sequence": sequence,
                    "step": np.arange(1, len(trajectory) + 1),
                    "true_label": np.asarray(trajectory.labels, dtype=float),
                    "embedded_label": space.labels_[space.nearest(states)].astype(float),
                    "restarted": restarts,
                }
            )
        )
    table = pd.concat(tables, ignore_index=True)
    table["abs_error"] = (table["true_label"] - table["embedded_label"]).abs()
    table["axis_error"] = axis_error_deg(table["true_label"], table["embedded_label"])
    return table


def axis_error_deg(angle, other):
    """Angle between two axes in degrees, in [0, 90]: the difference modulo 180."""
    return 90.0 - np.abs((np.asarray(angle) - np.asarray(other)) % 180.0 - 90.0)


def variant_runs(variant, closed_loop=True):
    """Whether a test point of ``variant`` runs at a training size with (``closed_loop``) or
    without closed loops. Without them a point only filters, and the variant of a B-space rule
    (``part`` "space": planning only, the read-out is the nearest embedded state whatever
    its value) would repeat the selected variant's filtering."""
    if closed_loop or variant in (SELECTED_VARIANT, PAPER_ALL_VARIANT):
        return True
    return DECLARATION.paper_rule(variant).part != "space"


def variant_policies(variant, policies, closed_loop=True):
    """The closed-loop policies a test point of ``variant`` runs.

    Every one of ``policies`` (config) on the selected variant, the paper's (§V-C) on
    ``paper_all`` (paper 000's method as published), the first of ``policies`` on a
    variant reverting one departure; none at a training size without closed loops
    (``closed_loop`` False: config ``inhand.closed_loop_windows``).
    """
    if not closed_loop:
        return []
    if variant == SELECTED_VARIANT:
        return list(policies)
    return ["paper"] if variant == PAPER_ALL_VARIANT else list(policies[:1])


def closed_loop_policy(name, model, space, world=None, seed=0):
    """The action rule ``b -> action`` of policy ``name`` (:data:`POLICIES`).

    ``oracle`` reads the true angle of ``world``; ``random`` draws from the stream of
    ``seed`` (an int or a tuple of ints, :func:`psrcore.utils.random.make_rng`'s keys).
    """
    if name == "paper":
        return lambda b: space.policy(b, policy_neighbors=1)
    if name == "averaged":
        return space.policy
    if name == "informative":
        return InformativePolicy(model, space)
    if name == "random":
        keys = seed if isinstance(seed, tuple) else (seed,)
        return RandomPolicy(space.n_actions_, make_rng(*keys, _RANDOM_POLICY_STREAM))
    if name == "oracle":
        if world is None:
            raise ValueError("policy='oracle' reads the true angle: pass the world")
        return OraclePolicy(space, world.marker_angle_deg)
    raise ValueError(f"policy={name!r} must be one of {POLICIES}")


def is_end_confused(true_label, embedded_label):
    """Whether a read-out points the marker's other end: more than 90 deg off, modulo 360."""
    return end_hypotheses(embedded_label, np.asarray(true_label)).astype(bool)


# one row per closed-loop step (:func:`execute_goals`)
EXECUTION_COLUMNS = [
    "goal_index",
    "goal",
    "step",
    "action",
    "informative",
    "label",
    "embedded_label",
    "reached",
    "restarted",
    "held_at_start",
]


def execute_goals(
    model,
    space,
    world,
    goals=PAPER_GOALS,
    max_steps=30,
    progress=None,
    initial_label=None,
    policy=None,
):
    """Closed loop (§V-C): plan each goal by value iteration and act until it is reached.

    The state is filtered through every action and observation, and the next action is
    ``policy(b)`` (default: ``space.policy``, the greedy one of the embedded states near
    b; see :func:`closed_loop_policy`). With ``space.learn_transitions`` each push, as the
    nearest embedded states before and after it, joins the pooled transitions of the run
    and the goal is re-planned (:meth:`~psrcore.planning.embedded.BeliefSpace.plan`).
    Returns one row per step (goal, step, action, informative, label, embedded_label,
    reached, restarted, held_at_start) so figures can draw the executions:
    ``informative`` says the push was taken for information
    (:class:`~psrcore.planning.informative.InformativePolicy`), ``embedded_label`` is the
    label of the embedded state nearest to the state filtered after the step.
    ``held_at_start`` says whether the goal already held when it was commanded: by the last
    label of the previous goal, or for the first goal by ``initial_label`` (False if None).
    ``progress``, if given, is called as ``progress(steps, len(goals) * max_steps)`` after
    each action (steps a goal does not need are counted when it is reached).
    """
    policy = space.policy if policy is None else policy
    b, rows, experience = model.initial_state(), [], []
    nearest = space.nearest(b)
    total = len(goals) * max_steps
    label = initial_label
    for goal_index, goal in enumerate(goals):
        held = label is not None and bool(goal(label))
        space.plan(goal, experience)
        if hasattr(policy, "plan"):  # a policy with its own planner (OraclePolicy)
            policy.plan(goal)
        for step in range(1, max_steps + 1):
            action = policy(b)
            informative = bool(getattr(policy, "last_informative_", False))
            observation, label = world.step(action)
            b, restarted = model.update(
                b, action, observation, on_invalid="restart", return_restart=True
            )
            reached = bool(goal(label))
            before, nearest = nearest, space.nearest(b)
            embedded = float(space.labels_[nearest])
            if space.learn_transitions:  # the push joins the pooled transitions, re-plan
                experience.append((before, action, nearest))
                space.plan(goal, experience)
            rows.append(
                (goal_index, goal.name, step, action, informative, float(label), embedded,
                 reached, restarted, held)
            )  # fmt: skip
            if progress is not None:
                progress(goal_index * max_steps + (max_steps if reached else step), total)
            if reached:
                break
        _LOG.info("goal %r: reached=%s after %d steps", goal.name, reached, step)
    return pd.DataFrame(rows, columns=EXECUTION_COLUMNS)


def filtering_rows(table, point):
    """Tidy filtering metrics: mean absolute label error per step and overall (``step`` NaN)."""
    per_step = table.groupby("step")["abs_error"].mean()
    rows = [(float(step), "mean_abs_error_deg", value) for step, value in per_step.items()]
    rows.append((np.nan, "mean_abs_error_deg", table["abs_error"].mean()))
    rows.append((np.nan, "mean_axis_error_deg", table["axis_error"].mean()))
    rows.append((np.nan, "restarts", float(table["restarted"].sum())))
    return _with_point(pd.DataFrame(rows, columns=["step", "metric", "value"]), point)


def goal_rows(summary, point):
    """Tidy goal metrics: success, steps and held_at_start per goal."""
    melted = summary.melt(
        id_vars=["goal_index", "goal"],
        value_vars=["success", "steps", "held_at_start", "pushes", "steps_past_60", "end_confused"],
        var_name="metric",
        value_name="value",
    )
    return _with_point(melted, point)


def _with_point(table, point):
    columns = {"experiment": EXPERIMENT, "method": point["features"]}
    columns.update({k: v for k, v in point.items() if k != "features"})
    return prepend_columns(table, columns)


def _summary_keys(tidy):
    return [key for key in ("method", "variant", "policy", "rank", "n_windows") if key in tidy]


def summarise_filtering(tidy):
    """Overall filtering error per sweep point but the seed: mean and 95% CI over seeds.

    Intervals stay inside the errors' ranges: >= 0 deg, and <= 90 deg for the axis error.
    """
    keys = _summary_keys(tidy)
    overall = tidy[tidy["step"].isna()]
    error = _summarise(
        overall[overall["metric"] == "mean_abs_error_deg"], keys, "mean_abs_error_deg",
        bounds=(0, None),
    )  # fmt: skip
    axis = _summarise(
        overall[overall["metric"] == "mean_axis_error_deg"], keys, "mean_axis_error_deg",
        bounds=(0, 90),
    )  # fmt: skip
    return error.merge(axis, on=keys, how="left")


def summarise_goals(tidy, max_steps, min_goals=3):
    """Per goal and sweep point: success rate (Wilson 95% CI), steps and pushes (t CI) over seeds.

    The steps' interval stays inside [0, ``max_steps``] (the pushes a goal is given);
    ``pushes`` counts a goal's pushes whether or not it was reached.

    A closed-loop run is one seed's, or with a ``loop`` column one loop of one seed's.
    Rows after the goals are shares of the runs that reached at least
    ``min_goals``, and all, of the ``n`` goals: ``"at least {m} of {n}"`` counts every
    reached goal, ``"... not held at start"`` only goals that did not already hold when
    they were commanded (a failed goal can leave the pen inside the next one), and
    ``"every goal not held at start"`` whether each goal that did not hold when commanded was
    reached (a run starting inside the first goal can reach at most 3 such goals). The last row,
    ``"end confusion past 60"``, has the ``end_confusion_rate``: per seed, the share of the
    closed loop's steps past +-60 deg whose read-out points the marker's other end, with a
    t interval over seeds.
    """
    keys = [*_summary_keys(tidy), "goal_index", "goal"]
    point = [*_summary_keys(tidy), "seed", *(["loop"] if "loop" in tidy else [])]
    outcomes = tidy[tidy["metric"] == "success"]
    held = tidy.loc[tidy["metric"] == "held_at_start", [*point, "goal_index", "value"]]
    merged = outcomes.merge(
        held.rename(columns={"value": "held"}), on=[*point, "goal_index"], how="left"
    )
    new_successes = merged.assign(value=merged["value"] * (1 - merged["held"])).drop(columns="held")
    rows, offset = [outcomes], 0
    for successes, suffix in ((outcomes, ""), (new_successes, " not held at start")):
        per_seed = successes.groupby(point, as_index=False).agg(
            reached=("value", "sum"), n_goals=("goal_index", "nunique")
        )
        for least in sorted({min_goals, *per_seed["n_goals"]}):
            rows.append(
                per_seed.assign(
                    value=(per_seed["reached"] >= least).astype(int),
                    goal_index=per_seed["n_goals"] + offset,
                    goal=[f"at least {least} of {n}{suffix}" for n in per_seed["n_goals"]],
                ).drop(columns=["reached", "n_goals"])
            )
            offset += 1
    needed = merged.assign(value=1 - merged["held"]).groupby(point)["value"].sum()
    every = new_successes.groupby(point)["value"].sum() == needed
    n_goals = outcomes["goal_index"].nunique()
    rows.append(
        every.astype(int).rename("value").reset_index()
        .assign(goal_index=n_goals + offset, goal="every goal not held at start")
    )  # fmt: skip
    offset += 1
    success = _summarise(pd.concat(rows, ignore_index=True), keys, "success_rate", proportion=True)
    reached = tidy[tidy["metric"] == "steps"].dropna(subset=["value"])
    steps = _summarise(reached, keys, "steps", bounds=(0, max_steps))
    pushes = _summarise(tidy[tidy["metric"] == "pushes"], keys, "pushes", bounds=(0, max_steps))
    summary = success.merge(steps, on=keys, how="left").merge(pushes, on=keys, how="left")
    return pd.concat([summary, _end_confusion(tidy, point, offset)], ignore_index=True)


def _end_confusion(tidy, point, offset):
    """The ``end_confusion_rate`` row of :func:`summarise_goals` per sweep point."""
    keys = [*(key for key in point if key not in ("seed", "loop")), "goal_index", "goal"]
    confused = tidy[tidy["metric"] == "end_confused"].groupby(point)["value"].sum()
    past = tidy[tidy["metric"] == "steps_past_60"].groupby(point)["value"].sum()
    rates = (confused / past[past > 0]).dropna().rename("value").reset_index()
    n_goals = tidy.loc[tidy["metric"] == "success", "goal_index"].nunique()
    rates = rates.assign(goal_index=n_goals + offset, goal="end confusion past 60")
    return _summarise(rates, keys, "end_confusion_rate", bounds=(0, 1))


def _summarise(rows, keys, name, proportion=False, bounds=(None, None)):
    summary = group_intervals(rows, keys, proportion=proportion, bounds=bounds)
    summary.columns = [*keys, f"{name}_seeds", name, f"{name}_ci95_low", f"{name}_ci95_high"]
    return summary


def goal_summary(executions):
    """Per goal: reached or not, the steps it took (NaN if not reached), held at start, pushes.

    ``pushes`` counts the goal's steps whether or not it was reached; ``steps_past_60`` the
    steps whose true angle lies past +-:data:`END_CONFUSION_FROM_DEG` and ``end_confused``
    those of them whose filtered read-out points the other end (:func:`is_end_confused`).
    """
    executions = executions.assign(
        past=np.abs(executions["label"]) > END_CONFUSION_FROM_DEG,
        confused=is_end_confused(executions["label"], executions["embedded_label"]),
    )
    executions["confused"] &= executions["past"]
    groups = executions.groupby(["goal_index", "goal"], sort=True)
    last = groups.tail(1)
    counts = groups.agg(
        pushes=("step", "size"), steps_past_60=("past", "sum"), end_confused=("confused", "sum")
    )
    return pd.DataFrame(
        {
            "goal_index": last["goal_index"].to_numpy(),
            "goal": last["goal"].to_numpy(),
            "success": last["reached"].astype(int).to_numpy(),
            "steps": np.where(last["reached"], last["step"], np.nan),
            "held_at_start": last["held_at_start"].astype(int).to_numpy(),
            "pushes": counts["pushes"].to_numpy(),
            "steps_past_60": counts["steps_past_60"].to_numpy(),
            "end_confused": counts["end_confused"].to_numpy(),
        }
    )


def point_settings(point, model, space, chosen=None):
    """TPSR and B-space parameters of a sweep point.

    The config's ``model`` and ``space`` groups, the point's features, rank and seed, the
    tuned values (``chosen``, name -> value; for a validation candidate the point's own tuned
    columns) and, for a ``variant`` of the form ``paper_<name>``, that departure reverted to the
    paper's value (:data:`DECLARATION`). Returns ``(model_params, space_params)``.
    """
    model_params = {
        **model,
        "features": point["features"],
        "rank": point["rank"],
        "random_state": point["seed"],
    }
    groups = DECLARATION.point_parameters(point, {"model": model_params, "space": space}, chosen)
    return groups["model"], groups["space"]


def run_validation(trace, validation, point, model, space):
    """Validation score of one candidate: fit on the training prefix, filter ``validation``.

    Returns the tidy filtering rows (:func:`filtering_rows`) of the candidate; the
    ``selection_metric`` of :data:`DECLARATION` is read from them.
    """
    fitted, embedded = fit_point(trace, point, model, space)
    return filtering_rows(filtering_table(fitted, embedded, validation), point)


def run_plan_validation(
    fitted, trace, make_world, n_worlds, point, model, space, chosen, max_steps, goals=PAPER_GOALS
):
    """Closed-loop score of one plan candidate on validation worlds (the second stage).

    ``point`` holds the sweep point and its plan candidate (its ``plan_tune`` columns),
    ``chosen`` the first stage's values for the point (:func:`read_chosen`), ``fitted`` the
    point's TPSR (rule inhand_fit): the candidate populates its B-space, then
    :data:`PLAN_POLICY` drives ``goals`` (default: the paper's, §V-C) in
    ``make_world(i)`` for ``i < n_worlds``, from the world's ``marker_angle_deg()``. Returns
    tidy rows per world: ``new_goal_success_rate``, the share of the goals not held when
    commanded that were reached (NaN if every goal held), and ``pushes``.
    """
    embedded = populate_point(fitted, trace, point, model, space, {**chosen, **_plan(point)})
    rows = []
    for index in range(n_worlds):
        world = make_world(index)
        run = execute_goals(
            fitted, embedded, world, goals, max_steps, None, world.marker_angle_deg(),
            closed_loop_policy(PLAN_POLICY, fitted, embedded),
        )  # fmt: skip
        summary = goal_summary(run)
        needed = 1 - summary["held_at_start"]
        rate = (summary["success"] * needed).sum() / needed.sum() if needed.any() else np.nan
        rows.append((index, DECLARATION.plan_metric.name, rate))
        rows.append((index, "pushes", summary["pushes"].sum()))
    table = pd.DataFrame(rows, columns=["world", "metric", "value"])
    return _with_point(table, {**point, **chosen})


def _plan(point):
    return {t.name: point[t.name] for t in DECLARATION.plan_tunables if t.name in point}


def plan_selection(score_tables, tuned):
    """The second stage's choice: the best mean ``plan_metric`` per ``DECLARATION.plan_keys``.

    ``score_tables`` are the tidy rows of every candidate (:func:`run_plan_validation`), in
    candidate order; the mean pools the seeds and worlds, skipping worlds whose goals all held.
    Ties go to the first candidate. Returns :func:`psrcore.selection.select`'s table (empty,
    with its columns, when nothing is tuned).
    """
    keys, metric = list(DECLARATION.plan_keys), DECLARATION.plan_metric
    if not score_tables:
        return pd.DataFrame(columns=[*keys, *tuned, "metric", "score", "chosen"])
    scores = pd.concat(score_tables, ignore_index=True)
    rows = scores[scores["metric"] == metric.name]
    means = rows.groupby([*keys, *tuned], sort=False)["value"].mean().reset_index()
    means = means.assign(metric=metric.name)
    return select(means, keys, tuned, metric.name, metric.lower_is_better)


def read_point_chosen(selection, plan_selection, point, tune, plan_tune, closed_loop=True):
    """Both stages' values for a test ``point``: the CSVs of rules select and inhand_plan_select.

    A point without closed loops (``closed_loop`` False; ``plan_selection`` unread, may be
    None) has no plan choice: its B-space
    takes each plan setting's first candidate, as the filtering stage's does (its read-out,
    the nearest embedded state, does not depend on them).
    """
    chosen = read_chosen(selection, DECLARATION, point, tune)
    if not closed_loop:
        return {**chosen, **{name: values[0] for name, values in plan_tune.items()}}
    return {**chosen, **read_chosen(plan_selection, DECLARATION, point, plan_tune, "plan_tune")}


def point_metric_names(closed_loop=True):
    """The run-index metrics of :data:`DECLARATION` a test point has: without the closed
    loop's (``goals.csv``) at a training size that runs none."""
    return [m.name for m in DECLARATION.metrics if closed_loop or m.table != GOALS_TABLE]


def run_point(fitted, trace, tests, make_world, point, model, space, chosen, max_steps,
              policies, progress=None, n_loops=1):  # fmt: skip
    """One test sweep point (§V-B filtering, §V-C closed loop): its ``fitted`` TPSR (rule
    inhand_fit) and the B-space the chosen values populate.

    The closed loop runs ``n_loops`` times per policy of ``policies`` (:data:`POLICIES`),
    loop ``j`` of every policy in a new world from ``make_world(j)`` (the same seed, so
    the same initial angle: the policies are paired per loop). Returns a dict of tidy tables
    (``filtering``, ``filtering_steps``, ``goals``, ``executions``, the last two with
    ``policy`` and ``loop`` columns, and no rows without ``policies``) and the populated
    ``space``. The tables carry the tuned
    values used (after the point's variant) as columns.
    """
    model_params, space_params = point_settings(point, model, space, chosen)
    shown = [t.name for t in DECLARATION.tunables]
    shown += [t.name for t in DECLARATION.plan_tunables if t.name in chosen]
    used = {name: paper_or(model_params.get(name, space_params.get(name))) for name in shown}
    labelled = {**point, **used}
    embedded = populate_point(fitted, trace, point, model, space, chosen)
    steps = filtering_table(fitted, embedded, tests)
    goals, executions, seed = [], [], int(point.get("seed", 0))
    for loop, name in itertools.product(range(n_loops), policies):
        world = make_world(loop)
        policy = closed_loop_policy(name, fitted, embedded, world, (seed, loop))
        run = execute_goals(
            fitted, embedded, world, PAPER_GOALS, max_steps, progress,
            world.marker_angle_deg(), policy,
        )  # fmt: skip
        goals.append(goal_rows(goal_summary(run), {**labelled, "policy": name, "loop": loop}))
        executions.append(prepend_columns(run, {"policy": name, "loop": loop}))
    if not goals:  # a training size without closed loops: the tables' columns, no rows
        run = pd.DataFrame(columns=EXECUTION_COLUMNS)
        goals.append(goal_rows(goal_summary(run), {**labelled, "policy": None, "loop": None}))
        executions.append(prepend_columns(run, {"policy": None, "loop": None}))
    return {
        "filtering": filtering_rows(steps, labelled),
        "filtering_steps": steps,
        "goals": pd.concat(goals, ignore_index=True),
        "executions": pd.concat(executions, ignore_index=True),
        "space": embedded,
    }


def shown_features(features):
    """The features of single-model figures (Figs. 4, 5): string, the paper's, where swept."""
    features = list(features)
    return "string" if "string" in features else features[0]


def feature_vectors(trace, fitted, n_windows, seed):
    """Indicative feature vectors of the training windows (Fig. 2(c)), per feature kind.

    ``fitted`` maps each feature kind to its TPSR (rule inhand_fit, the figure point of data
    seed ``seed``); returns kind -> (n_windows, n_centers + 1), the features of the first
    ``n_windows`` windows of the pool ``trace`` in that seed's order.
    """
    vectors = {}
    for kind, model in fitted.items():
        train = point_training(trace, {"seed": seed, "n_windows": n_windows}, model.window)
        vectors[kind] = model.window_features(train)[0]
        _LOG.info("%s: %d windows x %d features", kind, *vectors[kind].shape)
    return vectors


# The workflow's view of config ``inhand`` (workflow/rules/inhand.smk): its checks, its sweep
# and the values its rules derive from it.
DATA_SPLITS = ("train", "validation", "test")  # the splits with data files (rule inhand_simulate)
SWEEP_AXES = {"features": "features", "rank": "ranks", "n_windows": "n_windows", "seed": "seeds"}
CLOSED_LOOP_SEED_OFFSET = 10000  # closed-loop worlds start this far past their split's seed


def splits(section):
    """``{split: (first world seed, count)}`` of config ``inhand``: the data files of train
    (chunks), validation and test (sequences), then the closed loops' worlds. Loop ``j`` of
    data seed ``s`` runs in world ``test_seed + 10000 + s * test_loops + j`` (§V-C), validation
    world ``i`` in ``validation_seed + 10000 + i`` (rule inhand_plan_validate)."""
    data = section["data"]
    loops = data.get("test_loops", 1)
    return {
        "train": (data["seed"], data["train_chunks"]),
        "validation": (data["validation_seed"], data["validation_sequences"]),
        "test": (data["test_seed"], data["test_sequences"]),
        "closed loop": (data["test_seed"] + CLOSED_LOOP_SEED_OFFSET,
                        (max(section["seeds"]) + 1) * loops),
        "validation closed loop": (data["validation_seed"] + CLOSED_LOOP_SEED_OFFSET,
                                   data["validation_loops"]),
    }  # fmt: skip


def split_data(section):
    """``{split: data files}`` of :data:`DATA_SPLITS` (rule inhand_simulate's outputs)."""
    counts = splits(section)
    return {split: split_files(EXPERIMENT, split, counts[split][1]) for split in DATA_SPLITS}


def data_seed(section, split, index):
    """The world seed of data file ``index`` of ``split``: the split's first seed + index."""
    return splits(section)[split][0] + int(index)


def loop_world_seed(section, seed):
    """The world seed of data seed ``seed``'s first closed loop (its loop ``j``: + j)."""
    return splits(section)["closed loop"][0] + int(seed) * section["data"].get("test_loops", 1)


def closed_loop_windows(section):
    """The training sizes whose points run closed loops (config ``inhand.closed_loop_windows``,
    default all): plan validation and the test loops, as paper 000 §V-C runs them on its
    1312-window model; the other sizes only filter."""
    return section.get("closed_loop_windows", section["n_windows"])


def is_closed_loop(section, n_windows):
    """Whether the points of training size ``n_windows`` run closed loops."""
    return int(n_windows) in closed_loop_windows(section)


def point_policies(section, variant, n_windows):
    """The closed-loop policies of the test point of ``variant`` and ``n_windows``
    (:func:`variant_policies` of config ``inhand.policies``)."""
    return variant_policies(variant, section["policies"], is_closed_loop(section, n_windows))


def point_metrics(section):
    """``row -> metric names`` of the run index (:func:`point_metric_names`) for a row of the
    test points: without the closed loop's at a size that runs none."""
    return lambda row: point_metric_names(is_closed_loop(section, row["n_windows"]))


def filtering_space(section):
    """The B-space parameters of the filtering stage (rule inhand_validate): config
    ``inhand.space`` and each plan setting's first candidate, since the read-out, the nearest
    embedded state (§V-B), does not depend on them."""
    first = {name: values[0] for name, values in section.get("plan_tune", {}).items()}
    return {**section["space"], **first}


def train_steps(section):
    """The pushes of the training pool every seed draws from: ``train_chunks`` x
    ``episodes_per_chunk`` x ``actions_per_episode`` of config ``inhand.data``."""
    data = section["data"]
    return data["train_chunks"] * data["episodes_per_chunk"] * data["actions_per_episode"]


def check_config(config):
    """The cross-key checks of config ``inhand`` (the schema checks each key alone).

    Raises ValueError naming the key: the declaration's tuning and paper-rule keys, every plan
    setting given or tuned, disjoint non-empty splits, training sizes within the windows the
    chunks hold (Alg. 1), the figure point and the closed-loop sizes within the sweep. The
    world overrides are checked by their dataclass in the workflow (``check_world`` of
    common.smk).
    """
    section = config[EXPERIMENT]
    data, model = section["data"], section["model"]
    DECLARATION.check_config(section)
    for policy in section.get("policies", []):
        require_member("inhand.policies", policy, "the policies", list(POLICIES))
    plan_tune = section.get("plan_tune", {})
    for tunable in DECLARATION.plan_tunables:
        if tunable.name not in section["space"] and tunable.name not in plan_tune:
            raise ValueError(
                f"config key inhand.space.{tunable.name} is missing: give it "
                f"({tunable.allowed}) or its candidates in inhand.plan_tune.{tunable.name}"
            )
    check_splits(EXPERIMENT, splits(section))
    windows = (
        data["train_chunks"] * data["episodes_per_chunk"]
        * windows_per_episode(data["actions_per_episode"], model["window"])
    )  # fmt: skip
    for n_windows in section["n_windows"]:
        if not model["n_centers"] <= n_windows <= windows:
            raise ValueError(
                f"config key inhand.n_windows={n_windows} must be in [inhand.model.n_centers="
                f"{model['n_centers']}, {windows}] (the windows that "
                "inhand.data.train_chunks x episodes_per_chunk x actions_per_episode give)"
            )
    figures = section["figures"]
    for key, plural in (("rank", "ranks"), ("n_windows", "n_windows"), ("seed", "seeds")):
        require_member(f"inhand.figures.{key}", figures[key], f"inhand.{plural}", section[plural])
    closed_loop = closed_loop_windows(section)
    for n_windows in closed_loop:
        require_member("inhand.closed_loop_windows", n_windows, "inhand.n_windows",
                       section["n_windows"])  # fmt: skip
    require_member("inhand.figures.n_windows", figures["n_windows"],
                   "inhand.closed_loop_windows", closed_loop)  # fmt: skip


def sweep(config):
    """The points of config ``inhand``, checked first (:func:`check_config`).

    Returns a :class:`~psrcore.experiments.sweeps.Sweep`: ``test``, every feature kind x rank
    x training size x seed x variant, but a variant of a planning-only rule only at the sizes
    that run closed loops (:func:`variant_runs`); ``validation``, those points (without the
    variant) x each candidate of ``tune``; ``named``: ``plan``, the points at the closed-loop
    sizes x each candidate of ``plan_tune`` (the second stage); ``closed_loop``, the test points
    at those sizes (their goals are tabulated); ``figure``, the selected test point of config
    ``inhand.figures``, one per feature kind (Figs. 2(c)-5).
    """
    check_config(config)
    section = config[EXPERIMENT]
    grid = product_points(section, SWEEP_AXES)
    variants = with_variants(DECLARATION, grid, section)
    closed_loop = closed_loop_windows(section)
    at_closed_loop = variants["n_windows"].isin(closed_loop)
    runs = [variant_runs(variant, closed) for variant, closed
            in zip(variants["variant"], at_closed_loop, strict=True)]  # fmt: skip
    test = variants[runs]
    figures = {key: section["figures"][key] for key in ("rank", "n_windows", "seed")}
    return Sweep(
        test,
        with_candidates(DECLARATION, grid, section),
        named={
            "plan": with_candidates(
                DECLARATION, grid[grid["n_windows"].isin(closed_loop)], section, "plan_tune"
            ),
            "closed_loop": test[test["n_windows"].isin(closed_loop)],
            "figure": select_points(test, **figures, variant=SELECTED_VARIANT),
        },
    )

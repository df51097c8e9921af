"""The ARcube recognition experiment of paper 003: sweep points, tables and figures.

Workflow scripts call these functions; they hold no file or Snakemake logic.
The tables follow ``ARCHITECTURE.md``: tidy per-trial rows
(``experiment, method, n_objects, seed, trial, metric, value``) and a summary
with confidence intervals, which the paper (one run of 20 trials per size, no
intervals) does not give.
"""

import logging

import numpy as np
import pandas as pd

from psrcore.domains.arcube import ARCubeWorld
from psrcore.experiments.declaration import Experiment, Metric
from psrcore.experiments.sweeps import Sweep, product_points, require_member, select_points
from psrcore.planning.belief import MIPlanner, run_trials
from psrcore.utils.plotting import pyplot
from psrcore.utils.random import make_rng
from psrcore.utils.stats import mean_interval, wilson_interval
from psrcore.utils.tables import prepend_columns

EXPERIMENT = "arcube"
_LOG = logging.getLogger(__name__)
DECLARATION = Experiment(
    name=EXPERIMENT,
    category="ARcube (paper 003)",
    method_axis="planner",
    methods=("greedy_mi", "lookahead_mi", "random"),
    methods_key="planners",
    point_rule="arcube_trials",
    metrics=(
        Metric("recognition_rate", "trials.csv", lower_is_better=False, metric="recognised"),
        Metric("mean_actions", "trials.csv", metric="n_actions"),
        Metric("mean_final_entropy_bits", "trials.csv", metric="final_entropy_bits"),
        Metric("planning_time_per_trial_s", "trials.csv", metric="planning_time_s"),
    ),
    targets=(
        "results/tables/arcube_summary.csv",
        "results/tables/arcube_fig5_posterior.csv",
        "results/tables/arcube_fig8.csv",
        "results/figures/arcube_fig7_entropy.png",
        "results/figures/arcube_fig8_scaling.png",
    ),
)
# the settings of every planner (config arcube.<key>)
PLANNER_KEYS = ("detection_noise", "entropy_threshold", "max_actions", "lookahead_depth")
TRIAL_METRICS = (
    "true_object",
    "recognised_object",
    "recognised",
    "n_actions",
    "planning_time_s",
    "final_entropy_bits",
)
# Paper 003, Fig. 8: greedy planner, 20 trials per size.
PAPER_FIG8 = pd.DataFrame(
    {
        "n_objects": [10, 100, 1000],
        "paper_mean_actions": [3.8, 4.2, 5.8],
        "paper_planning_time_s": [0.26, 0.43, 2.29],
    }
)


def check_config(config):
    """The cross-key checks of config ``arcube`` (the schema checks each key alone)."""
    section = config["arcube"]
    DECLARATION.check_config(section)
    fig5 = section["fig5"]["planner"]
    require_member("arcube.fig5.planner", fig5, "the planners", list(DECLARATION.methods))
    require_member(
        "arcube.fig7.n_objects", section["fig7"]["n_objects"], "arcube.n_objects",
        section["n_objects"],
    )  # fmt: skip


def sweep(config):
    """Test points: every size x planner x seed; ``fig7``: Fig. 7's size at the first seed."""
    check_config(config)
    section = config["arcube"]
    test = product_points(section, {"n_objects": "n_objects", "planner": "planners",
                                    "seed": "seeds"})  # fmt: skip
    fig7 = select_points(test, n_objects=section["fig7"]["n_objects"], seed=section["seeds"][0])
    return Sweep(test, named={"fig7": fig7})


def planner_params(section):
    """The planner settings of config ``arcube`` (:func:`make_planner`'s keywords)."""
    return {key: section[key] for key in PLANNER_KEYS}


def make_planner(
    n_objects, planner, seed, detection_noise, entropy_threshold, max_actions, lookahead_depth
):
    """World (cubes drawn from ``seed``) and planner for one sweep point."""
    world = ARCubeWorld(n_objects, detection_noise=detection_noise, random_state=seed)
    return world, MIPlanner(
        world,
        policy=planner,
        entropy_threshold=entropy_threshold,
        max_actions=max_actions,
        lookahead_depth=lookahead_depth,
    )


def sweep_point_tables(n_objects, planner, seed, trials, progress=None, **planner_params):
    """Run ``trials`` recognition episodes; return ``(trial_table, step_table)``.

    ``trial_table`` is tidy (one row per trial x metric); ``step_table`` has one
    row per trial x step (step 0 = before any action) with the action, the
    status and the object entropy in bits. ``progress``, if given, is called as
    ``progress(trial, trials)`` after each trial.
    """
    world, mi_planner = make_planner(n_objects, planner, seed, **planner_params)
    trial_rows, step_rows = [], []
    for trial, (true_object, run) in enumerate(
        run_trials(world, mi_planner, trials, seed, progress=progress)
    ):
        values = {
            "true_object": true_object,
            "recognised_object": run.recognised_object,
            "recognised": int(run.recognised_object == true_object),
            "n_actions": run.n_actions,
            "planning_time_s": float(np.sum(run.planning_times)),
            "final_entropy_bits": run.entropies[-1],
        }
        trial_rows += [(trial, metric, values[metric]) for metric in TRIAL_METRICS]
        _LOG.info(
            "trial %d/%d: %d actions, recognised=%d, %.4f s planning",
            trial + 1,
            trials,
            run.n_actions,
            values["recognised"],
            values["planning_time_s"],
        )
        actions = ["", *(world.actions[a] for a in run.actions)]
        outcomes = [
            "",
            *(world.outcome_label(a, z) for a, z in zip(run.actions, run.outcomes, strict=True)),
        ]
        times = [np.nan, *run.planning_times]
        for step, entropy_bits in enumerate(run.entropies):
            step_rows.append(
                (trial, step, actions[step], outcomes[step], entropy_bits, times[step])
            )
    point = {"experiment": EXPERIMENT, "method": planner, "n_objects": n_objects, "seed": seed}
    trial_table = pd.DataFrame(trial_rows, columns=["trial", "metric", "value"])
    step_table = pd.DataFrame(
        step_rows,
        columns=["trial", "step", "action", "status", "entropy_bits", "planning_time_s"],
    )
    return prepend_columns(trial_table, point), prepend_columns(step_table, point)


def summarise(trial_table):
    """Summary per (n_objects, planner) over all seeds and trials.

    Columns: ``n_objects, planner, trials, recognition_rate, mean_actions,
    mean_planning_time_s`` (seconds per action selection, i.e. total planning
    time over total actions), plus 95% intervals: Wilson for the recognition
    rate, Student t for the mean number of actions (never below 0; NaN for one
    trial).
    """
    wide = trial_table.pivot_table(
        index=["n_objects", "method", "seed", "trial"], columns="metric", values="value"
    ).reset_index()
    rows = []
    for (n_objects, planner), group in wide.groupby(["n_objects", "method"], sort=True):
        n = len(group)
        low, high = wilson_interval(group["recognised"].sum(), n)
        actions_low, actions_high = mean_interval(group["n_actions"], bounds=(0, None))
        total_actions = group["n_actions"].sum()
        rows.append(
            {
                "n_objects": int(n_objects),
                "planner": planner,
                "trials": n,
                "recognition_rate": group["recognised"].mean(),
                "mean_actions": group["n_actions"].mean(),
                "mean_planning_time_s": group["planning_time_s"].sum() / max(total_actions, 1),
                "recognition_rate_ci95_low": low,
                "recognition_rate_ci95_high": high,
                "mean_actions_ci95_low": actions_low,
                "mean_actions_ci95_high": actions_high,
            }
        )
    return pd.DataFrame(rows)


def fig8_table(summary):
    """Paper Fig. 8 rebuilt: objects vs average actions and planning time, with the paper's."""
    columns = ["n_objects", "planner", "trials", "mean_actions", "mean_planning_time_s"]
    return summary[columns].merge(PAPER_FIG8, on="n_objects", how="left")


def fig5_table(n_objects, planner, seed, trial, **planner_params):
    """Paper Fig. 5 rebuilt: the object posterior and entropy after each action of one run.

    Entropy is given in bits and, as printed in the paper, in log10 units.
    """
    world, mi_planner = make_planner(n_objects, planner, seed, **planner_params)
    rng = make_rng(seed, trial)
    true_object = int(rng.integers(world.n_objects))
    run = mi_planner.run(true_object, int(rng.integers(world.n_aspects)), rng)
    posterior = pd.DataFrame(
        np.array(run.object_posteriors),
        columns=[f"obj_{k + 1}" for k in range(world.n_objects)],
    )
    table = pd.DataFrame(
        {
            "step": np.arange(len(run.entropies)),
            "action": ["(start)", *(world.actions[a] for a in run.actions)],
            "status": [
                "",
                *(
                    world.outcome_label(a, z)
                    for a, z in zip(run.actions, run.outcomes, strict=True)
                ),
            ],
        }
    )
    table = pd.concat([table, posterior], axis=1)
    table["entropy_bits"] = run.entropies
    table["entropy_log10"] = np.array(run.entropies) / np.log2(10.0)
    table["true_object"] = f"obj_{true_object + 1}"
    return table


def plot_entropy_traces(step_table, n_trials, path):
    """Paper Fig. 7: object entropy against actions executed, a line per trial."""
    plt = pyplot()
    planners = sorted(step_table["method"].unique())
    fig, axes = plt.subplots(1, len(planners), figsize=(4.2 * len(planners), 3.4), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, planner in zip(axes, planners, strict=True):
        rows = step_table[step_table["method"] == planner]
        for trial in sorted(rows["trial"].unique())[:n_trials]:
            trace = rows[rows["trial"] == trial]
            ax.plot(trace["step"], trace["entropy_bits"], marker="o", label=f"trial {trial}")
        ax.set_title(f"{planner}, {rows['n_objects'].iloc[0]} objects")
        ax.set_xlabel("actions executed")
        ax.xaxis.get_major_locator().set_params(integer=True)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("object entropy (bits)")
    axes[-1].legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_scaling(summary, path):
    """Paper Fig. 8 as a figure: mean actions and planning time against n_objects."""
    plt = pyplot()
    fig, (ax_actions, ax_time) = plt.subplots(1, 2, figsize=(9, 3.6))
    for planner, rows in summary.groupby("planner"):
        errors = [
            rows["mean_actions"] - rows["mean_actions_ci95_low"],
            rows["mean_actions_ci95_high"] - rows["mean_actions"],
        ]
        ax_actions.errorbar(
            rows["n_objects"],
            rows["mean_actions"],
            yerr=errors,
            marker="o",
            capsize=3,
            label=planner,
        )
        ax_time.plot(rows["n_objects"], rows["mean_planning_time_s"], marker="o", label=planner)
    for ax, column in ((ax_actions, "paper_mean_actions"), (ax_time, "paper_planning_time_s")):
        ax.plot(
            PAPER_FIG8["n_objects"], PAPER_FIG8[column], "k--", marker="x", label="paper (greedy)"
        )
    for ax in (ax_actions, ax_time):
        ax.set_xscale("log")
        ax.set_xlabel("number of objects")
        ax.grid(alpha=0.3)
    ax_actions.set_ylabel("actions to recognise (mean, 95% CI)")
    ax_time.set_ylabel("planning time per action (s)")
    ax_time.set_yscale("log")
    ax_actions.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)

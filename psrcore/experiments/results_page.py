"""The measured results as one markdown page (rule results_page): every number from a table.

The page (``results/results.md``; ``docs/results.md`` is the paper run's copy) gathers what
a run measured, each section from the tidy table that holds it: the claims with their
verdicts (``claims.csv``), the comparison matrix at each world's largest training size
(``compare_summary.csv``), the in-hand filtering errors and closed-loop success per policy
(``inhand_filtering_summary.csv``, ``inhand_goals_summary.csv``), and the arcube, arm and
srl summaries (their ``.md`` tables). A section whose experiment did not run is left out.
Nothing here computes a statistic: the intervals are the tables' own.
"""

import pandas as pd

__all__ = ["compare_matrix", "goal_matrix", "interval_text", "results_page"]

# the comparison's headline metric: one-step error over the memoryless predictor's
COMPARE_METRIC = "normalised_error"


def interval_text(mean, low, high, digits=3):
    """``"mean [low, high]"``, or the mean alone where the table has no interval (one seed)."""
    if pd.isna(mean):
        return ""
    text = f"{mean:.{digits}g}"
    if pd.isna(low) or pd.isna(high):
        return text
    return f"{text} [{low:.{digits}g}, {high:.{digits}g}]"


def compare_matrix(summary, metric=COMPARE_METRIC):
    """Worlds x models of ``metric`` (mean [95% interval] over seeds) at each world's largest
    training size, from ``compare_summary.csv``; a cell the model cannot fill is empty."""
    rows = summary[summary["metric"] == metric]
    largest = rows.groupby("world")["train_size"].transform("max")
    rows = rows[rows["train_size"] == largest]
    cells = rows.assign(
        cell=[interval_text(*v) for v in rows[["mean", "ci95_low", "ci95_high"]].to_numpy()]
    )
    table = cells.pivot(index=["world", "train_size"], columns="model", values="cell")
    models = list(dict.fromkeys(rows["model"]))
    return table.reindex(columns=models).reset_index().fillna("")


def goal_matrix(goals_summary):
    """(features, variant, policy) x goals: share of seeds x loops reaching each goal, with
    its Wilson interval, at the training sizes that ran closed loops."""
    cells = goals_summary.assign(
        cell=[
            interval_text(*v, digits=2)
            for v in goals_summary[
                ["success_rate", "success_rate_ci95_low", "success_rate_ci95_high"]
            ].to_numpy()
        ]
    )
    keys = ["method", "variant", "policy", "rank", "n_windows"]
    table = cells.pivot(index=keys, columns="goal", values="cell")
    goals = list(dict.fromkeys(goals_summary.sort_values("goal_index")["goal"]))
    return table.reindex(columns=goals).reset_index()


def filtering_table(filtering_summary):
    """In-hand filtering error per point but the seed: mean absolute and axis error (deg)."""
    columns = {}
    for metric in ("mean_abs_error_deg", "mean_axis_error_deg"):
        values = filtering_summary[[metric, f"{metric}_ci95_low", f"{metric}_ci95_high"]]
        columns[metric] = [interval_text(*v) for v in values.to_numpy()]
    keys = filtering_summary[["method", "variant", "rank", "n_windows"]].reset_index(drop=True)
    return pd.concat([keys, pd.DataFrame(columns)], axis=1)


def _markdown(table):
    return table.to_markdown(index=False) if len(table) else "(no rows)"


def results_page(build, tables, markdown):
    """The page's text.

    ``build`` is ``tables/build.json`` (the commit and versions), ``tables`` maps
    ``compare_summary``, ``inhand_filtering_summary`` and ``inhand_goals_summary`` to their
    frames, ``markdown`` maps ``claims``, ``arcube_summary``, ``wam_summary`` and
    ``srl_table`` to their ``.md`` text; any of them may be missing.
    """
    commit = build.get("git_commit", "unknown")
    dirty = " (uncommitted changes)" if build.get("git_dirty") is True else ""
    parts = [
        "# Measured results",
        "",
        f"Written by rule `results_page` from the run's tables at commit `{commit}`{dirty}; "
        "every number below is a table's. Intervals are 95% over seeds (Wilson for shares).",
    ]
    built = {
        name: _markdown(make(tables[name]))
        for name, make in (
            ("compare_summary", compare_matrix),
            ("inhand_filtering_summary", filtering_table),
            ("inhand_goals_summary", goal_matrix),
        )
        if name in tables
    }
    sections = [
        ("Claims", markdown.get("claims")),
        (f"Comparison: {COMPARE_METRIC} (of the memoryless predictor's) at the largest size",
         built.get("compare_summary")),
        ("In-hand filtering (deg)", built.get("inhand_filtering_summary")),
        ("In-hand closed loop: goals reached", built.get("inhand_goals_summary")),
        ("Arm (mm^2)", markdown.get("wam_summary")),
        ("State representations", markdown.get("srl_table")),
        ("ARcube recognition", markdown.get("arcube_summary")),
    ]  # fmt: skip
    for title, text in sections:
        if text is not None:
            parts += ["", f"## {title}", "", text.strip()]
    return "\n".join(parts) + "\n"


def published_page(page, configfiles):
    """``page`` (the run's ``results/results.md``) as ``docs/results.md``: the same text under
    a line naming the command that wrote it, so a reader can rebuild every number."""
    command = " ".join(["snakemake --cores 2", *(f"--configfile {f}" for f in configfiles),
                        "publish_results"])  # fmt: skip
    title, _, rest = page.partition("\n")
    return f"{title}\n\nPublished by `{command}`.\n{rest}"

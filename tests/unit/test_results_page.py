"""The results page: every number is a table's, laid out by hand-checked rules."""

import numpy as np
import pandas as pd

from psrcore.experiments.results_page import (
    compare_matrix,
    goal_matrix,
    interval_text,
    published_page,
    results_page,
)


def test_interval_text_shows_the_tables_interval_or_the_mean_alone():
    assert interval_text(0.12345, 0.1, 0.15) == "0.123 [0.1, 0.15]"
    assert interval_text(0.5, np.nan, np.nan) == "0.5"
    assert interval_text(np.nan, 0.0, 1.0) == ""


def test_compare_matrix_takes_each_worlds_largest_size():
    summary = pd.DataFrame(
        {
            "world": ["tiger"] * 3 + ["wam"],
            "model": ["tpsr", "tpsr", "nn", "nn"],
            "train_size": [10, 100, 100, 7],
            "metric": "normalised_error",
            "mean": [0.9, 0.5, 0.7, 0.8],
            "ci95_low": [0.8, 0.4, np.nan, 0.7],
            "ci95_high": [1.0, 0.6, np.nan, 0.9],
        }
    )
    table = compare_matrix(pd.concat([summary, summary.assign(metric="fit_seconds")]))
    assert table.to_dict("records") == [
        {"world": "tiger", "train_size": 100, "tpsr": "0.5 [0.4, 0.6]", "nn": "0.7"},
        {"world": "wam", "train_size": 7, "tpsr": "", "nn": "0.8 [0.7, 0.9]"},
    ]


def test_goal_matrix_has_one_row_per_policy_and_a_column_per_goal_in_order():
    rows = pd.DataFrame(
        {
            "method": "string",
            "variant": "selected",
            "policy": ["random", "random", "oracle", "oracle"],
            "rank": 5,
            "n_windows": 1312,
            "goal_index": [1, 0, 1, 0],
            "goal": ["over +60", "below -45"] * 2,
            "success_rate": [0.25, 0.5, 1.0, 0.95],
            "success_rate_ci95_low": [0.1, 0.3, 0.84, 0.76],
            "success_rate_ci95_high": [0.47, 0.7, 1.0, 0.99],
        }
    )
    table = goal_matrix(rows)
    assert list(table.columns[-2:]) == ["below -45", "over +60"]
    oracle = table[table["policy"] == "oracle"].iloc[0]
    assert oracle["over +60"] == "1 [0.84, 1]" and oracle["below -45"] == "0.95 [0.76, 0.99]"


def test_a_section_whose_experiment_did_not_run_is_left_out():
    page = results_page({"git_commit": "abc"}, {}, {"claims": "| claim |\n| x |"})
    assert "`abc`" in page and "## Claims" in page and "| x |" in page
    assert "## Comparison" not in page and "## Arm" not in page


def test_the_published_page_names_the_command_that_rebuilds_it():
    page = results_page({"git_commit": "abc"}, {}, {"claims": "| claim |\n| x |"})
    published = published_page(page, ["config/paper.yaml"])
    command = "snakemake --cores 2 --configfile config/paper.yaml publish_results"
    assert published.startswith(f"# Measured results\n\nPublished by `{command}`.\n")
    assert published.endswith(page.partition("\n")[2])

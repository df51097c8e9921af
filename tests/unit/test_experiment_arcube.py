"""Tables of the ARcube experiment against hand-computed summaries."""

import numpy as np
import pandas as pd
import pytest

from psrcore.experiments.arcube import fig5_table, fig8_table, summarise, sweep, sweep_point_tables

PARAMS = {
    "detection_noise": 0.05,
    "entropy_threshold": 0.05,
    "max_actions": 30,
    "lookahead_depth": 2,
}


def _tidy(rows):
    records = []
    for seed, trial, recognised, n_actions, seconds in rows:
        for metric, value in (
            ("recognised", recognised),
            ("n_actions", n_actions),
            ("planning_time_s", seconds),
        ):
            records.append(("arcube", "greedy_mi", 10, seed, trial, metric, value))
    columns = ["experiment", "method", "n_objects", "seed", "trial", "metric", "value"]
    return pd.DataFrame(records, columns=columns)


def test_summary_hand_computed():
    table = _tidy([(0, 0, 1, 2, 0.2), (0, 1, 1, 4, 0.2), (1, 0, 0, 3, 0.2), (1, 1, 1, 3, 0.4)])
    [row] = summarise(table).to_dict("records")
    assert row["trials"] == 4
    assert row["recognition_rate"] == pytest.approx(0.75)
    assert row["mean_actions"] == pytest.approx(3.0)
    assert row["mean_planning_time_s"] == pytest.approx(1.0 / 12.0)  # 1.0 s over 12 actions
    # t interval: sd = sqrt(2/3), sem = sd / 2, t_{0.975, 3} = 3.182446
    half = 3.182446305284263 * np.sqrt(2 / 3) / 2
    assert row["mean_actions_ci95_low"] == pytest.approx(3.0 - half)
    assert row["mean_actions_ci95_high"] == pytest.approx(3.0 + half)
    # Wilson interval for 3/4 at 95%
    assert row["recognition_rate_ci95_low"] == pytest.approx(0.30064, abs=1e-4)
    assert row["recognition_rate_ci95_high"] == pytest.approx(0.95440, abs=1e-4)


def test_sweep_point_tables_are_tidy_and_deterministic():
    trials, steps = sweep_point_tables(10, "greedy_mi", 3, 4, **PARAMS)
    again, _ = sweep_point_tables(10, "greedy_mi", 3, 4, **PARAMS)
    assert list(trials.columns) == [
        "experiment",
        "method",
        "n_objects",
        "seed",
        "trial",
        "metric",
        "value",
    ]
    keep = trials["metric"] != "planning_time_s"
    pd.testing.assert_frame_equal(trials[keep], again[keep])
    n_actions = trials.query("metric == 'n_actions'")["value"].to_numpy()
    assert (steps.groupby("trial")["step"].max().to_numpy() == n_actions).all()
    np.testing.assert_allclose(steps.query("step == 0")["entropy_bits"], np.log2(10))


def test_fig5_table_rows_are_posteriors():
    table = fig5_table(10, "greedy_mi", 0, 0, **PARAMS)
    posterior = table[[f"obj_{k}" for k in range(1, 11)]].to_numpy()
    np.testing.assert_allclose(posterior.sum(axis=1), 1.0)
    assert table["entropy_log10"].iloc[0] == pytest.approx(1.0)  # the paper's first row
    assert table["action"].iloc[0] == "(start)"
    assert table["entropy_bits"].iloc[-1] < 0.05


def test_fig8_table_carries_paper_numbers():
    summary = summarise(_tidy([(0, 0, 1, 2, 0.2)]))
    table = fig8_table(summary)
    assert table["paper_mean_actions"].tolist() == [3.8]
    assert table["paper_planning_time_s"].tolist() == [0.26]


def test_the_sweep_and_its_checks_come_from_the_module():
    config = {"arcube": {"n_objects": [10, 100], "planners": ["greedy_mi", "random"],
                         "seeds": [3, 4], "fig5": {"planner": "random"},
                         "fig7": {"n_objects": 100}}}  # fmt: skip
    swept = sweep(config)
    assert len(swept.test) == 8 and list(swept.test.columns) == ["n_objects", "planner", "seed"]
    assert swept.named["fig7"][["n_objects", "seed"]].drop_duplicates().values.tolist() == [
        [100, 3]
    ]
    config["arcube"]["fig7"]["n_objects"] = 50
    with pytest.raises(ValueError, match=r"arcube.fig7.n_objects=50 must be one of arcube.n_obj"):
        sweep(config)

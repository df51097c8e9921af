"""Selection on validation scores and the experiment declarations' config checks."""

import numpy as np
import pandas as pd
import pytest

from psrcore.exceptions import SelectionError
from psrcore.experiments import arcube, compare, inhand, srl, wam
from psrcore.experiments.declaration import SELECTED_VARIANT
from psrcore.selection import (
    candidate_grid,
    chosen_values,
    parse_value,
    point_values,
    select,
    selection_table,
)

DECLARATIONS = [
    arcube.DECLARATION,
    compare.DECLARATION,
    inhand.DECLARATION,
    srl.DECLARATION,
    wam.DECLARATION,
]


def _scores(values, width=(1.0, 2.5, "median")):
    """Validation rows of two seeds x the candidates, in candidate order."""
    rows = [
        ("string", seed, w, "mean_abs_error_deg", v)
        for seed, seed_values in enumerate(values)
        for w, v in zip(width, seed_values, strict=True)
    ]
    return pd.DataFrame(rows, columns=["method", "seed", "width", "metric", "value"])


def test_select_picks_the_lowest_score_per_point_by_hand():
    table = select(_scores([[3.0, 1.0, 2.0], [0.5, 4.0, 0.7]]), ["method", "seed"], ["width"],
                   "mean_abs_error_deg")  # fmt: skip
    chosen = table[table["chosen"]]
    assert list(chosen["width"]) == [2.5, 1.0]
    assert list(chosen["score"]) == [1.0, 0.5]
    assert table["chosen"].sum() == 2 and len(table) == 6


def test_select_higher_is_better_ties_and_nan():
    scores = _scores([[np.nan, 2.0, 2.0], [1.0, np.nan, 3.0]])
    table = select(scores, ["method", "seed"], ["width"], "mean_abs_error_deg", False)
    # a tie goes to the first candidate in config order; NaN is never chosen
    assert list(table[table["chosen"]]["width"]) == [2.5, "median"]


def test_select_reads_only_the_rows_of_the_metric_and_the_where_query():
    scores = _scores([[3.0, 1.0, 2.0]])
    scores["step"] = np.nan
    per_step = scores.assign(step=1.0, value=[0.0, 9.0, 9.0])  # better per-step rows: ignored
    other = scores.assign(metric="restarts", value=0.0)
    table = select(pd.concat([scores, per_step, other]), ["method", "seed"], ["width"],
                   "mean_abs_error_deg", where="step.isna()")  # fmt: skip
    assert list(table[table["chosen"]]["width"]) == [2.5]
    with pytest.raises(SelectionError, match="several mean_abs_error_deg rows per candidate"):
        select(pd.concat([scores, per_step]), ["method", "seed"], ["width"], "mean_abs_error_deg")


@pytest.mark.parametrize(
    ("scores", "match"),
    [
        (_scores([[np.nan, np.nan, np.nan]]), "no finite validation"),
        (_scores([[1.0, 2.0, 3.0]]).assign(metric="other"), "no validation rows of metric"),
        (_scores([[1.0, 2.0, 3.0]]).drop(columns="width"), r"lack the columns \['width'\]"),
    ],
)
def test_select_fails_with_a_typed_error(scores, match):
    with pytest.raises(SelectionError, match=match):
        select(scores, ["method", "seed"], ["width"], "mean_abs_error_deg")
    assert issubclass(SelectionError, ValueError)


def test_a_point_no_candidate_could_fit_chooses_nothing_when_allowed():
    scores = _scores([[np.nan, np.nan, np.nan], [3.0, 1.0, np.nan]])
    table = select(scores, ["method", "seed"], ["width"], "mean_abs_error_deg",
                   allow_unscored=True)  # fmt: skip
    assert list(table.groupby("seed")["chosen"].sum()) == [0, 1]
    with pytest.raises(SelectionError, match="0 chosen candidates"):
        chosen_values(table, {"method": "string", "seed": 0}, ["width"])
    assert chosen_values(table, {"method": "string", "seed": 1}, ["width"]) == {"width": 2.5}


def test_chosen_values_round_trip_through_csv(tmp_path):
    table = select(_scores([[3.0, 1.0, 2.0], [0.5, 4.0, 0.1]]), ["method", "seed"], ["width"],
                   "mean_abs_error_deg")  # fmt: skip
    table.to_csv(tmp_path / "selection.csv", index=False)
    back = pd.read_csv(tmp_path / "selection.csv", dtype={"width": str})
    point = {"method": "string", "seed": 1, "variant": SELECTED_VARIANT}
    assert chosen_values(back, point, ["width"]) == {"width": "median"}
    assert chosen_values(back, {**point, "seed": 0}, ["width"]) == {"width": 2.5}
    assert chosen_values(back, point, []) == {}
    with pytest.raises(SelectionError, match="0 chosen candidates"):
        chosen_values(back, {**point, "seed": 7}, ["width"])


def test_selection_table_without_candidates_is_empty_with_columns():
    table = selection_table([], ["method", "seed"], [], "mean_abs_error_deg")
    assert table.empty and list(table.columns) == ["method", "seed", "metric", "score", "chosen"]


def test_candidate_grid_and_value_parsing():
    assert candidate_grid({}) == [{}]
    assert candidate_grid({"a": [1, 2], "b": ["x"]}) == [{"a": 1, "b": "x"}, {"a": 2, "b": "x"}]
    assert [parse_value(v) for v in ("1e-06", "2.5", "10", "median")] == [1e-6, 2.5, 10, "median"]
    parsed = [parse_value(v) for v in ("True", "False", "true", False, np.True_)]
    assert parsed == [True, False, True, False, True]
    assert all(isinstance(v, bool) for v in parsed)
    assert point_values({"seed": np.int64(3), "w": "1e-06"}) == {"seed": 3, "w": 1e-6}


@pytest.mark.parametrize("declaration", DECLARATIONS, ids=lambda d: d.name)
def test_declarations_name_their_metrics_and_variants(declaration):
    names = declaration.metric_names()
    assert len(names) == len(set(names)) and names
    if declaration.selection_metric is not None:
        assert declaration.selection_metric in names
    for method in declaration.methods:
        assert declaration.variants(method)[0] == SELECTED_VARIANT
    for rule in declaration.paper_rules:
        assert declaration.paper_rule(rule.variant) is rule


def test_inhand_variants_revert_one_departure_each():
    model, space = {"window": 3}, {"policy_neighbors": 10, "transition_label_gap": 20.0}
    point = {"features": "rbf", "rank": 3, "seed": 0, "variant": SELECTED_VARIANT}
    chosen = {"observation_bandwidth": 2.5}
    model_params, space_params = inhand.point_settings(point, model, space, chosen)
    assert model_params["observation_bandwidth"] == 2.5 and space_params == space
    reverted = {**point, "variant": "paper_transition_label_gap"}
    model_params, space_params = inhand.point_settings(reverted, model, space, chosen)
    assert model_params["observation_bandwidth"] == 2.5
    assert space_params == {"policy_neighbors": 10, "transition_label_gap": None}
    reverted = {**point, "variant": "paper_observation_bandwidth"}
    assert inhand.point_settings(reverted, model, space, chosen)[0]["observation_bandwidth"] is None
    # a departure chosen by the closed-loop stage is reverted too: one plan per goal
    learned = {**chosen, "learn_transitions": True}
    reverted = {**point, "variant": "paper_learn_transitions"}
    assert inhand.point_settings(reverted, model, space, learned)[1]["learn_transitions"] is False
    assert inhand.point_settings(point, model, space, learned)[1]["learn_transitions"] is True
    assert wam.DECLARATION.variants("nn") == [SELECTED_VARIANT]
    assert wam.DECLARATION.variants("hsepsr") == [SELECTED_VARIANT, "paper_observation_ridge"]


def test_paper_all_reverts_every_departure_at_once():
    listed = ["observation_bandwidth", "transition_label_gap", "all"]
    assert inhand.DECLARATION.variants("rbf", listed) == [
        SELECTED_VARIANT,
        "paper_observation_bandwidth",
        "paper_transition_label_gap",
        "paper_all",
    ]
    assert wam.DECLARATION.variants("nn", ["observation_ridge", "all"]) == [SELECTED_VARIANT]
    model, space = {"window": 3}, {"policy_neighbors": 10, "transition_label_gap": 20.0}
    point = {"features": "rbf", "rank": 3, "seed": 0, "variant": "paper_all"}
    chosen = {"observation_bandwidth": 2.5, "learn_transitions": True}
    model_params, space_params = inhand.point_settings(point, model, space, chosen)
    assert model_params["observation_bandwidth"] is None  # paper 001's median rule
    assert space_params["transition_label_gap"] is None and not space_params["learn_transitions"]
    assert space_params["policy_neighbors"] == 10  # not a paper rule: §IV-C leaves it open
    assert inhand.variant_policies("paper_all", ["averaged", "random"]) == ["paper"]
    assert inhand.variant_policies("paper_learn_transitions", ["averaged", "random"]) == [
        "averaged"
    ]
    assert inhand.variant_policies(SELECTED_VARIANT, ("averaged", "random")) == [
        "averaged",
        "random",
    ]
    assert inhand.variant_policies(SELECTED_VARIANT, ["averaged"], closed_loop=False) == []
    assert inhand.variant_policies("paper_all", ["averaged"], closed_loop=False) == []
    assert "goal_success_rate" not in inhand.point_metric_names(closed_loop=False)
    assert inhand.point_metric_names() == inhand.DECLARATION.metric_names()
    # without closed loops, the variants of plan-only (B-space) rules would repeat selected's
    assert inhand.variant_runs("paper_learn_transitions", closed_loop=True)
    assert not inhand.variant_runs("paper_learn_transitions", closed_loop=False)
    assert inhand.variant_runs("paper_observation_bandwidth", closed_loop=False)
    assert inhand.variant_runs(SELECTED_VARIANT, closed_loop=False)
    assert inhand.variant_runs("paper_all", closed_loop=False)
    rule = inhand.DECLARATION.paper_rule("paper_observation_bandwidth")
    assert rule.source == "paper 001's median rule"


@pytest.mark.parametrize(
    ("section", "match"),
    [
        ({"tune": {"observation_width": [1.0]}}, r"inhand.tune.observation_width is not tunable"),
        ({"tune": {"observation_bandwidth": [1.0, -2.0]}}, r"candidate -2.0 must be 'median' or"),
        ({"tune": {"observation_bandwidth": []}}, "must be a non-empty list"),
        (
            {"tune": {"observation_bandwidth": [1.0]}, "model": {"observation_bandwidth": 2.5}},
            "inhand.model.observation_bandwidth is tuned",
        ),
        ({"paper_rules": ["decay"]}, r"paper_rules: 'decay' must be one of \['observation_"),
        ({"selection_metric": "accuracy"}, r"selection_metric='accuracy' must be one of"),
        ({"plan_tune": {"n_neigbors": [10]}}, r"inhand.plan_tune.n_neigbors is not tunable"),
        ({"plan_tune": {"n_neighbors": [10, 2.5]}}, r"candidate 2.5 must be an integer >= 1"),
        (
            {"plan_tune": {"observation_bandwidth": [1.0]}},
            r"plan_tune.observation_bandwidth is not",
        ),
        (
            {"plan_tune": {"n_neighbors": [10]}, "space": {"n_neighbors": 10}},
            r"inhand.space.n_neighbors is tuned \(inhand.plan_tune.n_neighbors\)",
        ),
    ],
)
def test_bad_tune_config_names_the_key_and_the_allowed_values(section, match):
    with pytest.raises(ValueError, match=match):
        inhand.DECLARATION.check_config(section)


def test_compare_tunes_the_indicator_tpsrs_window_and_lengths_only():
    from psrcore.experiments import compare

    tune = {"rank": [2, 5], "window": [2, 3], "indicator_lengths": ["window", "all"]}
    compare.DECLARATION.check_config({"tune": tune})
    assert compare.DECLARATION.tuned_names("tpsr_indicator", tune) == list(tune)
    assert compare.DECLARATION.tuned_names("tpsr_string", tune) == ["rank"]
    assert compare.DECLARATION.tuned_names("hsepsr", tune) == []
    with pytest.raises(ValueError, match=r"indicator_lengths: candidate 'some' must be one of"):
        compare.DECLARATION.check_config({"tune": {"indicator_lengths": ["all", "some"]}})

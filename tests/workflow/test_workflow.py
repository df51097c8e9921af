"""The Snakemake workflow end to end on a tiny config in a temporary directory."""

import os

import numpy as np
import pandas as pd
import pytest
import yaml
from tiny_workflow import TINY, make_workdir, run_snakemake, tiny_with

from psrcore.experiments.srl import catalogue_methods
from psrcore.models import model_entry

pytestmark = [pytest.mark.workflow, pytest.mark.drake]

WAM_FIGURES = ["fig3a_encoder", "fig4_images", "fig5ab_mse", "fig5cd_images", "fig6_one_step"]
INHAND_VARIANTS = {"selected", "paper_observation_bandwidth", "paper_all"}
SUMMARY_COLUMNS = [
    "n_objects",
    "planner",
    "trials",
    "recognition_rate",
    "mean_actions",
    "mean_planning_time_s",
]


def test_all_targets_built(tiny_run):
    results = tiny_run / "results"
    summary = pd.read_csv(results / "tables" / "arcube_summary.csv")
    assert list(summary.columns[:6]) == SUMMARY_COLUMNS
    assert sorted(zip(summary["n_objects"], summary["planner"], strict=True)) == [
        (10, "greedy_mi"),
        (10, "random"),
        (12, "greedy_mi"),
        (12, "random"),
    ]
    assert (summary["trials"] == 3).all()
    greedy = summary[summary["planner"] == "greedy_mi"]
    assert (greedy["recognition_rate"] == 1.0).all()
    trials = pd.read_csv(results / "tables" / "arcube_trials.csv")
    assert len(trials) == 2 * 2 * 3 * 6
    assert (results / "tables" / "arcube_summary.md").read_text().split("|")[
        1
    ].strip() == "n_objects"
    fig5 = pd.read_csv(results / "tables" / "arcube_fig5_posterior.csv")
    assert fig5["entropy_bits"].iloc[-1] < 0.05
    figures = (
        ["arcube_fig7_entropy.png", "arcube_fig8_scaling.png"]
        + [
            f"inhand_fig{name}.png"
            for name in ("2c_features", "3_bspace", "4_filtering", "5_values")
        ]
        + ["srl_projections.png"]
        + [f"wam_{name}.png" for name in WAM_FIGURES]
    )
    for figure in figures:
        assert (results / "figures" / figure).read_bytes()[:4] == b"\x89PNG"
    filtering = pd.read_csv(results / "tables" / "inhand_filtering.csv")
    assert set(filtering["method"]) == {"rbf", "string"}
    overall = filtering[filtering["step"].isna() & (filtering["metric"] == "mean_abs_error_deg")]
    sizes = TINY["inhand"]["n_windows"]
    assert len(overall) == 2 * len(sizes) * len(INHAND_VARIANTS) and (overall["value"] >= 0).all()
    goals = pd.read_csv(results / "tables" / "inhand_goals.csv")
    assert set(goals["goal_index"]) == {0, 1, 2, 3}
    assert set(goals.query("metric == 'success'")["value"]) <= {0, 1}
    assert set(goals["policy"]) == set(TINY["inhand"]["policies"])  # random, oracle among them
    assert set(goals["loop"]) == {0, 1}  # data.test_loops
    assert set(goals.loc[goals["variant"] == "paper_all", "policy"]) == {"paper"}
    # closed loops at inhand.closed_loop_windows only; the other size filters, with empty goals
    assert set(goals["n_windows"]) == set(TINY["inhand"]["closed_loop_windows"])
    assert set(filtering["n_windows"]) == set(sizes)
    assert pd.read_csv(next((results / "inhand").glob("*/*/n_windows~20/*/*/goals.csv"))).empty
    claims = pd.read_csv(results / "tables" / "claims.csv")
    assert set(claims["paper"]) == {"000", "001", "002", "003", "ours"}
    assert claims["verdict"].isin(["holds", "fails", "undecided"]).all()
    assert claims["claim"].str.contains("informative policy reaches more goals than random").any()
    page = (results / "results.md").read_text()  # every claim row is on the results page
    assert all(claim in page for claim in claims["claim"])
    headings = [line for line in page.splitlines() if line.startswith("## ")]
    assert [h.split()[1].rstrip(":") for h in headings] == [
        "Claims", "Comparison", "In-hand", "In-hand", "Arm", "State", "ARcube"
    ]  # fmt: skip
    scores = pd.read_csv(results / "tables" / "srl_scores.csv")
    assert scores["value"].notna().all()
    metrics = ["knn_mse", "knn_mse_whitened", "nieqa_local", "nieqa_global", "gtc"]
    quality = scores[scores["metric"].isin(metrics)]
    for data, rows in quality.groupby("data"):  # 7 representations (and chance) + compare's
        catalogue = catalogue_methods(TINY["compare"]["models"], data)
        assert len(catalogue) == 6  # the TPSRs, HSE-PSR, n-gram, IO-HMM: a state on this world
        assert len(rows) == (7 + len(catalogue)) * len(metrics), data
        assert set(catalogue) <= set(rows["method"]), data
    fits = scores[scores["metric"] == "fit_converged"]  # data x (auto-encoder, robotic priors)
    assert len(fits) == 2 * 2 and set(fits["value"]) <= {0.0, 1.0}
    assert "flag" in pd.read_csv(results / "tables" / "srl_table.csv")
    # srl's PSRs take their experiments' validation choices
    for data, name in (("inhand", "observation_bandwidth"), ("wam", "observation_ridge")):
        used = yaml.safe_load((results / "srl" / f"data~{data}" / "seed~0" / "method~psr" /
                               "params.json").read_text())["params"]["chosen"]  # fmt: skip
        selection = pd.read_csv(results / "tables" / f"{data}_selection.csv")
        chosen = selection[selection["chosen"] & (selection["seed"] == 0)][name].astype(str)
        assert str(used[name]) in set(chosen), (data, used, set(chosen))
    for _, rows in scores.query("metric == 'knn_mse'").groupby("data"):
        floor = rows.set_index("method")["value"]
        assert floor["ground_truth"] == floor.min()
    matrix = pd.read_csv(results / "tables" / "compare.csv")
    models = set(TINY["compare"]["models"])
    for world in TINY["compare"]["worlds"]:
        assert set(matrix.loc[matrix["world"] == world, "model"]) == models  # no silent gap
    no_exact = matrix[(matrix["model"] == "exact") & (matrix["world"] != "tiger")]
    assert no_exact["value"].isna().all() and no_exact["reason"].notna().all()
    tiger = matrix[(matrix["world"] == "tiger") & (matrix["metric"] == "tv_exact")]
    assert tiger.set_index("model").loc["exact", "value"].max() < 1e-12
    bits = matrix[(matrix["world"] == "tiger") & (matrix["metric"] == "log_loss_bits")]
    assert np.isfinite(bits.set_index("model").loc[["ngram", "iohmm"], "value"]).all()
    selection = pd.read_csv(results / "tables" / "compare_selection.csv")
    tuned = {m for m in models if model_entry(m).learned}
    assert set(selection["method"]) == tuned  # every learned model chose on validation
    assert (results / "figures" / "compare_heatmap.png").read_bytes()[:4] == b"\x89PNG"
    bench = yaml.safe_load((results / "bench" / "arcube_planner.json").read_text())
    assert bench["greedy_mi"]["max_abs_gain_difference_bits"] < 1e-9
    fidelity = yaml.safe_load((results / "bench" / "inhand.json").read_text())["time_steps"]
    assert fidelity["reference_time_step_s"] == 0.004
    rows = fidelity["per_step"]
    assert set(rows) == {"0.004", "0.005"} and rows["0.004"]["turn_error_max_deg"] == 0.0
    assert all(np.isfinite(list(row.values())).all() for row in rows.values())
    assert not list(results.rglob("*.tmp*"))
    umask = os.umask(0o022)
    os.umask(umask)
    modes = {path.stat().st_mode & 0o777 for path in results.rglob("*") if path.is_file()}
    assert modes == {0o666 & ~umask}  # readable by the group and others the umask allows


@pytest.mark.parametrize(
    ("experiment", "tuned", "methods", "table"),
    [
        ("inhand", "observation_bandwidth", {"rbf", "string"}, "inhand_filtering.csv"),
        ("wam", "observation_ridge", {"hsepsr"}, "wam_errors.csv"),
    ],
)
def test_selection_runs_chosen_values_beside_the_paper_rule(
    tiny_run, experiment, tuned, methods, table
):
    tables = tiny_run / "results" / "tables"
    selection = pd.read_csv(tables / f"{experiment}_selection.csv", dtype={tuned: str})
    assert set(selection["method"]) == methods
    keys = [c for c in selection.columns if c not in (tuned, "metric", "score", "chosen")]
    assert (selection.groupby(keys)["chosen"].sum() == 1).all()
    best = selection.loc[selection.groupby(keys)["score"].idxmin()]
    assert best["chosen"].all()  # the lowest validation error is the choice
    rows = pd.read_csv(tables / table, dtype={tuned: str})
    rows = rows[rows["method"].str.startswith(tuple(methods))]
    chosen = set(selection.loc[selection["chosen"], tuned])
    assert set(rows.loc[rows["variant"] == "selected", tuned]) <= chosen
    assert set(rows.loc[rows["variant"] == f"paper_{tuned}", tuned]) == {"paper"}


def test_plan_settings_are_chosen_by_validation_closed_loops(tiny_run):
    tables = tiny_run / "results" / "tables"
    selection = pd.read_csv(tables / "inhand_plan_selection.csv")
    assert set(selection["method"]) == {"rbf", "string"}
    assert set(selection["n_neighbors"]) == set(TINY["inhand"]["plan_tune"]["n_neighbors"])
    per_point = selection.groupby(["method", "rank", "n_windows"])
    assert (per_point["chosen"].sum() == 1).all()
    best = selection.loc[per_point["score"].idxmax()]  # idxmax: the first of equal scores
    assert best["chosen"].all()
    scores = pd.concat(
        pd.read_csv(path) for path in (tiny_run / "results/inhand/plan_validation").rglob("*.csv")
    )
    rates = scores[scores["metric"] == "new_goal_success_rate"]["value"].dropna()
    assert rates.between(0, 1).all()
    assert set(scores["world"]) == set(range(TINY["inhand"]["data"]["validation_loops"]))
    chosen = selection[selection["chosen"]].set_index("method")
    goals = pd.read_csv(tables / "inhand_goals.csv")
    for method, rows in goals.groupby("method"):
        for name in TINY["inhand"]["plan_tune"]:  # every variant and policy
            assert set(rows[name]) == {chosen.loc[method, name]}, name
    assert goals["learn_transitions"].dtype == bool  # read back as booleans, not strings


def test_test_split_never_reaches_selection(tiny_run, tmp_path):
    config = yaml.safe_load(yaml.safe_dump(TINY))
    config["inhand"]["data"]["test_seed"] += 500
    config["wam"]["data"]["test_seed"] += 500
    config["compare"]["pomdp"]["data"]["test_seed"] += 500
    workdir = make_workdir(tmp_path / "other_test", config)
    names = ("inhand", "inhand_plan", "wam", "compare")
    targets = [f"results/tables/{name}_selection.csv" for name in names]
    result = run_snakemake(workdir, "--cores", "2", *targets)
    assert result.returncode == 0, result.stderr[-3000:]
    for target in targets:
        pd.testing.assert_frame_equal(pd.read_csv(workdir / target), pd.read_csv(tiny_run / target))
    data = [workdir / "results" / name / "data" for name in ("inhand", "wam", "compare")]
    assert not [path for folder in data for path in folder.glob("**/test*")]  # never simulated


def test_one_core_gives_identical_tables(tiny_run, tmp_path):
    workdir = make_workdir(tmp_path / "run1", TINY)
    result = run_snakemake(workdir, "--cores", "1", "arcube")
    assert result.returncode == 0, result.stderr[-3000:]
    for name in ("arcube_trials.csv", "arcube_fig5_posterior.csv"):
        one, two = (pd.read_csv(d / "results" / "tables" / name) for d in (workdir, tiny_run))
        if "metric" in one:
            one, two = (t[t["metric"] != "planning_time_s"] for t in (one, two))
        pd.testing.assert_frame_equal(one.reset_index(drop=True), two.reset_index(drop=True))


# one case of each check, run as a user would (the others: tests/unit/test_config_checks.py)
@pytest.mark.parametrize(
    ("config", "named"),
    [
        (tiny_with(["arcube", "trails"], 3), "'trails' was unexpected"),  # the schema
        (
            tiny_with(["inhand", "n_windows"], [500]),
            "inhand.n_windows=500",
        ),  # an experiment's check
        (
            tiny_with(["inhand", "world"], {"squeeze_force": -1}),  # the world's dataclass
            "config key inhand.world: InHandParams.squeeze_force=-1 must be",
        ),
        (
            tiny_with(
                ["resources"],
                {
                    "default": {"mem_mb": 1, "runtime": 1},
                    "inhand_pont": {"mem_mb": 1, "runtime": 1},
                },
            ),
            "config key resources.inhand_pont is not a rule name",  # the rule names
        ),
    ],
)
def test_bad_config_stops_before_any_job(tmp_path, config, named):
    workdir = make_workdir(tmp_path / "bad", config)
    result = run_snakemake(workdir, "--cores", "1")
    assert result.returncode != 0
    assert named in result.stderr + result.stdout
    assert not (workdir / "results").exists()

# The sweep review: the run index over every registered experiment (EXPERIMENTS, from each
# experiment's declaration) and benchmark, and the report categories. A new experiment
# registers itself in its own .smk (register_experiment) and adds a notebook
# (workflow/notebooks/<experiment>.ipynb); nothing here changes.
#
# Convention of a point rule: it writes its tidy tables (experiment, method, <params...>,
# seed, [keys...], metric, value) and params.json into results/<experiment>/<point>/ and
# its benchmark to results/benchmarks/<rule>/<point>.tsv.
from psrcore.utils.provenance import build_info
from psrcore.experiments.runs import BENCHMARK_SUMMARY

# Benchmarks (one job each): its rule and the JSON it writes, whose top level holds the summary
# of every benchmark (BENCHMARK_SUMMARY: seconds, target_seconds, meets_target)
BENCHMARKS = {
    "arcube_planner": {
        "rule": "bench_arcube",
        "json": "results/bench/arcube_planner.json",
    },
    "tpsr": {"rule": "bench_tpsr", "json": "results/bench/tpsr.json"},
    "inhand": {"rule": "bench_inhand", "json": "results/bench/inhand.json"},
    "hsepsr": {"rule": "bench_hsepsr", "json": "results/bench/hsepsr.json"},
    "wam": {"rule": "bench_wam", "json": "results/bench/wam.json"},
}
BENCH_CATEGORY = "Benchmarks"
CATEGORY = {name: e["declaration"].category for name, e in EXPERIMENTS.items()}
CATEGORY["bench"] = BENCH_CATEGORY


# Run index (rules in review.smk)
BUILD = build_info(PROJECT_ROOT)
REVIEW_EXPERIMENTS = [*EXPERIMENTS, "bench"]


def get_runs():
    """One manifest entry per job the run index covers (see psrcore.experiments.runs.run_index)."""
    runs = []
    for experiment, entry in EXPERIMENTS.items():
        space, declaration = entry["space"], entry["declaration"]
        specs = declaration.run_index_metrics()
        for instance, (_, row) in zip(
            space.instance_patterns, space.dataframe.iterrows()
        ):
            metrics = {name: specs[name] for name in entry["point_metrics"](row)}
            tables = sorted({spec["table"] for spec in metrics.values()})
            run_dir = f"results/{experiment}/{instance}"
            runs.append(
                {
                    "experiment": experiment,
                    "rule": declaration.point_rule,
                    "point": {
                        key: getattr(v, "item", lambda: v)() for key, v in row.items()
                    },
                    "method": str(row[declaration.method_axis]),
                    "method_column": declaration.method_axis,
                    "tables": {name: f"{run_dir}/{name}" for name in tables},
                    "metrics": metrics,
                    "params": f"{run_dir}/params.json",
                    "benchmark": f"results/benchmarks/{declaration.point_rule}/{instance}.tsv",
                    "run_dir": run_dir,
                }
            )
    for name, bench in BENCHMARKS.items():
        runs.append(
            {
                "experiment": "bench",
                "rule": bench["rule"],
                "method": name,
                "json": bench["json"],
                "benchmark": f"results/benchmarks/{bench['rule']}.tsv",
                "threads": workflow.cores,
            }
        )
    return runs


def get_run_files(wildcards):
    """Every file the run index reads, so that it waits for every job."""
    files = []
    for run in get_runs():
        files += [*run.get("tables", {}).values(), run.get("params"), run.get("json")]
        files.append(run["benchmark"])
    return [path for path in files if path is not None]


# The run's timing table (review_timing) reads every job's benchmark file under
# BENCHMARK_FOLDER, by convention <rule>.tsv or <rule>/<wildcards...>.tsv (checked here)
BENCHMARK_FOLDER = "results/benchmarks"
TIMING_TARGETS = [
    "results/tables/run_timing.csv",
    "results/tables/run_timing.md",
    "results/tables/run_timing_total.csv",
    "results/tables/run_timing_total.md",
    "results/tables/run_schedule.csv",
    "results/tables/run_schedule.md",
]


def benchmarked_rules(rules):
    """Names of the ``rules`` with ``benchmark:``, each file under its rule's name."""
    names = []
    for declared in rules:
        if declared.benchmark is None:
            continue
        path = str(declared.benchmark)
        if not path.startswith(
            (
                f"{BENCHMARK_FOLDER}/{declared.name}.tsv",
                f"{BENCHMARK_FOLDER}/{declared.name}/",
            )
        ):
            raise ValueError(
                f"the benchmark {path!r} of {declared.name} must be {BENCHMARK_FOLDER}/"
                f"{declared.name}.tsv or {BENCHMARK_FOLDER}/{declared.name}/... (the run timing"
                " table finds a job's rule by its benchmark path)"
            )
        names.append(declared.name)
    return sorted(names)


def get_timed_targets(wildcards):
    """Every target of `rule all` but the timing table, so that it is the last job."""
    targets = [t for entry in EXPERIMENTS.values() for t in entry["targets"]]
    targets += [*BENCH_TARGETS, *review_targets()]
    return [target for target in targets if target not in TIMING_TARGETS]


def claims_inputs(wildcards):
    """The tables each present experiment's claims read (psrcore.experiments.claims)."""
    inputs = {}
    if "inhand" in EXPERIMENTS:
        inputs["inhand_filtering"] = "results/tables/inhand_filtering.csv"
        inputs["inhand_goals"] = "results/tables/inhand_goals.csv"
    if "wam" in EXPERIMENTS:
        inputs["wam_metrics"] = point_files("wam", "metrics.csv", WAM_SPACE)
    if "srl" in EXPERIMENTS:
        inputs["srl_scores"] = "results/tables/srl_scores.csv"
    if "arcube" in EXPERIMENTS:
        inputs["arcube_trials"] = "results/tables/arcube_trials.csv"
    if "compare" in EXPERIMENTS:
        inputs["compare"] = "results/tables/compare.csv"
        inputs["compare_selection"] = "results/tables/compare_selection.csv"
    return inputs


def results_page_inputs(wildcards):
    """The tables of each present experiment that the results page shows."""
    inputs = {
        "build": "results/tables/build.json",
        "claims": "results/tables/claims.md",
    }
    if "compare" in EXPERIMENTS:
        inputs["compare_summary"] = "results/tables/compare_summary.csv"
    if "inhand" in EXPERIMENTS:
        inputs["inhand_filtering_summary"] = (
            "results/tables/inhand_filtering_summary.csv"
        )
        inputs["inhand_goals_summary"] = "results/tables/inhand_goals_summary.csv"
    for name in ("wam_summary", "srl_table", "arcube_summary"):
        if name.split("_")[0] in EXPERIMENTS:
            inputs[name] = f"results/tables/{name}.md"
    return inputs


def review_targets():
    return [
        "results/tables/claims.csv",
        "results/results.md",
        "results/tables/runs.parquet",
        "results/tables/runs.csv",
        *expand("results/tables/{experiment}_runs.csv", experiment=REVIEW_EXPERIMENTS),
        *TIMING_TARGETS,
    ]

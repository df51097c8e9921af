# Sweep review: build provenance, the run index of every sweep, its per-experiment views
# (report tables), and the run's timing table. The experiments come from EXPERIMENTS and BENCHMARKS (review_common.smk).


# cheap jobs run on the submitting host, not as cluster jobs
localrules:
    publish_results,
    results_page,
    review_build,
    review_runs,
    review_sweep_table,
    review_timing,


rule review:
    """The run index of every sweep and its per-experiment views."""
    input:
        review_targets(),


rule review_build:
    """Build provenance: git commit, dirty flag and package versions."""
    output:
        "results/tables/build.json",
    log:
        "results/logs/review_build.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        build=BUILD,
    script:
        "../scripts/review_build.py"


rule review_runs:
    """The run index: one row per job with its metrics, timing and provenance."""
    input:
        build="results/tables/build.json",
        runs=get_run_files,
    output:
        parquet="results/tables/runs.parquet",
        csv="results/tables/runs.csv",
        columns="results/tables/runs.json",
    log:
        "results/logs/review_runs.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        runs=get_runs(),
        metrics={
            **{
                name: entry["declaration"].metric_names()
                for name, entry in EXPERIMENTS.items()
            },
            "bench": list(BENCHMARK_SUMMARY),
        },
        parameters={
            name: [
                column
                for column in entry["space"].dataframe.columns
                if column != entry["declaration"].method_axis
            ]
            for name, entry in EXPERIMENTS.items()
        },
    script:
        "../scripts/review_runs.py"


rule review_sweep_table:
    """One experiment's rows of the run index, for the report."""
    input:
        runs="results/tables/runs.parquet",
    output:
        table=report(
            "results/tables/{experiment}_runs.csv",
            caption="../report/runs.rst",
            category=lambda wildcards: CATEGORY[wildcards.experiment],
            subcategory="Run index",
            labels={"experiment": "{experiment}", "table": "runs"},
        ),
        table_md="results/tables/{experiment}_runs.md",
    log:
        "results/logs/review_sweep_table/{experiment}.log",
    wildcard_constraints:
        experiment="|".join(REVIEW_EXPERIMENTS),
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    script:
        "../scripts/review_sweep_table.py"


rule review_timing:
    """The run's timing: per rule, the run's wall time, and the DAG replayed on 1-64 cores."""
    input:
        # not read: every other target, so that every job has written its benchmark file
        targets=get_timed_targets,
    output:
        table=report(
            "results/tables/run_timing.csv",
            caption="../report/run_timing.rst",
            category=BENCH_CATEGORY,
            subcategory="Run timing",
            labels={"table": "per rule"},
        ),
        table_md="results/tables/run_timing.md",
        total=report(
            "results/tables/run_timing_total.csv",
            caption="../report/run_timing.rst",
            category=BENCH_CATEGORY,
            subcategory="Run timing",
            labels={"table": "run"},
        ),
        total_md="results/tables/run_timing_total.md",
        schedule=report(
            "results/tables/run_schedule.csv",
            caption="../report/run_timing.rst",
            category=BENCH_CATEGORY,
            subcategory="Run timing",
            labels={"table": "schedule"},
        ),
        schedule_md="results/tables/run_schedule.md",
    log:
        "results/logs/review_timing.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        benchmarks=BENCHMARK_FOLDER,
        rules=benchmarked_rules(workflow.rules),
        cores=workflow.cores,
        # the DAG the schedule replays: this workflow with this run's config
        snakefile=workflow.main_snakefile,
        configfiles=[str(path) for path in workflow.configfiles],
        config=config,
    script:
        "../scripts/review_timing.py"


rule claims:
    """The papers' claims and ours, each with a paired interval over seeds and a verdict."""
    input:
        unpack(claims_inputs),
    output:
        table=report(
            "results/tables/claims.csv",
            caption="../report/claims.rst",
            category="Claims",
            subcategory="Tables",
            labels={"table": "claims"},
        ),
        markdown="results/tables/claims.md",
    log:
        "results/logs/claims.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        inhand_point=lambda wildcards: {
            key: config["inhand"]["figures"][key] for key in ("rank", "n_windows")
        },
    script:
        "../scripts/claims.py"


rule results_page:
    """The measured results as one page, every number from the run's tables."""
    input:
        unpack(results_page_inputs),
    output:
        page="results/results.md",
    log:
        "results/logs/results_page.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    script:
        "../scripts/results_page.py"


rule publish_results:
    """docs/results.md: this run's results page for the repository (asked for by name)."""
    input:
        page="results/results.md",
    output:
        page="docs/results.md",
    log:
        "results/logs/publish_results.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        # the config files of the run, as a reader would pass them
        configfiles=[os.path.relpath(path) for path in workflow.configfiles],
    script:
        "../scripts/publish_results.py"

# Paper 003: mutual-information belief-space planning on ARcubes.
from psrcore.experiments.arcube import DECLARATION as ARCUBE_DECLARATION
from psrcore.experiments.arcube import planner_params as arcube_planner_params
from psrcore.experiments.arcube import sweep as arcube_sweep

ARCUBE = config["arcube"]
ARCUBE_SWEEP = arcube_sweep(config)
ARCUBE_SPACE = space(ARCUBE_SWEEP.test)
ARCUBE_CATEGORY = ARCUBE_DECLARATION.category
# Fig. 7: step tables of its size, every planner, the first seed
ARCUBE_FIG7_STEPS = point_files(
    "arcube", "steps.csv", space(ARCUBE_SWEEP.named["fig7"])
)
register_experiment(ARCUBE_DECLARATION, ARCUBE_SPACE)


wildcard_constraints:
    n_objects=r"\d+",
    planner="|".join(ARCUBE["planners"]),


# cheap jobs run on the submitting host, not as cluster jobs
localrules:
    arcube_summary,
    arcube_fig5,
    arcube_fig7,
    arcube_fig8,


rule arcube:
    """Paper 003: ARcube recognition summary, Fig. 5 posterior, Figs. 7 and 8."""
    input:
        EXPERIMENTS["arcube"]["targets"],


rule arcube_trials:
    """One ARcube sweep point: recognition trials of one planner, size and seed."""
    output:
        trials=report(
            f"results/arcube/{ARCUBE_SPACE.wildcard_pattern}/trials.csv",
            caption="../report/arcube_trials.rst",
            category=ARCUBE_CATEGORY,
            subcategory="Sweep points",
            labels=point_labels(ARCUBE_SPACE),
        ),
        steps=f"results/arcube/{ARCUBE_SPACE.wildcard_pattern}/steps.csv",
        params=f"results/arcube/{ARCUBE_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/arcube_trials/{ARCUBE_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/arcube_trials/{ARCUBE_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    resources:
        **get_resources("arcube_trials"),
    params:
        point=ARCUBE_SPACE.instance,
        trials=ARCUBE["trials"],
        planner_params=arcube_planner_params(ARCUBE),
    script:
        "../scripts/arcube_trials.py"


rule arcube_summary:
    """ARcube summary per size and planner with 95% intervals, and all trials."""
    input:
        trials=point_files("arcube", "trials.csv", ARCUBE_SPACE),
    output:
        summary=report(
            "results/tables/arcube_summary.csv",
            caption="../report/arcube_summary.rst",
            category=ARCUBE_CATEGORY,
            subcategory="Summary",
            labels=sweep_labels(ARCUBE_SPACE),
        ),
        summary_md="results/tables/arcube_summary.md",
        trials="results/tables/arcube_trials.csv",
    log:
        "results/logs/arcube_summary.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    script:
        "../scripts/arcube_summary.py"


rule arcube_fig5:
    """Paper 003 Fig. 5: the object posterior after each action of one run."""
    output:
        table=report(
            "results/tables/arcube_fig5_posterior.csv",
            caption="../report/arcube_fig5.rst",
            category=ARCUBE_CATEGORY,
            subcategory="Fig. 5",
            labels={
                "n_objects": str(ARCUBE["fig5"]["n_objects"]),
                "planner": ARCUBE["fig5"]["planner"],
                "seed": str(ARCUBE["fig5"]["seed"]),
            },
        ),
        table_md="results/tables/arcube_fig5_posterior.md",
    log:
        "results/logs/arcube_fig5.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        run=ARCUBE["fig5"],
        planner_params=arcube_planner_params(ARCUBE),
    script:
        "../scripts/arcube_fig5.py"


rule arcube_fig7:
    """Paper 003 Fig. 7: entropy traces of every planner at one size."""
    input:
        steps=ARCUBE_FIG7_STEPS,
    output:
        figure=report(
            "results/figures/arcube_fig7_entropy.png",
            caption="../report/arcube_fig7.rst",
            category=ARCUBE_CATEGORY,
            subcategory="Fig. 7",
            labels=sweep_labels(
                ARCUBE_SPACE,
                n_objects=ARCUBE["fig7"]["n_objects"],
                seed=ARCUBE["seeds"][0],
            ),
        ),
    log:
        "results/logs/arcube_fig7.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        trials=ARCUBE["fig7"]["trials"],
    script:
        "../scripts/arcube_fig7.py"


rule arcube_fig8:
    """Paper 003 Fig. 8: actions and planning time against the number of objects."""
    input:
        summary="results/tables/arcube_summary.csv",
    output:
        table=report(
            "results/tables/arcube_fig8.csv",
            caption="../report/arcube_fig8.rst",
            category=ARCUBE_CATEGORY,
            subcategory="Fig. 8",
            labels=sweep_labels(ARCUBE_SPACE),
        ),
        table_md="results/tables/arcube_fig8.md",
        figure=report(
            "results/figures/arcube_fig8_scaling.png",
            caption="../report/arcube_fig8.rst",
            category=ARCUBE_CATEGORY,
            subcategory="Fig. 8",
            labels=sweep_labels(ARCUBE_SPACE),
        ),
    log:
        "results/logs/arcube_fig8.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    script:
        "../scripts/arcube_fig8.py"

# Paper 002: KNN-MSE, NIEQA and GTC of every learned state representation of the workbench.
# One srl_represent job per data set, seed and representation (each independent of the others),
# joined per data set and seed by srl_point: the sweep point of the run index.
from psrcore.experiments.srl import DECLARATION as SRL_DECLARATION
from psrcore.experiments.srl import METHODS as SRL_METHODS
from psrcore.experiments.srl import compare_model_files as srl_compare_model_files
from psrcore.experiments.srl import psr_point as srl_psr_point
from psrcore.experiments.srl import sweep as srl_sweep

SRL = config["srl"]
SRL_SWEEP = srl_sweep(config)
SRL_SPACE = space(SRL_SWEEP.test)
# paper 002's methods, and compare's models with a state on each data set's world
SRL_METHOD_SPACE = space(SRL_SWEEP.named["methods"])
SRL_CATEGORY = SRL_DECLARATION.category
register_experiment(SRL_DECLARATION, SRL_SPACE)


wildcard_constraints:
    data="|".join(SRL_DECLARATION.methods),


# cheap jobs run on the submitting host, not as cluster jobs
localrules:
    srl_point,
    srl_tables,
    srl_figure,


rule srl:
    """Paper 002: state-representation scores table and projections figure."""
    input:
        EXPERIMENTS["srl"]["targets"],


rule srl_represent:
    """One srl data set, seed and representation: its states of the test split, scored."""
    input:
        train=lambda wildcards: EXPERIMENTS[wildcards.data]["split_data"]["train"],
        test=lambda wildcards: EXPERIMENTS[wildcards.data]["split_data"]["test"],
        # the experiment's selected, fitted PSR (rules inhand_fit and wam_fit): its states,
        # and its window for every method; inhand.smk and wam.smk define the paths (wam.smk
        # is included after this file)
        model=lambda wildcards: {"inhand": inhand_model_file, "wam": wam_model_file}[
            wildcards.data
        ](srl_psr_point(config, wildcards.data, int(wildcards.seed))),
        # compare's fitted model of a compare_<model> method (rule compare_fit)
        compare_model=lambda wildcards: srl_compare_model_files(
            config, wildcards.data, wildcards.method, wildcards.seed
        ),
    output:
        scores=f"results/srl/{SRL_METHOD_SPACE.wildcard_pattern}/scores.csv",
        states=f"results/srl/{SRL_METHOD_SPACE.wildcard_pattern}/states.npz",
        sidecar=f"results/srl/{SRL_METHOD_SPACE.wildcard_pattern}/states.json",
        params=f"results/srl/{SRL_METHOD_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/srl_represent/{SRL_METHOD_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/srl_represent/{SRL_METHOD_SPACE.wildcard_pattern}.tsv"
    wildcard_constraints:
        method="|".join(SRL_METHOD_SPACE.dataframe["method"].unique()),
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    resources:
        **get_resources("srl_represent"),
    params:
        point=SRL_METHOD_SPACE.instance,
        max_fit_samples=SRL["max_fit_samples"],
        settings=lambda wildcards: SRL[wildcards.data],
        model_plugins=COMPARE_PLUGINS,
        k=SRL["k"],
        n_neighbors=SRL["n_neighbors"],
    script:
        "../scripts/srl_represent.py"


rule srl_point:
    """One srl data set and seed: every representation's scores and states, joined."""
    input:
        # the files of every srl_represent job of the point
        scores=lambda wildcards: point_files(
            "srl",
            "scores.csv",
            select_space(
                SRL_METHOD_SPACE, data=wildcards.data, seed=int(wildcards.seed)
            ),
        ),
        states=lambda wildcards: point_files(
            "srl",
            "states.npz",
            select_space(
                SRL_METHOD_SPACE, data=wildcards.data, seed=int(wildcards.seed)
            ),
        ),
    output:
        scores=report(
            f"results/srl/{SRL_SPACE.wildcard_pattern}/scores.csv",
            caption="../report/srl_point.rst",
            category=SRL_CATEGORY,
            subcategory="Sweep points",
            labels=point_labels(SRL_SPACE),
        ),
        states=f"results/srl/{SRL_SPACE.wildcard_pattern}/states.npz",
        sidecar=f"results/srl/{SRL_SPACE.wildcard_pattern}/states.json",
        params=f"results/srl/{SRL_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/srl_point/{SRL_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/srl_point/{SRL_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        point=SRL_SPACE.instance,
        methods=list(SRL_METHODS),
    script:
        "../scripts/srl_point.py"


rule srl_tables:
    """The srl table: every method x metric with 95% intervals over seeds."""
    input:
        scores=point_files("srl", "scores.csv", SRL_SPACE),
    output:
        scores=report(
            "results/tables/srl_scores.csv",
            caption="../report/srl_tables.rst",
            category=SRL_CATEGORY,
            subcategory="Scores",
            labels={**sweep_labels(SRL_SPACE), "table": "scores"},
        ),
        summary="results/tables/srl_summary.csv",
        table_csv="results/tables/srl_table.csv",
        table=report(
            "results/tables/srl_table.md",
            caption="../report/srl_tables.rst",
            category=SRL_CATEGORY,
            subcategory="Scores",
            labels={**sweep_labels(SRL_SPACE), "table": "summary"},
        ),
    log:
        "results/logs/srl_tables.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        experiments=list(SRL_DECLARATION.methods),
        seeds=SRL["seeds"],
    script:
        "../scripts/srl_tables.py"


rule srl_figure:
    """2-D projections of every representation of each data set."""
    input:
        # states of the first seed of every data set (one row each in the figure)
        states=point_files("srl", "states.npz", space(SRL_SWEEP.named["figure"])),
    output:
        figure=report(
            "results/figures/srl_projections.png",
            caption="../report/srl_figure.rst",
            category=SRL_CATEGORY,
            subcategory="Projections",
            labels=sweep_labels(SRL_SPACE, seed=SRL["seeds"][0]),
        ),
    log:
        "results/logs/srl_figure.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        experiments=list(SRL_DECLARATION.methods),
    script:
        "../scripts/srl_figure.py"

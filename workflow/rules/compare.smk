# Every model on every world (issue 15): classic POMDP domains (psrcore/domains/pomdp/) and
# the two Drake worlds (the in-hand and arm data of their experiments), one matrix.
# Every learned model is tuned on the validation segments (compare_validate, then select).
# The checks, the cells and the file layout: psrcore/experiments/compare_sweep.py.
from psrcore.experiments import compare_sweep
from psrcore.experiments.compare import DECLARATION as COMPARE_DECLARATION

COMPARE = config["compare"]
# one job per world and model runs every training size and seed (compare.run_point): a
# classic domain's fit is shorter than a job's start
COMPARE_SWEEP = compare_sweep.sweep(config)
# modules whose import registers more models in the catalogue (psrcore.models)
COMPARE_PLUGINS = COMPARE.get("model_plugins", [])
COMPARE_KIND = compare_sweep.world_kinds(COMPARE)
# the data files of each world: its own samples, or a Drake experiment's splits (looked up
# when a job needs them: inhand.smk and wam.smk are included after this file)
COMPARE_DATA = lambda wildcards: compare_sweep.data_files(
    COMPARE, wildcards.world, EXPERIMENTS
)
COMPARE_SPACE = space(COMPARE_SWEEP.test)
# the cells that tune: one validation job each scores every candidate (compare.run_validation)
COMPARE_VALIDATION_SPACE = space(COMPARE_SWEEP.validation)
COMPARE_POINT = COMPARE_SPACE.wildcard_pattern
# one fitted model per key: a cell's training size and seed (rule compare_fit)
COMPARE_MODEL_FILE = compare_sweep.MODEL_FILE
COMPARE_CATEGORY = COMPARE_DECLARATION.category
register_experiment(
    COMPARE_DECLARATION, COMPARE_SPACE, validation_space=COMPARE_VALIDATION_SPACE
)


# cheap jobs run on the submitting host, not as cluster jobs
localrules:
    compare_tables,
    compare_figures,


rule compare:
    """Issue 15: every model on every world, the matrix, its summary and figures."""
    input:
        EXPERIMENTS["compare"]["targets"],


rule compare_simulate:
    """One classic POMDP data file: a domain sampled under the random policy."""
    output:
        data="results/compare/data/{world}/{split}~{index}.npz",
        sidecar="results/compare/data/{world}/{split}~{index}.json",
    log:
        "results/logs/compare_simulate/{world}/{split}~{index}.log",
    benchmark:
        "results/benchmarks/compare_simulate/{world}/{split}~{index}.tsv"
    # rule-local: a global `model` or `world` constraint would bind other plug-ins' wildcards
    wildcard_constraints:
        world="|".join(w for w, kind in COMPARE_KIND.items() if kind == "pomdp")
        or "(?!)",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        domain="{world}",
        # one stream per domain and split: the split's seed and a hash of the domain name
        seed=lambda wildcards: compare_sweep.sample_seed(
            COMPARE, wildcards.split, wildcards.index
        ),
        stream=lambda wildcards: compare_sweep.domain_stream(wildcards.world),
        n_steps=lambda wildcards: compare_sweep.splits(COMPARE)[wildcards.split][1],
    script:
        "../scripts/compare_simulate.py"


rule compare_validate:
    """One compare cell's candidates (its model's validation grid) scored on validation."""
    input:
        # train and validation only: the test split never reaches selection
        unpack(
            lambda wildcards: {
                k: v for k, v in COMPARE_DATA(wildcards).items() if k != "test"
            }
        ),
    output:
        scores=f"results/compare/validation/{COMPARE_VALIDATION_SPACE.wildcard_pattern}/scores.csv",
        params=f"results/compare/validation/{COMPARE_VALIDATION_SPACE.wildcard_pattern}/params.json",
    log:
        f"results/logs/compare_validate/{COMPARE_VALIDATION_SPACE.wildcard_pattern}.log",
    benchmark:
        f"results/benchmarks/compare_validate/{COMPARE_VALIDATION_SPACE.wildcard_pattern}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    resources:
        **get_resources("compare_validate"),
    params:
        point=COMPARE_VALIDATION_SPACE.instance,
        kind=lambda wildcards: COMPARE_KIND[wildcards.world],
        settings=lambda wildcards: COMPARE[COMPARE_KIND[wildcards.world]],
        train_sizes=lambda wildcards: COMPARE[COMPARE_KIND[wildcards.world]][
            "train_sizes"
        ],
        knn=COMPARE["knn"],
        tune=COMPARE.get("tune", {}),
        seeds=COMPARE["seeds"],
        # the seeds whose validation scores choose the tuned values
        validation_seeds=compare_sweep.validation_seeds(COMPARE),
        model_plugins=COMPARE_PLUGINS,
    script:
        "../scripts/compare_validate.py"


rule compare_fit:
    """One compare cell's models of one training size, every seed, fitted and saved."""
    input:
        train=lambda wildcards: COMPARE_DATA(wildcards)["train"],
        selection="results/tables/compare_selection.csv",
    # one model per key (training size and seed); the seeds share a job: a classic domain's
    # fit is shorter than a job's start
    output:
        models=expand(COMPARE_MODEL_FILE, seed=COMPARE["seeds"], allow_missing=True),
        sidecars=expand(
            COMPARE_MODEL_FILE.removesuffix(".npz") + ".json",
            seed=COMPARE["seeds"],
            allow_missing=True,
        ),
    log:
        f"results/logs/compare_fit/{COMPARE_POINT}/train_size~{{train_size}}.log",
    benchmark:
        f"results/benchmarks/compare_fit/{COMPARE_POINT}/train_size~{{train_size}}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    resources:
        **get_resources("compare_fit"),
    params:
        point=lambda wildcards: {"world": wildcards.world, "model": wildcards.model},
        kind=lambda wildcards: COMPARE_KIND[wildcards.world],
        settings=lambda wildcards: COMPARE[COMPARE_KIND[wildcards.world]],
        tune=COMPARE.get("tune", {}),
        seeds=COMPARE["seeds"],
        model_plugins=COMPARE_PLUGINS,
    script:
        "../scripts/compare_fit.py"


rule compare_point:
    """One compare cell on test: its fitted model of every training size and seed, scored."""
    input:
        unpack(COMPARE_DATA),
        # the artifacts of rule compare_fit for every key of the cell
        models=lambda wildcards: compare_sweep.model_files(
            COMPARE, wildcards.world, wildcards.model
        ),
        # the references every metric divides by, fitted once per training set
        memoryless=lambda wildcards: compare_sweep.model_files(
            COMPARE, wildcards.world, "memoryless"
        ),
        exact=lambda wildcards: compare_sweep.model_files(
            COMPARE, wildcards.world, "exact"
        ),
    output:
        scores=f"results/compare/{COMPARE_POINT}/scores.csv",
        params=f"results/compare/{COMPARE_POINT}/params.json",
    log:
        f"results/logs/compare_point/{COMPARE_POINT}.log",
    benchmark:
        f"results/benchmarks/compare_point/{COMPARE_POINT}.tsv"
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    resources:
        **get_resources("compare_point"),
    params:
        point=COMPARE_SPACE.instance,
        kind=lambda wildcards: COMPARE_KIND[wildcards.world],
        settings=lambda wildcards: COMPARE[COMPARE_KIND[wildcards.world]],
        train_sizes=lambda wildcards: COMPARE[COMPARE_KIND[wildcards.world]][
            "train_sizes"
        ],
        knn=COMPARE["knn"],
        seeds=COMPARE["seeds"],
        fit_keys=lambda wildcards: compare_sweep.fit_keys(COMPARE, wildcards.world),
        model_plugins=COMPARE_PLUGINS,
    script:
        "../scripts/compare_point.py"


rule compare_tables:
    """The compare matrix with the reasons of cells that cannot run, summarised."""
    input:
        scores=point_files("compare", "scores.csv", COMPARE_SPACE),
    output:
        table=report(
            "results/tables/compare.csv",
            caption="../report/compare_tables.rst",
            category=COMPARE_CATEGORY,
            subcategory="Tables",
            labels={"table": "compare"},
        ),
        summary=report(
            "results/tables/compare_summary.csv",
            caption="../report/compare_tables.rst",
            category=COMPARE_CATEGORY,
            subcategory="Tables",
            labels={"table": "compare_summary"},
        ),
        summary_md="results/tables/compare_summary.md",
    log:
        "results/logs/compare_tables.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        # a cell that cannot run gets no job, only its rows with the reason
        skipped=compare_sweep.skipped_cells(COMPARE),
        seeds=COMPARE["seeds"],
    script:
        "../scripts/compare_tables.py"


rule compare_figures:
    """The compare heatmap and learning curves."""
    input:
        summary="results/tables/compare_summary.csv",
    output:
        heatmap=report(
            "results/figures/compare_heatmap.png",
            caption="../report/compare_heatmap.rst",
            category=COMPARE_CATEGORY,
            subcategory="Figures",
            labels={"figure": "heatmap"},
        ),
        curves=report(
            "results/figures/compare_learning_curves.png",
            caption="../report/compare_learning_curves.rst",
            category=COMPARE_CATEGORY,
            subcategory="Figures",
            labels={"figure": "learning curves"},
        ),
    log:
        "results/logs/compare_figures.log",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        models=COMPARE["models"],
        worlds=COMPARE["worlds"],
    script:
        "../scripts/compare_figures.py"

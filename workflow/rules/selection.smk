# Selection on the validation split (ARCHITECTURE.md): one job per experiment that tunes,
# over the validation scores of every candidate (the experiment's <name>_validate rule).


# cheap jobs run on the submitting host, not as cluster jobs
localrules:
    select,


rule select:
    """Chosen values per sweep point from the validation scores of the candidates."""
    input:
        get_validation_scores,
    output:
        selection=report(
            "results/tables/{experiment}_selection.csv",
            caption="../report/selection.rst",
            category=lambda wildcards: _validation(wildcards)["declaration"].category,
            subcategory="Selection",
            labels={"experiment": "{experiment}", "table": "selection"},
        ),
        selection_md="results/tables/{experiment}_selection.md",
    log:
        "results/logs/select/{experiment}.log",
    wildcard_constraints:
        experiment="|".join(TUNED_EXPERIMENTS) or "(?!)",
    conda:
        "../envs/psrcore.yaml"
    threads: 1
    params:
        point_columns=get_selection_keys,
        tuned=lambda wildcards: list(config[wildcards.experiment].get("tune", {})),
        metric=lambda wildcards: get_selection_metric(wildcards).metric
        or get_selection_metric(wildcards).name,
        where=lambda wildcards: get_selection_metric(wildcards).where,
        lower_is_better=lambda wildcards: get_selection_metric(
            wildcards
        ).lower_is_better,
        allow_unscored=lambda wildcards: _validation(wildcards)[
            "declaration"
        ].allow_unscored,
    script:
        "../scripts/select.py"

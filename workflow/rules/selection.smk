# Selection on the validation split (ARCHITECTURE.md): one job per experiment that tunes,
# over the validation scores of every candidate (the experiment's <name>_validate rule).
TUNED_EXPERIMENTS = [
    name for name, entry in EXPERIMENTS.items() if entry["validation_space"] is not None
]


def _validation(wildcards):
    return EXPERIMENTS[wildcards.experiment]


def get_validation_scores(wildcards):
    """scores.csv of every validation candidate of the experiment, in candidate order."""
    space = _validation(wildcards)["validation_space"]
    return point_files(f"{wildcards.experiment}/validation", "scores.csv", space)


def get_selection_keys(wildcards):
    """The sweep-point columns a choice is made for: the validation columns not tuned."""
    tuned = config[wildcards.experiment].get("tune", {})
    entry = _validation(wildcards)
    columns = entry["validation_space"].dataframe.columns
    return entry["declaration"].table_columns([c for c in columns if c not in tuned])


def get_selection_metric(wildcards):
    declaration = _validation(wildcards)["declaration"]
    return declaration.metric(declaration.selection_metric_of(config[wildcards.experiment]))


rule select:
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
        lower_is_better=lambda wildcards: get_selection_metric(wildcards).lower_is_better,
    script:
        "../scripts/select.py"

# Input functions of the select job (selection.smk), over the validation candidates.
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
    """The columns a choice is made for: the validation columns not tuned, the inner axes."""
    tuned = config[wildcards.experiment].get("tune", {})
    entry = _validation(wildcards)
    columns = entry["validation_space"].dataframe.columns
    declaration = entry["declaration"]
    keys = [c for c in columns if c not in tuned]
    return declaration.table_columns(keys) + list(declaration.inner_axes)


def get_selection_metric(wildcards):
    declaration = _validation(wildcards)["declaration"]
    return declaration.metric(
        declaration.selection_metric_of(config[wildcards.experiment])
    )

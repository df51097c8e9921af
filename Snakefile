# psr-workbench: config -> Snakemake DAG -> psrcore -> results/ (ARCHITECTURE.md).
from pathlib import Path

from snakemake.utils import min_version, validate

min_version("9.20")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/resume.smk"
include: "workflow/rules/common.smk"
include: "workflow/rules/cluster.smk"


# every experiment is a plug-in: workflow/rules/<name>.smk registers its declaration
INFRASTRUCTURE = (
    "resume",
    "common",
    "cluster",
    "selection_common",
    "selection",
    "bench",
    "review_common",
    "review",
)
for _rules in sorted(Path(workflow.basedir, "workflow/rules").glob("*.smk")):
    if _rules.stem not in INFRASTRUCTURE:

        include: _rules


include: "workflow/rules/selection_common.smk"
include: "workflow/rules/selection.smk"
include: "workflow/rules/bench.smk"
include: "workflow/rules/review_common.smk"
include: "workflow/rules/review.smk"


rule all:
    """Every experiment's tables and figures, the benchmarks and the run index."""
    default_target: True
    input:
        [target for entry in EXPERIMENTS.values() for target in entry["targets"]],
        BENCH_TARGETS,
        review_targets(),


check_resource_keys(rule.name for rule in workflow.rules)

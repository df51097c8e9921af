"""Rule review_runs: the run index, one row per job of every sweep and benchmark."""

from psrcore.experiments.runs import missing_metrics, run_index
from psrcore.utils import atomic_path, load_json, log_to_file, save_json, write_table

log = log_to_file(snakemake.log[0])
build = load_json(snakemake.input.build)
index = run_index(snakemake.params.runs, build)
missing = missing_metrics(index, snakemake.params.runs)
if missing:
    raise ValueError(
        f"run index: {len(missing)} missing metrics (experiment, row, metric): {missing[:10]}"
    )
log.info("run index: %d jobs x %d columns", *index.shape)
write_table(index, snakemake.output.csv)
with atomic_path(snakemake.output.parquet) as tmp:
    index.to_parquet(tmp, index=False)
columns = {
    name: {"parameters": snakemake.params.parameters.get(name, []), "metrics": metrics}
    for name, metrics in snakemake.params.metrics.items()
}
save_json(snakemake.output.columns, {"experiments": columns, "build": build})

"""Rule arcube_fig5: posterior over objects and entropy after each action of one run."""

from psrcore.experiments.arcube import fig5_table
from psrcore.utils import limit_blas_threads, log_to_file, write_table

log = log_to_file(snakemake.log[0])
with limit_blas_threads(snakemake.threads):
    table = fig5_table(**snakemake.params.run, **snakemake.params.planner_params)
log.info("Fig. 5 run:\n%s", table.to_string())
write_table(table, snakemake.output.table, snakemake.output.table_md, float_format="%.3f")

"""Rule arcube_fig8: objects against average actions and planning time, beside the paper's."""

import pandas as pd

from psrcore.experiments.arcube import fig8_table, plot_scaling
from psrcore.utils import atomic_path, limit_blas_threads, log_to_file, write_table

log = log_to_file(snakemake.log[0])
summary = pd.read_csv(snakemake.input.summary)
table = fig8_table(summary)
log.info("Fig. 8:\n%s", table.to_string())
write_table(table, snakemake.output.table, snakemake.output.table_md)
with limit_blas_threads(snakemake.threads), atomic_path(snakemake.output.figure) as tmp:
    plot_scaling(summary, tmp)

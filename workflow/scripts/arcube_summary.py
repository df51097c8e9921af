"""Rule arcube_summary: gather every sweep point into the summary and tidy trial tables."""

import pandas as pd

from psrcore.experiments.arcube import summarise
from psrcore.utils import limit_blas_threads, log_to_file, write_table

log = log_to_file(snakemake.log[0])
with limit_blas_threads(snakemake.threads):
    trials = pd.concat([pd.read_csv(path) for path in snakemake.input.trials], ignore_index=True)
    summary = summarise(trials)
log.info("summary of %d trial rows:\n%s", len(trials), summary.to_string())
write_table(trials, snakemake.output.trials)
write_table(summary, snakemake.output.summary, snakemake.output.summary_md)

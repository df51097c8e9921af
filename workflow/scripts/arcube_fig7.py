"""Rule arcube_fig7: object entropy against actions for several trials."""

import pandas as pd

from psrcore.experiments.arcube import plot_entropy_traces
from psrcore.utils import atomic_path, limit_blas_threads, log_to_file

log = log_to_file(snakemake.log[0])
steps = pd.concat([pd.read_csv(path) for path in snakemake.input.steps], ignore_index=True)
log.info("plotting %d trials from %s", snakemake.params.trials, list(snakemake.input.steps))
with limit_blas_threads(snakemake.threads), atomic_path(snakemake.output.figure) as tmp:
    plot_entropy_traces(steps, snakemake.params.trials, tmp)

"""Rule wam_fig5ab_fig6: filtering / long-range MSE curves and the one-step comparison."""

import pandas as pd

from psrcore.experiments.declaration import SELECTED_VARIANT
from psrcore.experiments.wam_figures import plot_fig5ab_mse, plot_fig6_one_step
from psrcore.utils import atomic_path, limit_blas_threads, log_to_file

log = log_to_file(snakemake.log[0])
train_size, rank = snakemake.params.train_size, snakemake.params.rank
# the HSE-PSR at the figure rank (values chosen on validation) beside the baselines (rank 0)
# at the same training size
query = (
    f"train_size == {train_size} and (rank == {rank} or rank == 0)"
    f" and variant == '{SELECTED_VARIANT}'"
)
with limit_blas_threads(snakemake.threads):
    steps = pd.read_csv(snakemake.input.steps).query(query)
    summary = pd.read_csv(snakemake.input.summary).query(query)
    one_step = summary[summary["metric"] == "filtering_mse_mm2"]
    log.info("Fig. 6 (train_size %d, rank %d):\n%s", train_size, rank, one_step.to_string())
    with atomic_path(snakemake.output.fig5ab) as tmp:
        plot_fig5ab_mse(steps, tmp)
    with atomic_path(snakemake.output.fig6) as tmp:
        plot_fig6_one_step(one_step, tmp)

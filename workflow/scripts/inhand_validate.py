"""Rule inhand_validate: one candidate's filtering error on the validation sequences."""

from psrcore.data import load_trajectories
from psrcore.experiments.inhand import run_validation
from psrcore.selection import point_values
from psrcore.utils import limit_blas_threads, log_to_file, save_run_params, write_table

log = log_to_file(snakemake.log[0])
point = point_values(snakemake.params.point)
log.info("validation candidate %s", point)
with limit_blas_threads(snakemake.threads):
    trace = [t for path in snakemake.input.train for t in load_trajectories(path)]
    validation = [t for path in snakemake.input.validation for t in load_trajectories(path)]
    scores = run_validation(
        trace, validation, point, snakemake.params.model, snakemake.params.space
    )
write_table(scores, snakemake.output.scores)
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)

"""Rule wam_validate: one HSE-PSR candidate's one-step error on the validation chunks."""

from psrcore.experiments.wam import load_chunk, run_validation
from psrcore.selection import point_values
from psrcore.utils import (
    limit_blas_threads,
    log_to_file,
    save_run_params,
    write_table,
)

log = log_to_file(snakemake.log[0])
point = point_values(snakemake.params.point)
log.info("validation candidate %s", point)
with limit_blas_threads(snakemake.threads):
    train = [load_chunk(path)[0] for path in snakemake.input.train]
    validation = [load_chunk(path)[0] for path in snakemake.input.validation]
    scores = run_validation(
        train,
        validation,
        point,
        snakemake.params.model,
        snakemake.params.evaluation,
    )
log.info("validation scores:\n%s", scores.to_string())
write_table(scores, snakemake.output.scores)
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)

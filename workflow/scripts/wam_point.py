"""Rule wam_point: one method with its chosen values, filtering and predicting held-out chunks."""

from psrcore.experiments.wam import DECLARATION, load_chunk, run_point
from psrcore.selection import point_values, read_chosen
from psrcore.utils import (
    limit_blas_threads,
    log_to_file,
    save_run_params,
    write_table,
)

log = log_to_file(snakemake.log[0])
point = point_values(snakemake.params.point)
chosen = read_chosen(snakemake.input.selection, DECLARATION, point, snakemake.params.tune)
log.info("sweep point %s, chosen on validation %s", point, chosen)
with limit_blas_threads(snakemake.threads):
    train = [load_chunk(path)[0] for path in snakemake.input.train]
    tests = [load_chunk(path)[0] for path in snakemake.input.test]
    steps, metrics = run_point(
        train,
        tests,
        point,
        snakemake.params.model,
        snakemake.params.evaluation,
        chosen,
    )
write_table(steps, snakemake.output.steps)
write_table(metrics, snakemake.output.metrics)
save_run_params(snakemake.output.params, {**dict(snakemake.params.items()), "chosen": chosen},
                snakemake.threads)  # fmt: skip

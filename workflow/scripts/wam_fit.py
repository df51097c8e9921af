"""Rule wam_fit: one arm sweep point's method with its values chosen on validation, saved."""

import time

from psrcore.artifacts import save_model
from psrcore.experiments.wam import DECLARATION, fit_point, load_chunk
from psrcore.selection import point_values, read_chosen
from psrcore.utils import limit_blas_threads, log_to_file
from psrcore.utils.provenance import job_provenance

log = log_to_file(snakemake.log[0])
point = point_values(snakemake.params.point)
chosen = read_chosen(snakemake.input.selection, DECLARATION, point, snakemake.params.tune)
log.info("sweep point %s, chosen on validation %s", point, chosen)
with limit_blas_threads(snakemake.threads):
    train = [load_chunk(path)[0] for path in snakemake.input.train]
    start = time.perf_counter()
    fitted, params = fit_point(train, point, snakemake.params.model, chosen)
    seconds = time.perf_counter() - start
metadata = {
    "experiment": DECLARATION.name, "point": point, "chosen": chosen, "params": params,
    "fit_seconds": seconds, "training": {"files": list(snakemake.input.train),
                                         "frames": point["train_size"], "data_seed": point["seed"]},
    "provenance": job_provenance(),
}  # fmt: skip
save_model(snakemake.output.model, fitted, metadata)

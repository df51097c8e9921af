"""Rule inhand_fit: one in-hand sweep point's TPSR with its values chosen on validation, saved."""

import time

from psrcore.artifacts import save_model
from psrcore.data import load_trajectories
from psrcore.experiments.inhand import DECLARATION, fit_point_model
from psrcore.selection import point_values, read_chosen
from psrcore.utils import limit_blas_threads, log_to_file
from psrcore.utils.provenance import job_provenance

log = log_to_file(snakemake.log[0])
params = snakemake.params
point = point_values(params.point)
chosen = read_chosen(snakemake.input.selection, DECLARATION, point, params.tune)
log.info("sweep point %s, chosen on validation %s", point, chosen)
with limit_blas_threads(snakemake.threads):
    trace = [t for path in snakemake.input.train for t in load_trajectories(path)]
    start = time.perf_counter()
    fitted, model_params = fit_point_model(trace, point, params.model, params.space, chosen)
    seconds = time.perf_counter() - start
metadata = {
    "experiment": DECLARATION.name, "point": point, "chosen": chosen, "params": model_params,
    "fit_seconds": seconds, "training": {"files": list(snakemake.input.train),
                                         "windows": point["n_windows"], "data_seed": point["seed"]},
    "provenance": job_provenance(),
}  # fmt: skip
save_model(snakemake.output.model, fitted, metadata)

"""Rule srl_represent: one method's states of a data set, scored on the experiment's test split.

A method of paper 002 (:data:`psrcore.experiments.srl.METHODS`), or compare's fitted model
of a ``compare_<model>`` method (its own artifact of rule compare_fit).
"""

import numpy as np

from psrcore.artifacts import load_model
from psrcore.experiments.compare_worlds import load_split
from psrcore.experiments.srl import (
    CATALOGUE_PREFIX,
    psr_training,
    run_catalogue_point,
    run_point,
)
from psrcore.models import import_plugins
from psrcore.utils import limit_blas_threads, log_progress, log_to_file, save_npz, write_table
from psrcore.utils.provenance import save_run_params

log = log_to_file(snakemake.log[0])
wildcards, params = snakemake.wildcards, snakemake.params
data, seed, method = wildcards.data, int(wildcards.seed), wildcards.method
import_plugins(params.model_plugins)
# the experiment's selected, fitted PSR (its window sets every method's history)
psr, fit = load_model(snakemake.input.model)
log.info("%s PSR of %s, chosen on validation %s", data, fit["point"], fit["chosen"])
settings = (params.settings, psr, seed, params.k, params.n_neighbors, params.max_fit_samples)
progress = log_progress(f"srl {data} {method} stages")
with limit_blas_threads(snakemake.threads):
    train, test = (load_split(data, getattr(snakemake.input, split)) for split in ("train", "test"))
    train = psr_training(data, train, fit["point"], psr)  # every method fits on the PSR's data
    if method.startswith(CATALOGUE_PREFIX):
        model, compared = load_model(snakemake.input.compare_model[0])
        log.info("compare's %s fitted on %s, chosen %s", compared["method"],
                 compared["training"], compared["chosen"])  # fmt: skip
        scores, states = run_catalogue_point(data, method, model, train, test, *settings,
                                             progress, reason=compared["reason"])  # fmt: skip
    else:
        scores, states = run_point(data, train, test, *settings, progress, methods=[method])
write_table(scores, snakemake.output.scores)
save_npz(
    snakemake.output.states,
    {f"states_{method}": np.asarray(states[method], dtype=float)} if method in states else {},
    metadata={"methods": [method] if method in states else [], "seed": seed},
)
save_run_params(snakemake.output.params, {**dict(params.items()), "chosen": fit["chosen"]},
                snakemake.threads)  # fmt: skip

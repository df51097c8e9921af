"""Rule srl_represent: one data set's states by one method of paper 002, scored."""

import numpy as np

from psrcore.data import load_trajectories
from psrcore.experiments.srl import run_point
from psrcore.experiments.wam import load_chunk
from psrcore.utils import limit_blas_threads, log_progress, log_to_file, save_npz, write_table
from psrcore.utils.runs import save_run_params

log = log_to_file(snakemake.log[0])
wildcards, params = snakemake.wildcards, snakemake.params
data, seed, method = wildcards.data, int(wildcards.seed), wildcards.method
LOADERS = {
    "inhand": lambda path: load_trajectories(path),
    "wam": lambda path: [load_chunk(path)[0]],
}
with limit_blas_threads(snakemake.threads):
    episodes = [t for path in snakemake.input.train for t in LOADERS[data](path)]
    scores, states = run_point(
        data, episodes, params.settings, params.model, seed, params.eval_fraction, params.k,
        params.n_neighbors, params.max_fit_samples, log_progress(f"srl {data} {method} stages"),
        methods=[method],
    )  # fmt: skip
write_table(scores, snakemake.output.scores)
save_npz(
    snakemake.output.states,
    {f"states_{method}": np.asarray(states[method], dtype=float)},
    metadata={"methods": [method], "seed": seed},
)
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)

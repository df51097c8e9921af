"""Rule srl_point: one data set's PSR states and the baselines of paper 002, scored."""

import numpy as np

from psrcore.data import load_trajectories
from psrcore.experiments.srl import run_point
from psrcore.experiments.wam import load_chunk
from psrcore.utils import limit_blas_threads, log_progress, log_to_file, save_npz, write_table
from psrcore.utils.runs import save_run_params

log = log_to_file(snakemake.log[0])
data, seed = snakemake.wildcards.data, int(snakemake.wildcards.seed)
params = snakemake.params
LOADERS = {
    "inhand": lambda path: load_trajectories(path),
    "wam": lambda path: [load_chunk(path)[0]],
}
with limit_blas_threads(snakemake.threads):
    episodes = [t for path in snakemake.input.train for t in LOADERS[data](path)]
    scores, states = run_point(
        data, episodes, params.settings, params.model, seed, params.eval_fraction,
        params.k, params.n_neighbors, params.max_fit_samples, log_progress(f"srl {data} stages"),
    )  # fmt: skip
write_table(scores, snakemake.output.scores)
arrays = {f"states_{method}": np.asarray(s, dtype=float) for method, s in states.items()}
save_npz(snakemake.output.states, arrays, metadata={"methods": list(states), "seed": seed})
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)

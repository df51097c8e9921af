"""Rule srl_point: one data set's scores and states of every method (srl_represent), joined."""

import pandas as pd

from psrcore.experiments.srl import combine_methods
from psrcore.utils import load_npz, log_to_file, save_npz, write_table
from psrcore.utils.provenance import save_run_params

log = log_to_file(snakemake.log[0])
parts = []
for scores_path, states_path in zip(snakemake.input.scores, snakemake.input.states, strict=True):
    arrays, sidecar = load_npz(states_path)
    methods = sidecar["metadata"]["methods"]
    parts.append((pd.read_csv(scores_path), {m: arrays[f"states_{m}"] for m in methods}))
scores, states = combine_methods(parts)
log.info("%d score rows of %s", len(scores), ", ".join(states))
write_table(scores, snakemake.output.scores)
arrays = {f"states_{method}": s for method, s in states.items()}
seed = int(snakemake.wildcards.seed)
save_npz(snakemake.output.states, arrays, metadata={"methods": list(states), "seed": seed})
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)

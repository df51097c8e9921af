"""Rule srl_point: one data set's PSR states and the baselines of paper 002, scored."""

import numpy as np

from psrcore.data import load_trajectories
from psrcore.experiments.srl import (
    aligned_states,
    history_inputs,
    learned_representations,
    score_rows,
    split_episodes,
)
from psrcore.experiments.wam import load_chunk
from psrcore.hsepsr import HSEPSR
from psrcore.tpsr import TPSR
from psrcore.utils import limit_blas_threads, log_to_file, save_npz, write_table
from psrcore.utils.runs import save_run_params

log = log_to_file(snakemake.log[0])
data, seed = snakemake.wildcards.data, int(snakemake.wildcards.seed)
settings = snakemake.params.settings


def inhand_filter(fit):
    """The TPSR filter of paper 000 fitted on ``fit``, its window m and the action count."""
    model_params = {
        **snakemake.params.inhand_model,
        "features": settings["features"],
        "rank": settings["n_components"],
        "random_state": seed,
    }
    model = TPSR(**model_params).fit(fit)
    window = model_params["window"]
    return (lambda t: model.filter(t, on_invalid="restart")), window, 6


def wam_filter(fit):
    """The HSE-PSR filter of paper 001 fitted on ``fit``; histories of one frame."""
    model = HSEPSR(rank=settings["rank"], random_state=seed, **snakemake.params.wam_model)
    return model.fit(fit).filter, 1, None


LOADERS = {
    "inhand": lambda paths: [t for path in paths for t in load_trajectories(path)],
    "wam": lambda paths: [load_chunk(path)[0] for path in paths],
}
with limit_blas_threads(snakemake.threads):
    episodes = LOADERS[data](snakemake.input.train)
    fit, evaluate = split_episodes(episodes, snakemake.params.eval_fraction)
    log.info("%s: %d episodes to fit on, %d to score on", data, len(fit), len(evaluate))
    filter_states, window, n_actions = {"inhand": inhand_filter, "wam": wam_filter}[data](fit)
    psr = tuple(aligned_states(filter_states, part, window) for part in (fit, evaluate))
    fit_inputs, eval_inputs = (history_inputs(p, window, n_actions) for p in (fit, evaluate))
    states = learned_representations(
        fit_inputs,
        eval_inputs,
        settings["n_components"],
        seed,
        psr_states=psr,
        max_fit_samples=snakemake.params.max_fit_samples,
    )
    scores = score_rows(
        states, eval_inputs.ground_truth, snakemake.params.k, snakemake.params.n_neighbors, seed
    )
log.info("scores:\n%s", scores)
scores.insert(0, "experiment", "srl")
scores.insert(2, "data", data)
scores.insert(3, "seed", seed)
write_table(scores, snakemake.output.scores)
arrays = {f"states_{method}": np.asarray(s, dtype=float) for method, s in states.items()}
save_npz(snakemake.output.states, arrays, metadata={"methods": list(states), "seed": seed})
save_run_params(snakemake.output.params, snakemake.params, snakemake.threads)

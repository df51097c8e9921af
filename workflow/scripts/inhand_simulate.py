"""Rule inhand_simulate: episodes of random actions in the Drake in-hand world, one split file.

A diverged simulation is logged with its seed and step and never saved: the
file is simulated again from the next attempt's seed (at most three attempts).
"""

from envs_drake.inhand import InHandParams, SimulationDiverged, params_metadata, simulate_episodes
from psrcore.data import save_trajectories
from psrcore.utils import limit_blas_threads, log_progress, log_to_file
from psrcore.utils.retry import first_successful_seed

log = log_to_file(snakemake.log[0])
params = snakemake.params
progress = log_progress("pushes")


def simulate(seed):
    world = InHandParams(seed=seed, **params.world)
    return simulate_episodes(world, params.n_episodes, params.n_actions, progress=progress)


with limit_blas_threads(snakemake.threads):
    episodes, seed, attempt = first_successful_seed(
        simulate, params.seed, SimulationDiverged, log=log
    )
world = params_metadata(InHandParams(seed=seed, **params.world))
metadata = {"seed": seed, "attempt": attempt, "params": world}
save_trajectories(snakemake.output.trace, episodes, metadata=metadata)

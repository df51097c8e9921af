"""Rule compare_simulate: one split of a classic POMDP domain under the uniform random policy."""

from psrcore.data import save_trajectories
from psrcore.domains.pomdp_file import load_domain
from psrcore.utils import log_to_file, make_rng

log = log_to_file(snakemake.log[0])
params = snakemake.params
domain = load_domain(params.domain)
trajectory = domain.sample(params.n_steps, make_rng(params.seed, params.stream))
log.info("%s: %d steps, %d states", params.domain, len(trajectory), domain.n_states)
metadata = {"domain": params.domain, "seed": params.seed, "stream": params.stream}
save_trajectories(snakemake.output.data, [trajectory], metadata=metadata)

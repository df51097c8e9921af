"""Rule inhand_fig2c: indicative feature vectors over training steps, RBF vs string kernel."""

from psrcore.data import load_trajectories
from psrcore.experiments.inhand import feature_vectors
from psrcore.experiments.inhand_figures import plot_feature_vectors
from psrcore.utils import atomic_path, limit_blas_threads, log_to_file

log = log_to_file(snakemake.log[0])
params = snakemake.params
with limit_blas_threads(snakemake.threads):
    trace = [t for path in snakemake.input.train for t in load_trajectories(path)]
    features = feature_vectors(trace, params.model, params.n_windows, params.rank, params.seed)
    with atomic_path(snakemake.output.figure) as tmp:
        plot_feature_vectors(features, tmp)

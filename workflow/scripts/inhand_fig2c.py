"""Rule inhand_fig2c: indicative feature vectors over training steps, RBF vs string kernel."""

from psrcore.data import load_trajectories
from psrcore.experiments.inhand import training_prefix
from psrcore.experiments.inhand_figures import plot_feature_vectors
from psrcore.tpsr import TPSR
from psrcore.utils import atomic_path, limit_blas_threads, log_to_file

log = log_to_file(snakemake.log[0])
params = snakemake.params
with limit_blas_threads(snakemake.threads):
    trace = [t for path in snakemake.input.train for t in load_trajectories(path)]
    train = training_prefix(trace, params.n_windows, params.model["window"])
    features = {}
    for kind in ("rbf", "string"):
        model = TPSR(**params.model, features=kind, rank=params.rank, random_state=params.seed)
        features[kind] = model.fit(train).window_features(train)[0]
        log.info("%s: %d windows x %d features", kind, *features[kind].shape)
    with atomic_path(snakemake.output.figure) as tmp:
        plot_feature_vectors(features, tmp)

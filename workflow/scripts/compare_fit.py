"""Rule compare_fit: one compare cell's models of one training size with the values chosen on
validation, one per seed, each saved."""

from psrcore.artifacts import save_model
from psrcore.exceptions import SelectionError
from psrcore.experiments.compare import DECLARATION, fit_key
from psrcore.experiments.compare_worlds import load_world
from psrcore.models import import_plugins
from psrcore.selection import point_values, read_chosen
from psrcore.utils import limit_blas_threads, log_to_file
from psrcore.utils.provenance import job_provenance

log = log_to_file(snakemake.log[0])
params = snakemake.params
point = point_values(params.point)
train_size = int(snakemake.wildcards.train_size)
import_plugins(params.model_plugins)
try:
    chosen = read_chosen(
        snakemake.input.selection, DECLARATION, {**point, "train_size": train_size}, params.tune
    )
except SelectionError:  # every candidate failed on validation: the artifacts say so
    chosen = None
log.info("cell %s, train_size=%d, chosen on validation %s", point, train_size, chosen)
train = list(snakemake.input.train)
provenance = job_provenance()
with limit_blas_threads(snakemake.threads):
    world = load_world(point["world"], params.kind, {"train": train}, params.settings, params.seeds)
    for index, (seed, path) in enumerate(zip(params.seeds, snakemake.output.models, strict=True)):
        model, metadata = fit_key(world, point, params.settings["model"], chosen, seed, train_size)
        log.info("seed %d fitted in %.2f s %s", seed, metadata["fit_seconds"], metadata["reason"])
        # a classic domain's seed trains on its own sample; a Drake world's on its own draw of
        # the experiment's pool (World.training)
        files = [train[index]] if params.kind == "pomdp" else train
        training = {"files": files, "steps": train_size}
        save_model(path, model, {**metadata, "training": training, "provenance": provenance})

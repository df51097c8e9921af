"""Rule compare_figures: heatmap of normalised errors and learning curves per world."""

import pandas as pd

from psrcore.experiments.compare_figures import plot_heatmap, plot_learning_curves
from psrcore.utils import log_to_file

log = log_to_file(snakemake.log[0])
summary = pd.read_csv(snakemake.input.summary)
models, worlds = snakemake.params.models, snakemake.params.worlds
plot_heatmap(summary, models, worlds, snakemake.output.heatmap)
plot_learning_curves(summary, models, worlds, snakemake.output.curves)
log.info("figures of %d models on %d worlds", len(models), len(worlds))

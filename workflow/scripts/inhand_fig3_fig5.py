"""Rule inhand_fig3_fig5: B-space projections (Fig. 3) and value functions per goal (Fig. 5)."""

from psrcore.experiments.inhand import PAPER_GOALS, shown_features
from psrcore.experiments.inhand_figures import plot_belief_spaces, plot_value_functions
from psrcore.planning.embedded import BeliefSpace
from psrcore.utils import atomic_path, limit_blas_threads, log_to_file

log = log_to_file(snakemake.log[0])
with limit_blas_threads(snakemake.threads):
    spaces = {
        kind: BeliefSpace.load(path)
        for kind, path in zip(snakemake.params.features, snakemake.input.spaces, strict=True)
    }
    log.info("embedded states: %s", {kind: len(s.states_) for kind, s in spaces.items()})
    with atomic_path(snakemake.output.fig3) as tmp:
        plot_belief_spaces(spaces, tmp)
    shown = shown_features(spaces)
    with atomic_path(snakemake.output.fig5) as tmp:
        plot_value_functions(spaces[shown], PAPER_GOALS, tmp)

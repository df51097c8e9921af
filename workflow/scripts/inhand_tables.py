"""Rule inhand_tables: tidy filtering and goal tables with mean and 95% CI over seeds."""

import pandas as pd

from psrcore.experiments.inhand import summarise_filtering, summarise_goals
from psrcore.utils import limit_blas_threads, log_to_file, write_table

log = log_to_file(snakemake.log[0])
with limit_blas_threads(snakemake.threads):
    filtering = pd.concat([pd.read_csv(p) for p in snakemake.input.filtering], ignore_index=True)
    goals = pd.concat([pd.read_csv(p) for p in snakemake.input.goals], ignore_index=True)
    filtering_summary = summarise_filtering(filtering)
    goals_summary = summarise_goals(goals, snakemake.params.max_steps)
log.info("filtering:\n%s\ngoals:\n%s", filtering_summary, goals_summary)
write_table(filtering, snakemake.output.filtering)
write_table(goals, snakemake.output.goals)
write_table(filtering_summary, snakemake.output.filtering_summary, snakemake.output.filtering_md)
write_table(goals_summary, snakemake.output.goals_summary, snakemake.output.goals_md)

"""Rule inhand_plan_select: the plan settings with the most goals in validation closed loops."""

import pandas as pd

from psrcore.experiments.inhand import plan_selection
from psrcore.utils import log_to_file, write_table

log = log_to_file(snakemake.log[0])
tuned = snakemake.params.tuned
scores = [pd.read_csv(path, dtype={name: str for name in tuned}) for path in snakemake.input]
table = plan_selection(scores, tuned)
log.info("plan selection by validation closed loops:\n%s", table.to_string())
write_table(table, snakemake.output.selection, snakemake.output.selection_md)

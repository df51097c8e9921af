"""Rule select: per sweep point, the candidate with the best validation score."""

import pandas as pd

from psrcore.selection import selection_table
from psrcore.utils import log_to_file, write_table

log = log_to_file(snakemake.log[0])
params = snakemake.params
scores = [pd.read_csv(path, dtype={name: str for name in params.tuned}) for path in snakemake.input]
table = selection_table(
    scores, params.point_columns, params.tuned, params.metric, params.lower_is_better,
    params.where, params.allow_unscored,
)  # fmt: skip
log.info("selection by validation %s:\n%s", params.metric, table[table["chosen"]].to_string())
write_table(table, snakemake.output.selection, snakemake.output.selection_md)

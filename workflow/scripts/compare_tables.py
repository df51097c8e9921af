"""Rule compare_tables: the tidy matrix (compare.csv) and its summary over seeds."""

import pandas as pd

from psrcore.experiments.compare import reason_rows, summarise
from psrcore.utils import log_to_file, write_table

log = log_to_file(snakemake.log[0])
scores = [pd.read_csv(p).rename(columns={"method": "model"}) for p in snakemake.input.scores]
skipped = reason_rows(snakemake.params.skipped, snakemake.params.seeds)
table = pd.concat([*scores, skipped], ignore_index=True)
summary = summarise(table)
log.info("normalised errors:\n%s", summary[summary["metric"] == "normalised_error"].to_string())
write_table(table, snakemake.output.table)
write_table(summary, snakemake.output.summary, snakemake.output.summary_md)

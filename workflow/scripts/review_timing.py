"""Rule review_timing: the run's timing table from every job's Snakemake benchmark file."""

from pathlib import Path

import pandas as pd

from psrcore.experiments.timing import benchmark_jobs, rule_timing, run_timing
from psrcore.utils import log_to_file, write_table

log = log_to_file(snakemake.log[0])
jobs = benchmark_jobs(snakemake.params.benchmarks, rules=snakemake.params.rules)
# the jobs without a benchmark (tables, figures) after the last benchmarked one end here
last_output = max(Path(path).stat().st_mtime for path in snakemake.input.targets)
run = run_timing(jobs, snakemake.params.cores, last_output)
table = rule_timing(jobs)
log.info("run: %s\nper rule:\n%s", run, table.to_string())
write_table(table, snakemake.output.table, snakemake.output.table_md)
write_table(pd.DataFrame([run]), snakemake.output.total, snakemake.output.total_md)

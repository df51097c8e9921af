"""Rule review_timing: the run's timing table from every job's Snakemake benchmark file, and
the same jobs replayed on other core counts from the run's DAG (run_schedule)."""

from pathlib import Path

import pandas as pd
from snakemake.api import SnakemakeApi
from snakemake.settings.types import ConfigSettings, DAGSettings, OutputSettings, ResourceSettings

from psrcore.experiments.timing import (
    benchmark_jobs,
    read_benchmark_file,
    rule_timing,
    run_schedule,
    run_timing,
)
from psrcore.utils import log_to_file, write_table

log = log_to_file(snakemake.log[0])


def dag_jobs(params):
    """Every job of this run's DAG (the whole of rule all, forced), in a topological order:
    its wall seconds from its benchmark file (0 without one), threads and dependencies."""
    with SnakemakeApi(OutputSettings(quiet={"all"})) as api:
        workflow_api = api.workflow(
            resource_settings=ResourceSettings(cores=params.cores),
            config_settings=ConfigSettings(
                configfiles=[Path(f).absolute() for f in params.configfiles], config=params.config
            ),
            snakefile=Path(params.snakefile),
        )
        workflow_api.dag(DAGSettings(forceall=True))
        workflow = workflow_api._workflow  # the API offers no job list: its DAG's
        workflow._prepare_dag(forceall=True, ignore_incomplete=True, lock_warn_only=True)
        workflow._build_dag()
        dag = workflow.dag
        order = [job for level in dag.toposorted() for job in level]
        index = {job: i for i, job in enumerate(order)}
        files = [Path(str(job.benchmark)) if job.benchmark else None for job in order]
        seconds = [
            float(read_benchmark_file(f)["wall_s"].iloc[-1]) if f and f.is_file() else 0.0
            for f in files
        ]
        dependencies = [[index[dep] for dep in dag.dependencies[job]] for job in order]
        return seconds, dependencies, [job.threads for job in order]


jobs = benchmark_jobs(snakemake.params.benchmarks, rules=snakemake.params.rules)
# the jobs without a benchmark (tables, figures) after the last benchmarked one end here
last_output = max(Path(path).stat().st_mtime for path in snakemake.input.targets)
run = run_timing(jobs, snakemake.params.cores, last_output)
table = rule_timing(jobs)
log.info("run: %s\nper rule:\n%s", run, table.to_string())
write_table(table, snakemake.output.table, snakemake.output.table_md)
write_table(pd.DataFrame([run]), snakemake.output.total, snakemake.output.total_md)
seconds, dependencies, threads = dag_jobs(snakemake.params)
schedule = run_schedule(seconds, dependencies, threads, run["wall_s"])
log.info("schedule of %d jobs (%d timed):\n%s", len(seconds), sum(s > 0 for s in seconds),
         schedule.to_string())  # fmt: skip
write_table(schedule, snakemake.output.schedule, snakemake.output.schedule_md)

"""Rules bench_*: one benchmark (benchmarks/<name>.py) in the interpreter that runs Snakemake.

A ``script:`` job runs with Snakemake's own Python (or the rule's conda environment), so the
benchmark finds psrcore and envs_drake without the venv on PATH; its command-line options come
from ``params.options`` (flag -> value, or a list of values: an empty one leaves the flag out);
its printed summary goes into the job log and the provenance of its code into its JSON (read
by the run index).
"""

import contextlib
import runpy
import sys

from psrcore.utils import load_json, log_to_file, save_json
from psrcore.utils.runs import job_provenance

log = log_to_file(snakemake.log[0])
options = []
for flag, value in snakemake.params.options.items():  # a list: the flag and each item, if any
    values = value if isinstance(value, (list, tuple)) else [value]
    options += [flag, *map(str, values)] if values else []
sys.argv = [snakemake.params.benchmark, *options, "--output", snakemake.output[0]]
log.info("python %s", " ".join(sys.argv))
with open(snakemake.log[0], "a") as stream, contextlib.redirect_stdout(stream):
    runpy.run_path(snakemake.params.benchmark, run_name="__main__")
# what the run index reads as this job's provenance (the benchmark imported the code by now)
save_json(snakemake.output[0], {**load_json(snakemake.output[0]), "provenance": job_provenance()})

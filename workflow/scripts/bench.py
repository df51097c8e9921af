"""Rules bench_*: one benchmark (benchmarks/<name>.py) in the interpreter that runs Snakemake.

A ``script:`` job runs with Snakemake's own Python (or the rule's conda environment), so the
benchmark finds psrcore and envs_drake without the venv on PATH; its command-line options come
from ``params.options`` (flag -> value) and its printed summary goes into the job log.
"""

import contextlib
import runpy
import sys

from psrcore.utils import log_to_file

log = log_to_file(snakemake.log[0])
options = [str(item) for flag, value in snakemake.params.options.items() for item in (flag, value)]
sys.argv = [snakemake.params.benchmark, *options, "--output", snakemake.output[0]]
log.info("python %s", " ".join(sys.argv))
with open(snakemake.log[0], "a") as stream, contextlib.redirect_stdout(stream):
    runpy.run_path(snakemake.params.benchmark, run_name="__main__")

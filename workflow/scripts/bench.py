"""Rules bench_*: one benchmark (benchmarks/<name>.py) in the interpreter that runs Snakemake.

A ``script:`` job runs with Snakemake's own Python (or the rule's conda environment), so the
benchmark finds psrcore and envs_drake without the venv on PATH. ``params.benchmark`` names the
module, found in the benchmarks/ folder beside workflow/ (from this script's own place); its
``run`` gets ``params.options`` as keyword arguments. Its printed summary goes into the job log
and the provenance of its code into its JSON (read by the run index).
"""

import contextlib
import importlib.util
from pathlib import Path

from psrcore.utils import load_json, log_to_file, save_json
from psrcore.utils.provenance import job_provenance

log = log_to_file(snakemake.log[0])
name, options = snakemake.params.benchmark, dict(snakemake.params.options)
path = Path(snakemake.scriptdir).resolve().parents[1] / "benchmarks" / f"{name}.py"
spec = importlib.util.spec_from_file_location(name, path)
benchmark = importlib.util.module_from_spec(spec)
spec.loader.exec_module(benchmark)
arguments = {"output": snakemake.output[0], **options}
log.info("%s.run(%s)", name, ", ".join(f"{key}={value!r}" for key, value in arguments.items()))
with open(snakemake.log[0], "a") as stream, contextlib.redirect_stdout(stream):
    benchmark.run(**arguments)
# what the run index reads as this job's provenance (the benchmark imported the code by now)
save_json(snakemake.output[0], {**load_json(snakemake.output[0]), "provenance": job_provenance()})

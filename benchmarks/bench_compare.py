"""Benchmark of the comparison matrix (issue 15): wall time of the paper-scale matrix on 2 cores.

Reruns every job of the matrix (``compare_simulate``, ``compare_validate``, ``select``,
``compare_point``, tables and figures) with ``snakemake compare --cores N --forcerun ...``
in the repository, on the Drake worlds' data that the in-hand and arm experiments already
recorded (their simulation is their experiments' cost, not the matrix's; they are built
first if missing, outside the timed run). Target: <= 20 minutes on 2 cores at paper scale.
The per-rule job seconds come from the jobs' Snakemake ``benchmark:`` files. The summary
(``seconds``, ``target_seconds``, ``meets_target``) is the matrix's wall time beside the target.

Usage: ``run(output, configfile=[...], cores=...)``, or
python benchmarks/bench_compare.py --configfile config/paper.yaml --cores 2 \
    --output results/bench/compare_paper.json
"""

import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from psrcore.utils import save_json
from psrcore.utils.cli import call_from_command_line

TARGET_SECONDS = 20 * 60
RULES = ("compare_simulate", "compare_validate", "compare_point")
DRAKE_RULES = ("inhand_simulate", "wam_simulate")


def snakemake(*args):
    command = [sys.executable, "-m", "snakemake", *args]
    subprocess.run(command, check=True)


def rule_seconds(root, rule):
    """Jobs and summed wall seconds of ``rule`` from its Snakemake benchmark files."""
    files = sorted((root / "results" / "benchmarks" / rule).rglob("*.tsv"))
    if not files:
        return {"jobs": 0, "wall_s": 0.0, "max_wall_s": 0.0}
    seconds = pd.concat([pd.read_csv(f, sep="\t") for f in files])["s"]
    return {"jobs": len(files), "wall_s": float(seconds.sum()), "max_wall_s": float(seconds.max())}


def run(output, *, configfile=("config/paper.yaml",), cores=2):
    """Time the rerun of the whole comparison matrix in this folder; write the JSON to ``output``.

    Parameters
    ----------
    output : str or Path
        JSON file to write.
    configfile : sequence of str
        Config files of the runs, as ``snakemake --configfile`` takes them.
    cores : int
        Cores of the runs.

    Returns
    -------
    dict
        What was written: the summary, the wall time, its target and per rule its jobs' seconds.
    """
    config = ["--configfile", *configfile]
    # the Drake worlds' splits the matrix reads, untimed
    snakemake("compare", "--cores", str(cores), *config, "--until", *DRAKE_RULES)
    start = time.perf_counter()
    snakemake("compare", "--cores", str(cores), *config, "--forcerun", *RULES)
    wall = time.perf_counter() - start
    root = Path.cwd()
    result = {
        "seconds": wall,
        "target_seconds": TARGET_SECONDS,
        "meets_target": wall <= TARGET_SECONDS,
        "configfile": list(configfile),
        "cores": cores,
        "wall_s": wall,
        "target_s": TARGET_SECONDS,
        "rules": {rule: rule_seconds(root, rule) for rule in RULES},
    }
    save_json(output, result)
    print(f"matrix: {wall / 60:.1f} min on {cores} cores (target <= 20 min)")
    return result


def main(argv=None):
    """The command line: each option of :func:`run` as a flag (left out: its default)."""
    call_from_command_line(run, argv, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()

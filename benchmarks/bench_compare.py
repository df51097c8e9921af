"""Benchmark of the comparison matrix (issue 15): wall time of the paper-scale matrix on 2 cores.

Reruns every job of the matrix (``compare_simulate``, ``compare_validate``, ``select``,
``compare_point``, tables and figures) with ``snakemake compare --cores N --forcerun ...``
in the repository, on the Drake worlds' data that the in-hand and arm experiments already
recorded (their simulation is their experiments' cost, not the matrix's; they are built
first if missing, outside the timed run). Target: <= 20 minutes on 2 cores at paper scale.
The per-rule job seconds come from the jobs' Snakemake ``benchmark:`` files.

Usage: python benchmarks/bench_compare.py --configfile config/paper.yaml --cores 2 \
    --output results/bench/compare_paper.json
"""

import argparse
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from psrcore.utils import save_json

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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configfile", nargs="+", default=["config/paper.yaml"])
    parser.add_argument("--cores", type=int, default=2)
    parser.add_argument("--output", required=True, help="JSON file to write")
    args = parser.parse_args()
    config = ["--configfile", *args.configfile]
    # the Drake worlds' splits the matrix reads, untimed
    snakemake("compare", "--cores", str(args.cores), *config, "--until", *DRAKE_RULES)
    start = time.perf_counter()
    snakemake("compare", "--cores", str(args.cores), *config, "--forcerun", *RULES)
    wall = time.perf_counter() - start
    root = Path.cwd()
    result = {
        "configfile": args.configfile,
        "cores": args.cores,
        "wall_s": wall,
        "target_s": TARGET_SECONDS,
        "meets_target": wall <= TARGET_SECONDS,
        "rules": {rule: rule_seconds(root, rule) for rule in RULES},
    }
    save_json(args.output, result)
    print(f"matrix: {wall / 60:.1f} min on {args.cores} cores (target <= 20 min)")


if __name__ == "__main__":
    main()

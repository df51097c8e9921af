"""The tiny config and the helpers that run the Snakemake workflow in a temporary directory."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import yaml

REPO = Path(__file__).resolve().parents[1]
# the tiny config (what the catalog's linting and a user's `--configfile` read too)
TINY = yaml.safe_load((REPO / ".test" / "config" / "config.yaml").read_text())


def tiny_with(path, value):
    """A copy of the tiny config with the key at ``path`` (a list of keys) set to ``value``."""
    config = yaml.safe_load(yaml.safe_dump(TINY))
    *parents, last = path
    node = config
    for key in parents:
        node = node[key]
    node[last] = value
    return config


# columns and metrics that measure time or memory, which differ between any two runs
TIMING = {
    "wall_s",
    "max_rss_mb",
    "cpu_s",
    "planning_time_per_trial_s",
    "seconds",
    "fit_seconds",
    "ms_per_step",
}


def make_workdir(root, config):
    """A copy of the workflow (workflow/ with its Snakefile, benchmarks/) with ``config``."""
    root.mkdir(parents=True)
    for folder in ("workflow", "benchmarks"):
        shutil.copytree(REPO / folder, root / folder)
    (root / "envs_drake").mkdir()  # the Drake rules' conda file (the package is installed)
    shutil.copy(REPO / "envs_drake" / "environment.yaml", root / "envs_drake")
    (root / "config").mkdir()
    (root / "config" / "config.yaml").write_text(yaml.safe_dump(config))
    return root


def run_snakemake(workdir, *args, timeout=1800, env=None):
    """``python -m snakemake *args`` in ``workdir`` with this interpreter's bin on PATH.

    ``env`` adds variables (e.g. ``PYTHONPATH`` for a plug-in's module) to the environment.
    """
    path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"
    env = {**os.environ, "PATH": path, **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "snakemake", *args],
        cwd=workdir,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def comparable_table(table):
    """The table without what measures time or memory (differs between any two runs)."""
    if "metric" in table:  # tidy tables: metrics that are timings (compare's fit_seconds, ...)
        table = table[~table["metric"].isin(["planning_time_s", *TIMING])]
    if "experiment" in table:
        table = table[table["experiment"] != "bench"]
    timed = [c for c in table.columns if c in TIMING or "time" in c or c == "meets_target"]
    # the commit and dirty flag describe the checkout, which may move between two test runs
    timed += [c for c in ("git_commit", "git_dirty") if c in table.columns]
    return table.drop(columns=timed).reset_index(drop=True)


def comparable_tables(workdir):
    """Every table but those of time: the benchmarks' run index and the run timing."""
    tables = sorted((workdir / "results" / "tables").glob("*.csv"))
    timed = {"bench_runs.csv", "run_timing.csv", "run_timing_total.csv"}
    return {p.name: comparable_table(pd.read_csv(p)) for p in tables if p.name not in timed}

"""The timing of a workflow run from its Snakemake ``benchmark:`` files.

Snakemake writes one TSV per job that declares ``benchmark:`` (one row per repeat; columns
``s`` wall seconds, ``max_rss`` peak resident memory in MB, ``cpu_time`` CPU seconds of the
job's process tree, ``NA`` where the job ended before the first sample). By the convention
of this workflow (``workflow/rules/review_common.smk`` checks it) a job's file is
``<folder>/<rule>.tsv`` or ``<folder>/<rule>/<wildcards...>.tsv``, so its path names its
rule. :func:`benchmark_jobs` reads every file into one row per job, :func:`rule_timing`
sums them per rule and :func:`run_timing` gives the run's wall time. :func:`list_schedule`
replays the same jobs on other core counts from the DAG (:func:`run_schedule`).

The files hold no clock time; a job's end is its file's modification time (Snakemake writes
the file when the job ends) and its start that end less its wall seconds.
"""

import heapq
from pathlib import Path

import numpy as np
import pandas as pd

from psrcore.exceptions import BenchmarkFileError

# Snakemake's column -> ours
BENCHMARK_COLUMNS = {"s": "wall_s", "cpu_time": "cpu_s", "max_rss": "max_rss_mb"}
JOB_COLUMNS = ["rule", "path", "wall_s", "cpu_s", "max_rss_mb", "start", "end"]
RULE_COLUMNS = ["rule", "jobs", "wall_s", "max_wall_s", "cpu_s", "max_rss_mb", "job_time_share"]


def read_benchmark_file(path):
    """The rows of one Snakemake benchmark TSV, as ``wall_s``, ``cpu_s``, ``max_rss_mb``.

    Parameters
    ----------
    path : str or Path
        A TSV written by Snakemake's ``benchmark:`` directive.

    Returns
    -------
    pandas.DataFrame
        One row per repeat of the job; ``cpu_s`` and ``max_rss_mb`` are NaN where Snakemake
        wrote ``NA`` (a job that ended before its first resource sample).

    Raises
    ------
    BenchmarkFileError
        The file has no data row, lacks one of the columns ``s``, ``max_rss``, ``cpu_time``,
        or its ``s`` is not a number >= 0. The message names the file and the column.
    """
    try:
        table = pd.read_csv(path, sep="\t", na_values=["NA", "-"])
    except pd.errors.EmptyDataError:
        raise BenchmarkFileError(f"benchmark file {path}: empty (no header, no rows)") from None
    for column in BENCHMARK_COLUMNS:
        if column not in table.columns:
            raise BenchmarkFileError(
                f"benchmark file {path}: no column {column!r}; expected the columns"
                f" {sorted(BENCHMARK_COLUMNS)} of a Snakemake benchmark, got {list(table.columns)}"
            )
    if table.empty:
        raise BenchmarkFileError(f"benchmark file {path}: header only, no row")
    values = table[list(BENCHMARK_COLUMNS)].apply(pd.to_numeric, errors="coerce")
    wall = values["s"]
    if wall.isna().any() or (wall < 0).any():
        bad = table["s"][wall.isna() | (wall < 0)].iloc[0]
        raise BenchmarkFileError(
            f"benchmark file {path}: column 's' = {bad}, expected wall seconds >= 0"
        )
    return values.rename(columns=BENCHMARK_COLUMNS)


def rule_of(path, folder):
    """The rule of a benchmark file ``folder/<rule>.tsv`` or ``folder/<rule>/...``."""
    parts = Path(path).relative_to(folder).parts
    return Path(parts[0]).stem if len(parts) == 1 else parts[0]


def benchmark_jobs(folder, rules=None):
    """One row per job: every ``*.tsv`` under ``folder`` (recursively).

    Parameters
    ----------
    folder : str or Path
        The run's benchmark folder (``results/benchmarks``).
    rules : collection of str, optional
        The rules of the workflow; files of other rules (left by a renamed or removed rule)
        are left out. Default: every file.

    Returns
    -------
    pandas.DataFrame
        Columns ``rule``, ``path`` (relative to ``folder``), ``wall_s`` and ``cpu_s`` (summed
        over the file's repeats; ``cpu_s`` NaN if any repeat has none), ``max_rss_mb``
        (the largest), ``start`` and ``end`` (POSIX seconds: ``end`` is the file's
        modification time, ``start`` = ``end - wall_s``), sorted by ``path``.
    """
    folder = Path(folder)
    rows = []
    for path in sorted(folder.rglob("*.tsv")):
        rule = rule_of(path, folder)
        if rules is not None and rule not in rules:
            continue
        records = read_benchmark_file(path)
        end = path.stat().st_mtime
        wall = float(records["wall_s"].sum())
        rows.append(
            {
                "rule": rule,
                "path": path.relative_to(folder).as_posix(),
                "wall_s": wall,
                "cpu_s": records["cpu_s"].sum(min_count=len(records)),
                "max_rss_mb": records["max_rss_mb"].max(),
                "start": end - wall,
                "end": end,
            }
        )
    return pd.DataFrame(rows, columns=JOB_COLUMNS)


def rule_timing(jobs):
    """Per rule: jobs, wall seconds total and max, CPU seconds, peak memory, share of job time.

    Parameters
    ----------
    jobs : pandas.DataFrame
        :func:`benchmark_jobs`.

    Returns
    -------
    pandas.DataFrame
        Columns ``rule``, ``jobs``, ``wall_s`` (sum over the rule's jobs), ``max_wall_s``
        (its longest job), ``cpu_s`` (sum, a job without a CPU sample counting 0; NaN if no
        job of the rule has one), ``max_rss_mb``
        (the largest peak), ``job_time_share`` (``wall_s`` over every job's ``wall_s``),
        longest ``wall_s`` first (ties by rule name).
    """
    table = (
        jobs.groupby("rule")
        .agg(
            jobs=("path", "size"),
            wall_s=("wall_s", "sum"),
            max_wall_s=("wall_s", "max"),
            cpu_s=("cpu_s", lambda cpu: cpu.sum(min_count=1)),
            max_rss_mb=("max_rss_mb", "max"),
        )
        .reset_index()
    )
    total = table["wall_s"].sum()
    table["job_time_share"] = table["wall_s"] / total if total > 0 else float("nan")
    table = table.sort_values(["wall_s", "rule"], ascending=[False, True], kind="stable")
    return table[RULE_COLUMNS].reset_index(drop=True)


def run_timing(jobs, cores, last_output=None):
    """The run's wall time, job time and CPU use.

    Parameters
    ----------
    jobs : pandas.DataFrame
        :func:`benchmark_jobs` (at least one row).
    cores : int
        Cores the run was given (``--cores``).
    last_output : float, optional
        POSIX time of the newest output of the run (jobs without a benchmark, such as the
        tables written after the last benchmarked job, end there). Default: the last job's end.

    Returns
    -------
    dict
        ``jobs``; ``wall_s`` = latest end (or ``last_output``) - earliest start;
        ``unbenchmarked_s``, the part of ``wall_s`` in which no benchmarked job ran (jobs
        without a benchmark, Snakemake's own work between jobs, gaps between two runs);
        ``job_s`` (sum of the jobs' wall seconds) and ``cpu_s`` (sum of their CPU seconds, a
        job without a CPU sample counting 0); ``longest_job_s`` and its ``longest_job``
        (path); ``max_rss_mb`` (None if no job was sampled); ``cores``;
        ``cpu_utilisation`` = ``cpu_s / (wall_s * cores)`` (1 when every core computes for
        the whole run; None for a zero wall time); ``started`` and ``ended`` (ISO 8601, UTC).

    Notes
    -----
    From a clean ``results/`` this is the run's wall time (less the few seconds before the
    first benchmarked job starts). After a partial rerun the kept files of earlier runs
    stretch it back to the oldest of them.
    """
    if jobs.empty:
        raise BenchmarkFileError("run timing: no benchmark file, so no job to time")
    if isinstance(cores, bool) or not isinstance(cores, int) or cores < 1:
        raise ValueError(f"cores={cores!r} must be an integer >= 1")
    start = float(jobs["start"].min())
    end = float(jobs["end"].max())
    if last_output is not None:
        end = max(end, float(last_output))
    wall = end - start
    cpu = float(jobs["cpu_s"].sum())
    longest = jobs.loc[jobs["wall_s"].idxmax()]
    return {
        "jobs": len(jobs),
        "wall_s": wall,
        "unbenchmarked_s": wall - _covered_seconds(jobs),
        "job_s": float(jobs["wall_s"].sum()),
        "cpu_s": cpu,
        "longest_job": longest["path"],
        "longest_job_s": float(longest["wall_s"]),
        "max_rss_mb": _number(jobs["max_rss_mb"].max()),
        "cores": cores,
        "cpu_utilisation": cpu / (wall * cores) if wall > 0 else None,
        "started": _utc(start),
        "ended": _utc(end),
    }


def list_schedule(durations, dependencies, threads=None, cores=None):
    """Simulated wall time of a DAG's jobs on ``cores`` cores: a list schedule in DAG order.

    A job starts as soon as every job it depends on has ended and enough cores are free;
    the jobs ready at one time start in ``durations``' order, each that fits in the free
    cores (Snakemake's own scheduler fills the cores too, by its priorities). With
    ``cores=None`` every ready job starts at once: the result is the DAG's critical path.

    Parameters
    ----------
    durations : sequence of float
        Wall seconds of each job, in a topological order of the DAG.
    dependencies : sequence of collections of int
        Per job, the indices of the jobs it waits for (each earlier in the order).
    threads : sequence of int, optional
        Cores each job takes (default 1; capped at ``cores``).
    cores : int or None

    Returns
    -------
    float
        The time the last job ends (0 for no jobs).
    """
    n = len(durations)
    if cores is not None and (isinstance(cores, bool) or not isinstance(cores, int) or cores < 1):
        raise ValueError(f"cores={cores!r} must be an integer >= 1 or None")
    threads = [1] * n if threads is None else list(threads)
    waiting = [len(set(deps)) for deps in dependencies]
    children = [[] for _ in range(n)]
    for job, deps in enumerate(dependencies):
        for dep in set(deps):
            if not 0 <= dep < job:
                raise ValueError(f"job {job} depends on {dep}: not an earlier job of the order")
            children[dep].append(job)
    ready = [job for job in range(n) if waiting[job] == 0]
    running, free, now, end = [], cores, 0.0, 0.0
    while ready or running:
        waiting_for_cores = []
        while ready:
            job = heapq.heappop(ready)
            need = 1 if cores is None else min(threads[job], cores)
            if cores is not None and need > free:
                waiting_for_cores.append(job)  # a later, smaller job may still fit
                continue
            free = None if cores is None else free - need
            heapq.heappush(running, (now + float(durations[job]), job, need))
        ready = waiting_for_cores  # in order: a sorted list is a heap
        now, job, need = heapq.heappop(running)
        end = max(end, now)
        free = None if cores is None else free + need
        for child in children[job]:
            waiting[child] -= 1
            if waiting[child] == 0:
                heapq.heappush(ready, child)
    return end


def run_schedule(durations, dependencies, threads, measured_wall_s, cores=(1, 2, 16, 64, None)):
    """The run's jobs replayed on each of ``cores`` (None: unlimited, the critical path).

    Returns a frame with one row per core count: ``cores`` ("unlimited" for None),
    ``simulated_wall_s`` (:func:`list_schedule`), ``jobs`` and the ``measured_wall_s`` of the
    run beside it (``run_timing``'s ``wall_s``, on the cores the run had).
    """
    rows = [
        {
            "cores": "unlimited" if count is None else str(count),
            "simulated_wall_s": list_schedule(durations, dependencies, threads, count),
            "jobs": len(durations),
            "measured_wall_s": measured_wall_s,
        }
        for count in cores
    ]
    return pd.DataFrame(rows)


def _covered_seconds(jobs):
    """Length of the union of the jobs' [start, end] intervals."""
    order = jobs.sort_values(["start", "end"])
    # each job adds what it runs past every earlier-starting job's end
    earlier_end = order["end"].cummax().shift(fill_value=float("-inf"))
    return float((order["end"] - np.maximum(order["start"], earlier_end)).clip(lower=0).sum())


def _utc(seconds):
    """POSIX ``seconds`` as ISO 8601 in UTC, to the second."""
    return pd.Timestamp(seconds, unit="s", tz="UTC").floor("s").isoformat()


def _number(value):
    """``value`` as a float, None for NaN (JSON has no NaN)."""
    return None if pd.isna(value) else float(value)

"""The run index of a sweep: resolved parameters per run, provenance, one row per job.

Every sweep point is one Snakemake job that writes tidy tables (``experiment, method,
<params...>, seed, [keys...], metric, value``; ARCHITECTURE.md) into its run directory
``results/<experiment>/<point>/``, a ``params.json`` with the parameters it ran with and the
provenance of its code (:func:`save_run_params`, :func:`job_provenance`) and a Snakemake
``benchmark:`` TSV. :func:`run_index` joins them into one wide row per job: sweep parameters,
one column per metric, wall time, peak memory, threads, the job's git commit and dirty flag, a
hash of the psrcore and envs_drake sources it imported, whether those sources have changed
since (``code_changed``), and package versions (:func:`build_info`).
"""

import hashlib
import json
import platform
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
import pandas as pd

from psrcore.utils.io import load_json, save_json
from psrcore.utils.timing import read_benchmark_file

PACKAGES = (
    "psr-workbench",
    "numpy",
    "scipy",
    "scikit-learn",
    "pandas",
    "matplotlib",
    "snakemake",
    "drake",
)
TIMING_COLUMNS = ("wall_s", "max_rss_mb", "cpu_s")
# the summary at the top level of every benchmark's JSON (benchmarks/bench_*.py): the headline
# time in seconds, its target and whether the benchmark meets it (its metrics in the run index)
BENCHMARK_SUMMARY = ("seconds", "target_seconds", "meets_target")


def plain(value):
    """JSON fallback: numpy scalars and arrays to Python, anything else to its ``str``."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def save_run_params(path, params, threads=None):
    """Write the resolved parameters of one job as JSON (atomically).

    Parameters
    ----------
    path : str or Path
        Destination, by convention ``results/<experiment>/<point>/params.json``.
    params : mapping
        Everything the job was given through Snakemake ``params:`` (``snakemake.params``
        works: any object with ``items()``).
    threads : int, optional
        Threads the job ran with.
    """
    resolved = json.loads(json.dumps(dict(params.items()), default=plain, sort_keys=True))
    save_json(path, {"params": resolved, "threads": threads, "provenance": job_provenance()})


# the folder that holds the psrcore and envs_drake packages (the project, for an editable install)
SOURCE_ROOT = Path(__file__).resolve().parents[2]
SOURCE_PACKAGES = ("psrcore", "envs_drake")


def _file_hash(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def source_hash(sources):
    """One hash of ``{relative path: file hash}`` (order-independent), 16 hex digits."""
    text = json.dumps(sorted(sources.items()))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def imported_sources(root=SOURCE_ROOT, packages=SOURCE_PACKAGES):
    """``{path relative to root: sha256 prefix}`` of every imported module of ``packages``."""
    sources = {}
    for name, module in list(sys.modules.items()):
        origin = getattr(module, "__file__", None)
        if name.split(".")[0] in packages and origin and Path(origin).suffix == ".py":
            path = Path(origin).resolve()
            if path.is_relative_to(root):
                sources[path.relative_to(root).as_posix()] = _file_hash(path)
    return dict(sorted(sources.items()))


def job_provenance(root=SOURCE_ROOT, packages=SOURCE_PACKAGES):
    """What a job's results were computed with, recorded when it writes them.

    Returns
    -------
    dict
        ``git_commit`` and ``git_dirty`` of the tree that holds the imported psrcore
        (``"unknown"`` outside git), ``sources`` (:func:`imported_sources`: every psrcore and
        envs_drake module the job imported, by path, with its file hash) and ``source_hash``
        (:func:`source_hash` of them).
    """
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--untracked-files=no") if commit else None
    sources = imported_sources(root, packages)
    return {
        "git_commit": commit or "unknown",
        "git_dirty": bool(status) if status is not None else "unknown",
        "sources": sources,
        "source_hash": source_hash(sources),
    }


def changed_sources(provenance, root=SOURCE_ROOT):
    """The recorded source files whose content differs now (or that are gone), sorted."""
    changed = []
    for relative, recorded in provenance["sources"].items():
        path = Path(root) / relative
        if not path.is_file() or _file_hash(path) != recorded:
            changed.append(relative)
    return changed


def _git(root, *args):
    try:
        result = subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return result.stdout.strip() if result.returncode == 0 else None


def build_info(root="."):
    """Git commit and package versions of this build; ``"unknown"`` where there is no git.

    Returns
    -------
    dict
        ``git_commit`` (40 hex digits or ``"unknown"``), ``git_dirty`` (bool, or
        ``"unknown"``), ``python`` and ``versions`` (distribution name -> version or
        ``"not installed"``).
    """
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--untracked-files=no") if commit else None
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return {
        "git_commit": commit or "unknown",
        "git_dirty": bool(status) if status is not None else "unknown",
        "python": platform.python_version(),
        "versions": versions,
    }


def point_metrics(tables, metrics):
    """One value per metric of a sweep point, from its tidy tables.

    Parameters
    ----------
    tables : dict of str to pandas.DataFrame
        Tidy tables of the point by file name (``"trials.csv"``).
    metrics : dict of str to dict
        Column name -> ``{"table": name, "metric": name, "where": pandas query (optional),
        "agg": "mean" | "sum" | "min" | "max" (default "mean")}``: the ``value`` of rows
        with that ``metric`` (and matching ``where``), aggregated.

    Returns
    -------
    dict of str to float
    """
    values = {}
    for column, spec in metrics.items():
        table = tables[spec["table"]]
        rows = table[table["metric"] == spec["metric"]]
        if spec.get("where"):
            rows = rows.query(spec["where"], engine="python")
        if rows.empty:
            raise ValueError(
                f"metric {column!r}: no rows with metric={spec['metric']!r}"
                f" and where={spec.get('where')!r} in {spec['table']!r}"
            )
        values[column] = float(rows["value"].astype(float).agg(spec.get("agg", "mean")))
    return values


def read_benchmark(path):
    """Wall seconds, peak resident memory (MB) and CPU seconds of a Snakemake benchmark TSV.

    The last row (repeat) of :func:`psrcore.utils.timing.read_benchmark_file`, which raises
    :class:`~psrcore.exceptions.BenchmarkFileError` for a file that is not a benchmark.
    """
    record = read_benchmark_file(path).iloc[-1]
    return {name: float(record[name]) for name in ("wall_s", "max_rss_mb", "cpu_s")}


def run_index(runs, build, root=SOURCE_ROOT):
    """One row per job: experiment, method, sweep parameters, metrics, timing, provenance.

    Parameters
    ----------
    runs : list of dict
        One per job, in the order of the rows. Sweep points: ``experiment``, ``rule``,
        ``point`` (parameter -> value), ``method`` (the parameter shown as ``method``),
        ``tables`` (file name -> path), ``metrics`` (see :func:`point_metrics`),
        ``params`` (path of its ``params.json``), ``benchmark`` (TSV path), ``run_dir``.
        Benchmarks: ``experiment``, ``rule``, ``method``, ``json`` (path; its
        :data:`BENCHMARK_SUMMARY` are the row's metrics), ``benchmark``, ``threads``.
    build : dict
        :func:`build_info` of this build (python and package versions of every row).
    root : path, default the folder holding psrcore
        The current tree: a row's ``code_changed`` is True when a source file its job
        imported (its ``provenance``: ``params.json`` of a point, the JSON of a benchmark)
        differs there now; ``changed_sources`` names them. A job that recorded no
        provenance (written by older code) counts as changed.

    Returns
    -------
    pandas.DataFrame
    """
    rows = []
    for run in runs:
        row = {"experiment": run["experiment"], "method": run["method"], "rule": run["rule"]}
        if "point" in run:
            point = {k: v for k, v in run["point"].items() if k != run.get("method_column")}
            row.update(point)
            tables = {name: pd.read_csv(path) for name, path in run["tables"].items()}
            row.update(point_metrics(tables, run["metrics"]))
            recorded = load_json(run["params"])
            row["threads"] = recorded["threads"]
            row["run_dir"] = run["run_dir"]
        else:
            recorded = load_json(run["json"])
            row.update({key: float(recorded[key]) for key in BENCHMARK_SUMMARY})
            row["threads"] = run["threads"]
            row["run_dir"] = str(Path(run["json"]).parent)
        row.update(read_benchmark(run["benchmark"]))
        row.update(_provenance_columns(recorded.get("provenance"), root))
        row["python"] = build["python"]
        row.update({f"version_{name}": v for name, v in build["versions"].items()})
        rows.append(row)
    table = pd.DataFrame(rows)
    table["git_dirty"] = table["git_dirty"].astype("boolean")  # missing outside git
    keys = _ordered(key for run in runs for key in run.get("point", {}))
    parameters = [key for key in keys if key in table and key not in ("method", "seed")]
    parameters += ["seed"] if "seed" in table else []
    for key in parameters:  # integer parameters stay integers where other experiments lack them
        values = table[key].dropna()
        if pd.api.types.is_numeric_dtype(values) and (values % 1 == 0).all():
            table[key] = table[key].astype("Int64")
    metrics = _ordered(m for run in runs for m in _metrics(run))
    front = ["experiment", "method", *parameters, *metrics, *TIMING_COLUMNS, "threads"]
    return table[front + [c for c in table.columns if c not in front]]


def _provenance_columns(provenance, root):
    if provenance is None:  # written before jobs recorded their code: it cannot be current
        return {
            "git_commit": "unknown",
            "git_dirty": None,
            "source_hash": None,
            "code_changed": True,
            "changed_sources": "(not recorded)",
        }
    changed = changed_sources(provenance, root)
    return {
        "git_commit": provenance["git_commit"],
        "git_dirty": provenance["git_dirty"] if provenance["git_dirty"] != "unknown" else None,
        "source_hash": provenance["source_hash"],
        "code_changed": bool(changed),
        "changed_sources": " ".join(changed) or None,
    }


def _ordered(names):
    return list(dict.fromkeys(names))


def _metrics(run):
    """The metric columns of one job of :func:`run_index`."""
    return run["metrics"] if "point" in run else BENCHMARK_SUMMARY


def missing_metrics(index, runs):
    """``(experiment, row, metric)`` for every metric of its run (a point's ``metrics``, a
    benchmark's :data:`BENCHMARK_SUMMARY`) that a row of the :func:`run_index` of ``runs``
    lacks (row ``i`` is run ``i``)."""
    missing = []
    for i, run in enumerate(runs):
        for metric in _metrics(run):
            if metric not in index or pd.isna(index.at[i, metric]):
                missing.append((run["experiment"], i, metric))
    return missing

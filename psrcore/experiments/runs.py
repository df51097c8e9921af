"""The run index of a sweep: resolved parameters per run, provenance, one row per job.

Every sweep point is one Snakemake job that writes tidy tables (``experiment, method,
<params...>, seed, [keys...], metric, value``; ARCHITECTURE.md) into its run directory
``results/<experiment>/<point>/``, a ``params.json`` with the parameters it ran with and the
provenance of its code (:mod:`psrcore.utils.provenance`) and a Snakemake ``benchmark:`` TSV.
:func:`run_index` joins them into one wide row per job: sweep parameters, one column per
metric, wall time, peak memory, threads, the job's git commit and dirty flag, a hash of the
psrcore and envs_drake sources it imported, whether those sources have changed since
(``code_changed``), and package versions.
"""

import os
from pathlib import Path

import pandas as pd

from psrcore.exceptions import NoResultsError
from psrcore.experiments.timing import read_benchmark_file
from psrcore.utils.io import load_json
from psrcore.utils.provenance import SOURCE_ROOT, changed_sources

TIMING_COLUMNS = ("wall_s", "max_rss_mb", "cpu_s")
# the summary at the top level of every benchmark's JSON (benchmarks/bench_*.py): the headline
# time in seconds, its target and whether the benchmark meets it (its metrics in the run index)
BENCHMARK_SUMMARY = ("seconds", "target_seconds", "meets_target")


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

    The last row (repeat) of :func:`psrcore.experiments.timing.read_benchmark_file`, which raises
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


def find_results(start=None, environ=None):
    """The ``results/`` folder a review notebook reads: ``$PSR_RESULTS``, else the nearest
    ``results/`` holding a run index (``tables/runs.parquet``) in ``start`` (default: the
    working directory) or above it.

    Raises :class:`NoResultsError` saying to run the workflow first when there is none.
    """
    environ = os.environ if environ is None else environ
    if "PSR_RESULTS" in environ:
        candidates = [Path(environ["PSR_RESULTS"])]
    else:
        here = Path.cwd() if start is None else Path(start)
        candidates = [folder / "results" for folder in [here.resolve(), *here.resolve().parents]]
    for results in candidates:
        if (results / "tables" / "runs.parquet").is_file():
            return results
    raise NoResultsError(
        f"no run index (tables/runs.parquet) in {', '.join(map(str, candidates[:3]))}"
        f"{' ...' if len(candidates) > 3 else ''}: run `make run` first (or set PSR_RESULTS "
        "to a run's results/ folder)"
    )


def experiment_columns(results, experiment):
    """``(parameters, metrics)``: the run index's column names of ``experiment``'s sweep
    parameters and metrics, as ``tables/runs.json`` of the run in ``results`` lists them."""
    spec = load_json(Path(results) / "tables" / "runs.json")["experiments"][experiment]
    return list(spec["parameters"]), list(spec["metrics"])

"""Run index plumbing: metrics from tidy tables, params.json, build info, progress in logs."""

import json
import logging
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from psrcore.experiments.runs import missing_metrics, point_metrics, run_index
from psrcore.utils import (
    build_info,
    log_progress,
    log_to_file,
    save_json,
    save_run_params,
)

TIDY = pd.DataFrame(
    {
        "experiment": "x",
        "method": "m",
        "step": [1.0, 2.0, np.nan, np.nan, np.nan],
        "metric": ["error", "error", "error", "restarts", "success"],
        "value": [4.0, 2.0, 3.0, 1.0, 1.0],
    }
)


def test_point_metrics_filters_and_aggregates():
    metrics = {
        "overall_error": {"table": "t.csv", "metric": "error", "where": "step.isna()"},
        "worst_step_error": {
            "table": "t.csv",
            "metric": "error",
            "where": "step > 0",
            "agg": "max",
        },
        "mean_error": {"table": "t.csv", "metric": "error"},
        "restarts": {"table": "t.csv", "metric": "restarts", "agg": "sum"},
    }
    assert point_metrics({"t.csv": TIDY}, metrics) == {
        "overall_error": 3.0,
        "worst_step_error": 4.0,
        "mean_error": 3.0,
        "restarts": 1.0,
    }


def test_point_metrics_refuses_a_metric_without_rows():
    with pytest.raises(ValueError, match="metric 'gone': no rows with metric='typo'"):
        point_metrics({"t.csv": TIDY}, {"gone": {"table": "t.csv", "metric": "typo"}})


def _point(tmp_path, method, n):
    run_dir = tmp_path / f"n~{n}" / f"method~{method}"
    run_dir.mkdir(parents=True)
    TIDY.assign(method=method).to_csv(run_dir / "t.csv", index=False)
    save_run_params(run_dir / "params.json", {"point": {"n": np.int64(n)}}, threads=1)
    (run_dir / "bench.tsv").write_text("s\th:m:s\tmax_rss\tcpu_time\n1.5\t0:00:01\t12.0\t1.2\n")
    return {
        "experiment": "x",
        "rule": "x_point",
        "point": {"n": n, "method": method, "seed": 0},
        "method": method,
        "method_column": "method",
        "tables": {"t.csv": run_dir / "t.csv"},
        "metrics": {"success_rate": {"table": "t.csv", "metric": "success"}},
        "params": run_dir / "params.json",
        "benchmark": run_dir / "bench.tsv",
        "run_dir": str(run_dir),
    }


def test_run_index_one_wide_row_per_job(tmp_path):
    runs = [_point(tmp_path, "a", 3), _point(tmp_path, "b", 5)]
    build = {"git_commit": "unknown", "git_dirty": "unknown", "python": "3", "versions": {}}
    index = run_index(runs, build)
    assert list(index.columns[:7]) == [
        "experiment",
        "method",
        "n",
        "seed",
        "success_rate",
        "wall_s",
        "max_rss_mb",
    ]
    assert index["n"].tolist() == [3, 5] and index["wall_s"].tolist() == [1.5, 1.5]
    assert (index["threads"] == 1).all() and not index["code_changed"].any()
    assert missing_metrics(index, runs) == []
    runs[1]["metrics"] = {**runs[1]["metrics"], "other": {}}  # a metric the index lacks
    assert missing_metrics(index, runs) == [("x", 1, "other")]
    index.loc[0, "success_rate"] = np.nan
    assert missing_metrics(index, runs) == [("x", 0, "success_rate"), ("x", 1, "other")]
    saved = json.loads((tmp_path / "n~3" / "method~a" / "params.json").read_text())
    assert saved["params"] == {"point": {"n": 3}} and saved["threads"] == 1
    # this process imported psrcore.utils.provenance, so the job's sources name it
    assert "psrcore/utils/provenance.py" in saved["provenance"]["sources"]
    assert index["git_commit"].tolist() == [saved["provenance"]["git_commit"]] * 2


def test_run_index_reads_the_summary_at_the_top_of_a_benchmark_json(tmp_path):
    point = _point(tmp_path, "a", 3)
    summary = {"seconds": 1.2, "target_seconds": 5.0, "meets_target": True}
    save_json(tmp_path / "tpsr.json", {**summary, "fit": {"vectorised_s": 1.2}})
    (tmp_path / "bench_tpsr.tsv").write_text("s\th:m:s\tmax_rss\tcpu_time\n9.0\t0:00:09\t1\t9\n")
    bench = {
        "experiment": "bench",
        "rule": "bench_tpsr",
        "method": "tpsr",
        "json": tmp_path / "tpsr.json",
        "benchmark": tmp_path / "bench_tpsr.tsv",
        "threads": 2,
    }
    build = {"git_commit": "unknown", "git_dirty": "unknown", "python": "3", "versions": {}}
    index = run_index([point, bench], build)
    metrics = ["success_rate", "seconds", "target_seconds", "meets_target"]
    assert list(index.columns[4:8]) == metrics
    row = index.iloc[1]
    assert row[list(summary)].tolist() == [1.2, 5.0, 1.0] and pd.isna(row["success_rate"])
    assert (row["wall_s"], row["threads"], row["code_changed"]) == (9.0, 2, True)  # no provenance
    assert missing_metrics(index, [point, bench]) == []
    index.loc[1, "meets_target"] = np.nan
    assert missing_metrics(index, [point, bench]) == [("bench", 1, "meets_target")]


def _git(root, *args):
    import subprocess

    command = ["git", "-C", str(root), "-c", "user.name=t", "-c", "user.email=t@t", *args]
    return subprocess.run(command, capture_output=True, text=True, check=True).stdout.strip()


@pytest.fixture
def toy_tree(tmp_path, monkeypatch):
    """A git repository holding a package ``toy`` whose module ``toy.model`` is imported."""
    import sys

    root = tmp_path / "tree"
    (root / "toy").mkdir(parents=True)
    (root / "toy" / "__init__.py").write_text("")
    (root / "toy" / "model.py").write_text("RANK = 5\n")
    (root / "toy" / "unused.py").write_text("")
    _git(root, "init", "-q")
    _git(root, "add", ".")
    _git(root, "commit", "-qm", "toy")
    monkeypatch.syspath_prepend(str(root))
    for name in ("toy", "toy.model"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    __import__("toy.model")
    return root


def test_job_provenance_names_the_commit_and_the_imported_sources(toy_tree):
    import hashlib

    from psrcore.utils.provenance import changed_sources, job_provenance

    provenance = job_provenance(toy_tree, packages=("toy",))
    assert provenance["git_commit"] == _git(toy_tree, "rev-parse", "HEAD")
    assert provenance["git_dirty"] is False
    model = hashlib.sha256(b"RANK = 5\n").hexdigest()[:16]
    empty = hashlib.sha256(b"").hexdigest()[:16]
    # imported modules only: toy/unused.py was never imported
    assert provenance["sources"] == {"toy/__init__.py": empty, "toy/model.py": model}
    assert changed_sources(provenance, toy_tree) == []
    (toy_tree / "toy" / "model.py").write_text("RANK = 6\n")
    assert job_provenance(toy_tree, packages=("toy",))["git_dirty"] is True
    assert changed_sources(provenance, toy_tree) == ["toy/model.py"]


def test_run_index_flags_rows_whose_code_changed(tmp_path, toy_tree):
    from psrcore.utils.provenance import job_provenance

    runs = [_point(tmp_path, "a", 3), _point(tmp_path, "b", 5)]
    old = job_provenance(toy_tree, packages=("toy",))
    (toy_tree / "toy" / "model.py").write_text("RANK = 6\n")  # after job a, before job b
    new = job_provenance(toy_tree, packages=("toy",))
    for run, provenance in zip(runs, (old, new), strict=True):
        saved = json.loads(Path(run["params"]).read_text())
        Path(run["params"]).write_text(json.dumps({**saved, "provenance": provenance}))
    build = {"python": "3", "versions": {}}
    index = run_index(runs, build, root=toy_tree)
    assert index["code_changed"].tolist() == [True, False]
    assert index["changed_sources"].iloc[0] == "toy/model.py"
    assert pd.isna(index["changed_sources"].iloc[1])
    assert index["source_hash"].iloc[0] != index["source_hash"].iloc[1]
    assert index["git_dirty"].tolist() == [False, True]


def test_build_info_outside_git_is_unknown(tmp_path):
    info = build_info(tmp_path)
    assert info["git_commit"] == "unknown" and info["git_dirty"] == "unknown"
    assert info["versions"]["numpy"] == np.__version__


def test_progress_goes_to_the_job_log_in_few_lines(tmp_path):
    log_to_file(tmp_path / "job.log")
    progress = log_progress("trials", mininterval=60)
    for step in range(1, 101):
        progress(step, 100)
    for handler in logging.getLogger().handlers:
        handler.flush()
    lines = [line for line in (tmp_path / "job.log").read_text().splitlines() if "trials" in line]
    assert 2 <= len(lines) <= 3  # the start, the end (and its close)
    assert "trials: 100%|" in lines[-1] and "100/100" in lines[-1]


def test_a_job_without_recorded_provenance_counts_as_changed(tmp_path):
    run = _point(tmp_path, "a", 3)
    saved = json.loads(Path(run["params"]).read_text())
    del saved["provenance"]  # a params.json of the code before provenance was recorded
    Path(run["params"]).write_text(json.dumps(saved))
    index = run_index([run], {"python": "3", "versions": {}})
    assert index["code_changed"].tolist() == [True] and index["git_commit"].tolist() == ["unknown"]


def test_a_notebook_finds_the_nearest_run_or_says_to_run_one(tmp_path):
    from psrcore.exceptions import NoResultsError
    from psrcore.experiments.runs import find_results

    nested = tmp_path / "workflow" / "notebooks"
    nested.mkdir(parents=True)
    with pytest.raises(NoResultsError, match=r"run `make run` first"):
        find_results(nested, environ={})
    (tmp_path / "results" / "tables").mkdir(parents=True)  # a folder, but no run index yet
    with pytest.raises(NoResultsError, match=r"no run index"):
        find_results(nested, environ={})
    (tmp_path / "results" / "tables" / "runs.parquet").write_bytes(b"")
    assert find_results(nested, environ={}) == (tmp_path / "results").resolve()
    other = tmp_path / "elsewhere"
    (other / "tables").mkdir(parents=True)
    with pytest.raises(NoResultsError, match="elsewhere"):
        find_results(nested, environ={"PSR_RESULTS": str(other)})

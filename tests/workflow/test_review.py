"""Sweep review on the tiny run: run index, report in Chromium, notebooks, cluster executor."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pandas as pd
import pytest
from tiny_workflow import (
    REPO,
    TINY,
    comparable_table,
    comparable_tables,
    make_workdir,
    run_snakemake,
)

pytestmark = [pytest.mark.workflow, pytest.mark.drake]
# the review notebooks (quickstart.ipynb needs no results: tests/unit/test_package.py runs it)
NOTEBOOKS = sorted(
    p for p in (REPO / "workflow" / "notebooks").glob("*.ipynb") if p.stem != "quickstart"
)
# test jobs of the tiny sweep: 2 sizes x 2 planners x 1 seed; 2 features x 2 sizes x 3 variants
# (selected, 1 paper rule and every paper rule at once); 2 srl data sets; HSE-PSR x 2 variants + 2
# baselines; 5 benchmarks;
# the matrix: one job per world and model, 11 on tiger, 9 (no exact or counted filter) on
# inhand and wam
JOBS = {"arcube": 4, "compare": 29, "inhand": 12, "srl": 2, "wam": 4, "bench": 5}


def test_run_index_has_one_row_per_job_and_every_metric(tiny_run):
    tables = tiny_run / "results" / "tables"
    index = pd.read_parquet(tables / "runs.parquet")
    parquet, csv = comparable_table(index), comparable_table(pd.read_csv(tables / "runs.csv"))
    missing = parquet.isna()  # None in parquet, NaN in CSV
    assert (missing == csv.isna()).all().all()
    pd.testing.assert_frame_equal(parquet.mask(missing), csv.mask(missing), check_dtype=False)
    assert index.groupby("experiment").size().to_dict() == JOBS
    described = json.loads((tables / "runs.json").read_text())["experiments"]
    # every metric of every row, but the closed loop's where a size runs none
    closed_loop = index["n_windows"].isin(TINY["inhand"]["closed_loop_windows"])
    goals = index.loc[index["experiment"] == "inhand", "goal_success_rate"]
    assert goals.notna().eq(closed_loop[goals.index]).all() and not goals.notna().all()
    for experiment, spec in described.items():
        rows = index[index["experiment"] == experiment]
        metrics = [m for m in spec["metrics"] if (experiment, m) != ("inhand", "goal_success_rate")]
        columns = [*spec["parameters"], *metrics, "wall_s", "max_rss_mb", "threads"]
        assert not rows[columns].isna().any().any(), experiment
    arcube = index[index["experiment"] == "arcube"]
    assert sorted(zip(arcube["method"], arcube["n_objects"], strict=True)) == [
        ("greedy_mi", 10),
        ("greedy_mi", 12),
        ("random", 10),
        ("random", 12),
    ]
    assert (arcube.query("method == 'greedy_mi'")["recognition_rate"] == 1.0).all()
    assert set(index.query("experiment == 'inhand'")["method"]) == {"rbf", "string"}
    # each job's provenance: the tree its psrcore was imported from (this checkout), not the
    # temporary workflow copy; nothing changed between the jobs and the index
    from psrcore.utils import build_info

    if build_info(REPO)["git_commit"] == "unknown":  # a checkout without git
        assert (index["git_commit"] == "unknown").all()
    else:  # each job's commit: this checkout's, or an earlier one if commits landed meanwhile
        for commit in set(index["git_commit"]):
            ancestry = ["git", "-C", str(REPO), "merge-base", "--is-ancestor", commit, "HEAD"]
            assert subprocess.run(ancestry).returncode == 0, commit
    assert not index["code_changed"].any() and index["source_hash"].str.len().eq(16).all()
    assert (index["version_numpy"] == __import__("numpy").__version__).all()
    for run in index.query("experiment != 'bench'").itertuples():
        params = json.loads((tiny_run / run.run_dir / "params.json").read_text())
        # every point rule declares one thread
        assert params["threads"] == run.threads == 1 and "point" in params["params"]
        sources = params["provenance"]["sources"]
        assert f"psrcore/experiments/{run.experiment}.py" in sources, run.run_dir
    inhand = json.loads(
        (
            tiny_run / index.query("experiment == 'inhand'")["run_dir"].iloc[0] / "params.json"
        ).read_text()
    )
    assert inhand["params"]["model"] == TINY["inhand"]["model"]
    for experiment in JOBS:
        view = pd.read_csv(tables / f"{experiment}_runs.csv")
        assert len(view) == JOBS[experiment]


def test_run_timing_covers_every_benchmarked_job(tiny_run):
    results = tiny_run / "results"
    files = sorted((results / "benchmarks").rglob("*.tsv"))
    # the rule of each job: results/benchmarks/<rule>.tsv or results/benchmarks/<rule>/...
    rules = pd.Series([f.relative_to(results / "benchmarks").parts[0] for f in files])
    rules = rules.str.removesuffix(".tsv").value_counts()
    table = pd.read_csv(results / "tables" / "run_timing.csv").set_index("rule")
    assert table["jobs"].to_dict() == rules.to_dict()
    assert {"arcube_trials", "inhand_simulate", "wam_point", "srl_point"} <= set(table.index)
    assert (table["max_wall_s"] <= table["wall_s"]).all()
    # each share is written to 6 significant digits, so compare share by share, not their sum
    shares = table["wall_s"] / table["wall_s"].sum()
    assert table["job_time_share"].to_numpy() == pytest.approx(shares.to_numpy(), rel=1e-5)
    [run] = pd.read_csv(results / "tables" / "run_timing_total.csv").to_dict(orient="records")
    assert run["jobs"] == len(files) and run["cores"] == 2
    assert run["job_s"] == pytest.approx(table["wall_s"].sum())
    assert run["longest_job_s"] == table["max_wall_s"].max() <= run["wall_s"]
    # at most 2 jobs at a time (1 s: a benchmark file is written just after its job ends)
    assert run["job_s"] <= 2 * run["wall_s"] + 1.0
    assert 0 <= run["unbenchmarked_s"] < run["wall_s"]
    assert "| rule " in (results / "tables" / "run_timing.md").read_text()
    # the same jobs replayed from the DAG: on 1 core their sum, fewer cores never faster
    schedule = pd.read_csv(results / "tables" / "run_schedule.csv", dtype={"cores": str})
    schedule = schedule.set_index("cores")
    assert list(schedule.index) == ["1", "2", "16", "64", "unlimited"]
    walls = schedule["simulated_wall_s"]
    assert walls["1"] == pytest.approx(run["job_s"], rel=1e-5)
    assert walls["1"] >= walls["2"] >= walls["16"] >= walls["64"] >= walls["unlimited"] > 0
    assert walls["2"] >= walls["1"] / 2 and walls["unlimited"] >= run["longest_job_s"]
    assert (schedule["measured_wall_s"] == run["wall_s"]).all()
    assert (schedule["jobs"] > run["jobs"]).all()  # the DAG's jobs, table jobs included


def test_long_loops_log_progress(tiny_run):
    logs = tiny_run / "results" / "logs"
    arcube = next((logs / "arcube_trials").rglob("*.log")).read_text()
    assert "trials: 100%|" in arcube
    inhand = next((logs / "inhand_point").rglob("n_windows~28/*/*.log")).read_text()
    assert "closed-loop steps: " in inhand and "100%|" in inhand
    for rule, label in (("srl_represent", "srl "),):
        texts = [path.read_text() for path in (logs / rule).rglob("*.log")]
        assert texts and all(label in t and "100%|" in t for t in texts), rule
    # the arm's start points are filtered as one batch: each phase logs its time
    texts = [path.read_text() for path in (logs / "wam_point").rglob("*.log")]
    assert texts and all("filtered " in t and " start points in " in t for t in texts)


def test_every_experiment_has_a_review_notebook(tiny_run):
    described = json.loads((tiny_run / "results" / "tables" / "runs.json").read_text())
    names = {p.stem for p in NOTEBOOKS}
    assert "sweep_explorer" in names
    assert set(described["experiments"]) - {"bench"} <= names


def test_results_readme_lists_every_output(tiny_run):
    import fnmatch
    import re

    rows = (REPO / "results" / "README.md").read_text().splitlines()
    patterns = [
        p
        for row in rows
        if row.startswith("| `")
        for p in re.findall(r"`([^`]+)`", row.split(" | ")[0])
    ]
    results = tiny_run / "results"
    files = [p.relative_to(results).as_posix() for p in results.rglob("*") if p.is_file()]
    assert len(files) > 200
    unlisted = [f for f in files if not any(fnmatch.fnmatchcase(f, p) for p in patterns)]
    assert unlisted == []


@pytest.mark.notebooks
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_executes_on_the_tiny_results(tiny_run, path, tmp_path, monkeypatch):
    """From a folder with no results/ above it: the notebook finds them through $PSR_RESULTS."""
    from nbclient import NotebookClient

    folder = tmp_path / "review"
    folder.mkdir()
    assert not [p for p in folder.parents if (p / "results").is_dir()]
    monkeypatch.setenv("PSR_RESULTS", str(tiny_run / "results"))
    notebook = nbformat.read(REPO / "workflow" / "notebooks" / path.name, as_version=4)
    NotebookClient(
        notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": folder}}
    ).execute()  # raises CellExecutionError on the first failing cell
    errors = [o for c in notebook.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if shutil.which(name):
            return shutil.which(name)
    return None


@pytest.mark.skipif(_chromium() is None, reason="no chromium binary (.ci/run installs it)")
def test_report_opens_in_headless_chromium_with_every_figure(tiny_run):
    result = run_snakemake(tiny_run, "--cores", "1", "--report", "results/report.html")
    assert result.returncode == 0, result.stderr[-3000:]
    dom = subprocess.run(
        [
            _chromium(),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--virtual-time-budget=20000",
            "--dump-dom",
            (tiny_run / "results" / "report.html").as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    ).stdout
    categories = (
        "ARcube (paper 003)",
        "In-hand TPSR (paper 000)",
        "State representations (paper 002)",
        "Arm + depth camera HSE-PSR (paper 001)",
        "Every model on every world",
        "Benchmarks",
    )
    for category in categories:
        assert category in dom
    assert "Snakemake Report" in dom and "Run index" in dom  # the app rendered
    figures = sorted(p.name for p in (tiny_run / "results" / "figures").glob("*.png"))
    assert len(figures) == 14  # arcube 2, compare 2, inhand 4, srl 1, wam 5
    for figure in figures:
        assert figure in dom


def _arcube_tables(workdir):
    """The arcube target's tables (its run-index view, arcube_runs.csv, is rule all's)."""
    tables = comparable_tables(workdir)
    return {
        name: table
        for name, table in tables.items()
        if name.startswith("arcube") and name != "arcube_runs.csv"
    }


def test_a_killed_run_resumes_to_the_tables_of_an_uninterrupted_one(tiny_run, tmp_path):
    """SIGKILL to `make run` in the middle of a job, then `make run` again (the arcube target:
    the resume machinery is the same for every rule, and arcube needs no Drake)."""
    workdir = make_workdir(tmp_path / "killed", TINY)
    shutil.copy(REPO / "Makefile", workdir)
    venv = Path(sys.executable).parent.parent  # the tests' environment, not a new .venv
    make = ["make", "-C", str(workdir), "-o", str(venv / ".installed"), f"VENV={venv}", "run",
            "TARGETS=arcube"]  # fmt: skip
    first = subprocess.Popen(
        make, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    running = workdir / ".snakemake" / "incomplete"  # a marker per output of a running job
    deadline = time.monotonic() + 600  # a guard against a hung run, not a measurement
    while not any(running.glob("*")):
        assert first.poll() is None, "the run ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.05)
    os.killpg(first.pid, signal.SIGKILL)  # make, snakemake and the running jobs
    first.wait()
    assert (workdir / ".snakemake" / "locks").is_dir()  # what the killed run left
    second = subprocess.run(make, capture_output=True, text=True, timeout=1800)
    assert second.returncode == 0, second.stderr[-3000:]
    notes = [line for line in second.stderr.splitlines() if line.startswith("psr-workbench:")]
    assert len(notes) == 1 and "removed: left by a killed run" in notes[0]
    uninterrupted, resumed = _arcube_tables(tiny_run), _arcube_tables(workdir)
    assert sorted(uninterrupted) == sorted(resumed) and uninterrupted
    for name in uninterrupted:
        pd.testing.assert_frame_equal(uninterrupted[name], resumed[name], obj=name)
    assert not list((workdir / "results").rglob("*.tmp*"))
    assert not list((workdir / ".snakemake" / "locks").glob("*.lock"))


@pytest.mark.cluster
def test_cluster_generic_executor_gives_the_local_tables(tiny_run, tmp_path):
    """The arcube target through a fake scheduler: every sweep point is a cluster job."""
    workdir = make_workdir(tmp_path / "cluster", TINY)
    fake = REPO / "tests" / "fake_cluster"
    state = tmp_path / "jobs"
    result = run_snakemake(
        workdir,
        "arcube",
        "--executor",
        "cluster-generic",
        "--cluster-generic-submit-cmd",
        f"{sys.executable} {fake / 'submit.py'} {state}",
        "--cluster-generic-status-cmd",
        f"{sys.executable} {fake / 'status.py'} {state}",
        "--jobs",
        "2",
        "--cores",
        "2",
        "--seconds-between-status-checks",
        "1",
        "--latency-wait",
        "10",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    submitted = list(state.glob("*.exit"))
    assert len(submitted) == JOBS["arcube"]  # every point is a cluster job, nothing else
    assert all(p.read_text().strip() == "0" for p in submitted)
    properties = [line for p in state.glob("*.sh") for line in p.read_text().splitlines()]
    rules = {
        json.loads(line.split("=", 1)[1])["rule"]
        for line in properties
        if line.startswith("# properties =")
    }
    assert rules == {"arcube_trials"}  # tables and figures are localrules: Snakemake runs them
    local, cluster = _arcube_tables(tiny_run), _arcube_tables(workdir)
    assert sorted(local) == sorted(cluster) and local
    for name in local:
        pd.testing.assert_frame_equal(local[name], cluster[name], obj=name)

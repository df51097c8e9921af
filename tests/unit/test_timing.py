"""The run timing table from hand-written Snakemake benchmark files (psrcore.experiments.timing)."""

import os

import numpy as np
import pandas as pd
import pytest

from psrcore.exceptions import BenchmarkFileError
from psrcore.experiments.runs import read_benchmark
from psrcore.experiments.timing import (
    benchmark_jobs,
    list_schedule,
    read_benchmark_file,
    rule_timing,
    run_schedule,
    run_timing,
)

HEADER = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"


def _write(folder, relative, rows, end):
    """A benchmark file of ``rows`` (s, max_rss, cpu_time), modified (the job ended) at ``end``."""
    path = folder / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"{s}\t0:00:00\t{rss}\t1\t1\t1\t0\t0\t50\t{cpu}\n" for s, rss, cpu in rows]
    path.write_text(HEADER + "".join(lines))
    os.utime(path, (end, end))
    return path


@pytest.fixture
def benchmarks(tmp_path):
    """A run of 5 jobs of 4 rules on 2 cores, and a stale file of a rule no longer there."""
    folder = tmp_path / "benchmarks"
    _write(folder, "bench_tpsr.tsv", [(10.0, 100.5, 18.0)], end=1100.0)
    _write(folder, "wam_point/rank~20/seed~0.tsv", [(30.0, 500.0, 29.0)], end=1040.0)
    _write(folder, "wam_point/rank~20/seed~1.tsv", [(50.5, 700.25, "NA")], end=1060.5)
    _write(folder, "inhand_fig2c.tsv", [(0.5, "NA", "NA")], end=1070.0)
    # a benchmark with repeat(..., 2): the job ran twice, both runs took the time
    _write(folder, "srl_point/data~wam.tsv", [(2.0, 40.0, 1.5), (3.0, 60.0, 2.5)], end=1080.0)
    _write(folder, "old_rule/x.tsv", [(999.0, 1.0, 1.0)], end=5.0)
    return folder


RULES = ["bench_tpsr", "inhand_fig2c", "srl_point", "wam_point"]


def test_jobs_one_row_per_file_with_its_rule_and_interval(benchmarks):
    jobs = benchmark_jobs(benchmarks, rules=RULES).set_index("path")
    assert jobs.loc["wam_point/rank~20/seed~1.tsv", "rule"] == "wam_point"
    assert jobs.loc["bench_tpsr.tsv", "rule"] == "bench_tpsr"
    assert "old_rule/x.tsv" not in jobs.index  # not a rule of the workflow
    repeated = jobs.loc["srl_point/data~wam.tsv"]
    assert (repeated["wall_s"], repeated["cpu_s"], repeated["max_rss_mb"]) == (5.0, 4.0, 60.0)
    assert (repeated["start"], repeated["end"]) == (1075.0, 1080.0)
    assert np.isnan(jobs.loc["inhand_fig2c.tsv", "max_rss_mb"])  # ended before a sample
    assert len(benchmark_jobs(benchmarks)) == 6  # without a rule list: every file


def test_rule_table_sums_and_maxima(benchmarks):
    table = rule_timing(benchmark_jobs(benchmarks, rules=RULES)).set_index("rule")
    assert list(table.index) == ["wam_point", "bench_tpsr", "srl_point", "inhand_fig2c"]
    wam = table.loc["wam_point"]
    assert wam["jobs"] == 2
    assert wam["wall_s"] == 80.5 and wam["max_wall_s"] == 50.5
    assert wam["cpu_s"] == 29.0  # the job without a CPU sample counts 0
    assert wam["max_rss_mb"] == 700.25
    assert wam["job_time_share"] == pytest.approx(80.5 / 96.0)  # 10 + 80.5 + 5 + 0.5
    assert np.isnan(table.loc["inhand_fig2c", "cpu_s"])  # no job of the rule was sampled
    assert table["job_time_share"].sum() == pytest.approx(1.0)


def test_run_wall_time_from_earliest_start_to_latest_end(benchmarks):
    jobs = benchmark_jobs(benchmarks, rules=RULES)
    run = run_timing(jobs, cores=2)
    # starts: 1090, 1010, 1010, 1069.5, 1075; ends up to 1100
    assert run["wall_s"] == 90.0 and run["jobs"] == 5
    # union of the intervals: [1010, 1060.5], [1069.5, 1070], [1075, 1080], [1090, 1100]
    assert run["unbenchmarked_s"] == pytest.approx(90.0 - 66.0)
    assert run["job_s"] == 96.0 and run["cpu_s"] == 51.0  # 18 + 29 + 4
    assert run["longest_job"] == "wam_point/rank~20/seed~1.tsv" and run["longest_job_s"] == 50.5
    assert run["max_rss_mb"] == 700.25
    assert run["cpu_utilisation"] == pytest.approx(51.0 / (90.0 * 2))
    assert (run["started"], run["ended"]) == (
        "1970-01-01T00:16:50+00:00",
        "1970-01-01T00:18:20+00:00",
    )
    # tables written after the last benchmarked job end the run
    later = run_timing(jobs, cores=2, last_output=1120.0)
    assert (later["wall_s"], later["unbenchmarked_s"]) == (110.0, pytest.approx(44.0))
    assert run_timing(jobs, cores=2, last_output=1000.0)["wall_s"] == 90.0


def test_time_without_a_benchmarked_job_counts_overlaps_once():
    # nested [10, 20] in [0, 100]; [30, 150] overlaps it; [200, 210] after a gap of 50 s
    intervals = [(30.0, 150.0), (10.0, 20.0), (200.0, 210.0), (0.0, 100.0)]
    jobs = pd.DataFrame(
        {
            "rule": "r",
            "path": [f"r/{i}.tsv" for i in range(4)],
            "wall_s": [end - start for start, end in intervals],
            "cpu_s": 1.0,
            "max_rss_mb": 1.0,
            "start": [start for start, _ in intervals],
            "end": [end for _, end in intervals],
        }
    )
    run = run_timing(jobs, cores=4)
    assert run["wall_s"] == 210.0 and run["unbenchmarked_s"] == 50.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("", "empty"),
        (HEADER, "header only, no row"),
        ("s\th:m:s\tmax_rss\n1.0\t0:00:01\t5.0\n", "no column 'cpu_time'"),
        ("h:m:s\tmax_rss\tcpu_time\n0:00:01\t5.0\t1.0\n", "no column 's'"),
        ("s\tcpu_time\n1.0\t1.0\n", "no column 'max_rss'"),
        (HEADER + "abc\t0\t1\t1\t1\t1\t0\t0\t50\t1\n", "column 's' = abc, expected"),
        (HEADER + "-2.0\t0\t1\t1\t1\t1\t0\t0\t50\t1\n", "'s' = -2.0, expected wall seconds"),
    ],
)
def test_bad_benchmark_file_names_the_file_and_column(tmp_path, text, match):
    path = tmp_path / "benchmarks" / "wam_point" / "bad.tsv"
    path.parent.mkdir(parents=True)
    path.write_text(text)
    with pytest.raises(BenchmarkFileError, match=match) as error:
        read_benchmark_file(path)
    assert str(path) in str(error.value)
    with pytest.raises(BenchmarkFileError, match=match):  # the run index reads the same way
        read_benchmark(path)
    with pytest.raises(BenchmarkFileError, match=match):
        benchmark_jobs(tmp_path / "benchmarks")


def test_no_benchmark_file_is_no_run(tmp_path):
    with pytest.raises(BenchmarkFileError, match="no benchmark file"):
        run_timing(benchmark_jobs(tmp_path), cores=2)


@pytest.mark.parametrize("cores", [0, 1.5, True])
def test_cores_must_be_a_positive_integer(benchmarks, cores):
    with pytest.raises(ValueError, match=f"cores={cores!r} must be an integer >= 1"):
        run_timing(benchmark_jobs(benchmarks), cores=cores)


def test_a_list_schedule_replays_the_dag_on_any_core_count():
    # a -> c, b -> c, d alone: a 4 s, b 2 s, c 3 s, d 5 s (hand-scheduled below)
    durations, dependencies = [4.0, 2.0, 3.0, 5.0], [(), (), (0, 1), ()]
    assert list_schedule(durations, dependencies, cores=1) == 14.0  # the sum
    # 2 cores: a, b at 0; d at 2 (b ends); c at 4 (a ends) -> 7; d ends at 7
    assert list_schedule(durations, dependencies, cores=2) == 7.0
    assert list_schedule(durations, dependencies, cores=None) == 7.0  # the critical path a, c
    # a job of 2 threads waits for both cores: a (2 threads) first, then b and d, then c
    assert list_schedule(durations, dependencies, [2, 1, 1, 1], cores=2) == 4.0 + 5.0
    # a later job that fits runs beside one that waits for cores: d (1 thread) beside a
    assert list_schedule([4.0, 3.0, 1.0], [(), (), ()], [1, 2, 1], cores=2) == 4.0 + 3.0
    assert list_schedule([], [], cores=2) == 0.0
    table = run_schedule(durations, dependencies, [1] * 4, measured_wall_s=9.0)
    assert table["cores"].tolist() == ["1", "2", "16", "64", "unlimited"]
    assert table["simulated_wall_s"].tolist() == [14.0, 7.0, 7.0, 7.0, 7.0]
    assert (table["measured_wall_s"] == 9.0).all() and (table["jobs"] == 4).all()
    with pytest.raises(ValueError, match="job 0 depends on 1"):
        list_schedule([1.0, 1.0], [(1,), ()], cores=1)

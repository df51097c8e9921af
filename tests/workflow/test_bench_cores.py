"""benchmarks/bench_cores.py on the tiny config: two clean runs in copies, their speed-up."""

import json
import subprocess
import sys

import pytest
import yaml
from tiny_workflow import REPO, TINY

pytestmark = [pytest.mark.workflow]
BENCH = REPO / "benchmarks" / "bench_cores.py"


def _bench(tmp_path, *options):
    return subprocess.run(
        [sys.executable, str(BENCH), *options, "--output", str(tmp_path / "cores.json")],
        capture_output=True,
        text=True,
        timeout=1800,
    )


def test_runs_both_core_counts_from_clean_copies(tmp_path):
    config = tmp_path / "tiny.yaml"
    config.write_text(yaml.safe_dump(TINY))
    copies = tmp_path / "copies"
    copies.mkdir()
    options = ["--configfile", str(config), "--targets", "arcube", "--tmpdir", str(copies)]
    result = _bench(tmp_path, *options)
    assert result.returncode == 0, result.stderr[-3000:]
    bench = json.loads((tmp_path / "cores.json").read_text())
    assert bench["cores"] == [1, 2] and bench["targets"] == ["arcube"]
    one, two = bench["runs"]["1"], bench["runs"]["2"]
    assert bench["speedup"] == pytest.approx(one["wall_s"] / two["wall_s"])
    assert bench["meets_target"] == (bench["speedup"] >= 1.7)
    # the summary of every benchmark: the time on the more cores beside its target
    assert bench["seconds"] == two["wall_s"]
    assert bench["target_seconds"] == pytest.approx(one["wall_s"] / 1.7)
    trials = len(TINY["arcube"]["n_objects"]) * len(TINY["arcube"]["planners"])
    for cores, run in (1, one), (2, two):
        # each copy started clean: exactly the sweep's jobs, timed inside the measured run
        assert run["timing"]["cores"] == cores and run["timing"]["jobs"] == trials
        assert [r["rule"] for r in run["rules"]] == ["arcube_trials"]
        assert run["rules"][0]["jobs"] == trials
        assert run["timing"]["wall_s"] <= run["wall_s"]
        # at most `cores` jobs at a time (1 s: a file is written just after its job ends)
        assert run["timing"]["job_s"] <= cores * run["timing"]["wall_s"] + 1.0
        assert len(run["load_average_before"]) == len(run["load_average_after"]) == 3
    assert list(copies.iterdir()) == []  # the copies are gone


def test_cores_must_grow(tmp_path):
    result = _bench(tmp_path, "--cores", "2", "1")
    assert result.returncode != 0
    assert "cores=[2, 1]: expected [few, many] with 1 <= few < many" in result.stderr
    assert not (tmp_path / "cores.json").exists()


def test_a_failed_run_is_reported_and_writes_nothing(tmp_path):
    config = tmp_path / "bad.yaml"
    config.write_text(yaml.safe_dump({"arcube": {"trials": "ten"}}))
    result = _bench(tmp_path, "--configfile", str(config), "--targets", "arcube")
    assert result.returncode != 0
    assert "snakemake --cores 1 failed" in result.stderr and "['arcube']['trials']" in result.stderr
    assert not (tmp_path / "cores.json").exists()

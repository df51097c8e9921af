"""Operations: failing jobs log their tracebacks, kill and resume, provenance, config checks."""

import ast
import subprocess
import sys

import pytest
from tiny_workflow import REPO, TINY, make_workdir, run_snakemake

SCRIPTS = sorted((REPO / "workflow" / "scripts").glob("*.py"))


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.stem)
def test_every_script_logs_to_its_job_log(path):
    """Each script calls log_to_file(snakemake.log[0]) at module level (its exception hook)."""
    calls = [
        ast.unparse(node.value)
        for node in ast.parse(path.read_text()).body
        if isinstance(node, ast.Assign | ast.Expr) and isinstance(node.value, ast.Call)
    ]
    assert "log_to_file(snakemake.log[0])" in calls


def test_an_uncaught_exception_goes_into_the_log_with_its_traceback(tmp_path):
    log = tmp_path / "job.log"
    program = (
        "from psrcore.utils import log_to_file\n"
        f"log_to_file({str(log)!r})\n"
        "def fit():\n"
        "    raise KeyError('n_components')\n"
        "fit()\n"
    )
    result = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True)
    assert result.returncode == 1
    text = log.read_text()
    assert "CRITICAL psrcore: uncaught exception" in text
    assert "Traceback (most recent call last)" in text and "in fit" in text
    assert "KeyError: 'n_components'" in text
    assert "KeyError: 'n_components'" in result.stderr  # stderr still has it


@pytest.mark.workflow
def test_a_failing_job_leaves_its_traceback_in_its_log(tmp_path):
    workdir = make_workdir(tmp_path / "fail", TINY)
    # malformed inputs of the arcube summary: the script fails on them
    for n_objects in TINY["arcube"]["n_objects"]:
        for planner in TINY["arcube"]["planners"]:
            point = workdir / f"results/arcube/n_objects~{n_objects}/planner~{planner}/seed~0"
            point.mkdir(parents=True)
            (point / "trials.csv").write_text("a,b\n1,2\n")
    target = "results/tables/arcube_summary.csv"
    result = run_snakemake(workdir, "--cores", "1", target, "--allowed-rules", "arcube_summary")
    assert result.returncode != 0
    assert "results/logs/arcube_summary.log" in result.stderr + result.stdout
    text = (workdir / "results" / "logs" / "arcube_summary.log").read_text()
    assert "uncaught exception" in text and "Traceback (most recent call last)" in text
    assert "KeyError" in text and "summarise" in text
    assert not (workdir / target).exists()


FLAKY = """
config["resources"] = {
    "default": {"mem_mb": 100, "runtime": 5}, "flaky": {"mem_mb": 300, "runtime": 7}
}
include: "REPO/workflow/rules/resources.smk"

rule flaky:
    output: "done.txt"
    threads: 1
    resources: **get_resources("flaky")
    shell:
        "echo {resources.mem_mb} {resources.runtime} >> attempts.txt;"
        " if [ ! -e failed ]; then touch failed; exit 1; fi; touch {output}"

check_resource_keys(rule.name for rule in workflow.rules)
"""


@pytest.mark.workflow
def test_a_retried_job_asks_for_attempt_times_the_memory_and_time(tmp_path):
    (tmp_path / "Snakefile").write_text(FLAKY.replace("REPO", str(REPO)))
    result = run_snakemake(tmp_path, "--cores", "1", "--retries", "2")
    assert result.returncode == 0, result.stderr[-3000:]
    # the real get_resources of the workflow: attempt 1, then attempt 2 after the failure
    assert (tmp_path / "attempts.txt").read_text().split("\n")[:2] == ["300 7", "600 14"]

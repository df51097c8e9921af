"""Operations: failing jobs log their tracebacks, kill and resume, provenance, config checks."""

import ast
import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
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
include: "REPO/workflow/rules/cluster.smk"

rule flaky:
    output: "done.txt"
    threads: 1
    resources: **get_resources("flaky")
    shell:
        "echo {resources.mem_mb} {resources.runtime} >> attempts.txt;"
        " echo $PSR_WORKBENCH_ROOT > root.txt;"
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
    # what conda's pip expands in the environment files: the project of the rules
    assert (tmp_path / "root.txt").read_text().strip() == str(REPO)


ENVIRONMENTS = [REPO / "workflow/envs/psrcore.yaml", REPO / "envs_drake/environment.yaml"]


@pytest.mark.parametrize("environment", ENVIRONMENTS, ids=lambda p: p.parent.name)
@pytest.mark.parametrize("prefix", [".snakemake/conda", "shared/conda-envs"])
def test_the_conda_pip_section_installs_the_project_wherever_the_file_is_copied(
    tmp_path, monkeypatch, environment, prefix
):
    """--sdm conda without conda: deploy the file as Snakemake does, resolve it as pip does.

    Snakemake copies the file to <conda prefix>/<hash>.yaml (the default prefix or
    --conda-prefix); conda writes the pip section to a requirements file beside the copy and
    runs pip from that folder; pip expands ${VARIABLES} and resolves the editable path.
    """
    import shutil

    import yaml
    from pip._internal.network.session import PipSession
    from pip._internal.req.constructors import install_req_from_parsed_requirement
    from pip._internal.req.req_file import parse_requirements

    copy = tmp_path / prefix / "0123abcd.yaml"
    copy.parent.mkdir(parents=True)
    shutil.copy(environment, copy)
    spec = yaml.safe_load(copy.read_text())
    [pip] = [entry["pip"] for entry in spec["dependencies"] if isinstance(entry, dict)]
    requirements = copy.parent / "condaenv.requirements.txt"
    requirements.write_text("\n".join(pip) + "\n")
    monkeypatch.chdir(copy.parent)
    monkeypatch.setenv("PSR_WORKBENCH_ROOT", str(REPO))  # as workflow/rules/cluster.smk does
    parsed = list(parse_requirements(str(requirements), session=PipSession()))
    [editable] = [install_req_from_parsed_requirement(r) for r in parsed if r.is_editable]
    project = Path(editable.link.file_path).resolve()
    assert project == REPO and 'name = "psr-workbench"' in (project / "pyproject.toml").read_text()


RULE_FILES = [REPO / "workflow" / "Snakefile", *sorted((REPO / "workflow" / "rules").glob("*.smk"))]


@pytest.mark.parametrize("path", RULE_FILES, ids=lambda p: p.name)
def test_every_rule_explains_itself_in_one_line(path):
    """`snakemake --list-rules` shows a rule's docstring: every rule opens with one line."""
    lines = path.read_text().splitlines()
    for number, line in enumerate(lines):
        if line.startswith("rule "):
            docstring = lines[number + 1].strip()
            assert docstring.startswith('"""') and docstring.endswith('"""'), line
            assert len(docstring) > 10, line


BENCHMARKS = sorted((REPO / "benchmarks").glob("bench_*.py"))


@pytest.mark.parametrize("path", BENCHMARKS, ids=lambda p: p.stem)
def test_every_benchmark_is_a_function_its_command_line_calls(path):
    """``run(output, *, option=default, ...)`` (what workflow/scripts/bench.py calls); ``main``
    parses the command line into it (psrcore.utils.cli: the flags are run's keywords)."""
    body = ast.parse(path.read_text()).body
    functions = {node.name: node for node in body if isinstance(node, ast.FunctionDef)}
    arguments = functions["run"].args
    assert [argument.arg for argument in arguments.args] == ["output"]
    assert arguments.vararg is None and arguments.kwarg is None
    assert arguments.kwonlyargs and None not in arguments.kw_defaults  # every option has a default
    names = [node.id for node in ast.walk(functions["main"]) if isinstance(node, ast.Name)]
    assert "run" in names


def test_benchmark_rules_name_their_module_and_hold_no_path():
    """Each rule names its module and passes keyword options: no absolute path, no flags."""
    rules = (REPO / "workflow" / "rules" / "bench.smk").read_text()
    names = re.findall(r'^        benchmark="(\w+)",$', rules, flags=re.MULTILINE)
    assert len(names) == rules.count('"../scripts/bench.py"') == 6
    assert {f"{name}.py" for name in names} <= {path.name for path in BENCHMARKS}
    assert '"--' not in rules
    assert not [path.name for path in RULE_FILES if "workflow.basedir" in path.read_text()]


@pytest.mark.workflow
def test_a_benchmark_rule_runs_without_the_venv_on_path(tmp_path):
    """Snakemake started by path (.venv/bin/snakemake), the venv not activated."""
    workdir = make_workdir(tmp_path / "bare", TINY)
    bare = "/usr/bin:/bin"  # no interpreter with psrcore installed
    assert subprocess.run(["sh", "-c", "python -c 'import psrcore'"], env={"PATH": bare}).returncode
    target = "results/bench/arcube_planner.json"
    result = subprocess.run(
        [sys.executable, "-m", "snakemake", "--cores", "1", target],
        cwd=workdir,
        env={"PATH": bare, "HOME": str(tmp_path)},
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    bench = json.loads((workdir / target).read_text())
    assert bench["greedy_mi"]["max_abs_gain_difference_bits"] < 1e-9
    log = (workdir / "results" / "logs" / "bench_arcube.log").read_text()
    assert "bench_arcube_planner.run(output='results/bench/arcube_planner.json'," in log
    assert "n_objects=10," in log


@pytest.mark.workflow
def test_profiles_take_resources_from_config(tmp_path):
    slurm = yaml.safe_load((REPO / "workflow" / "profiles" / "slurm" / "config.yaml").read_text())
    assert slurm["executor"] == "slurm"
    workdir = make_workdir(tmp_path / "dry", TINY)
    result = run_snakemake(
        workdir,
        "--workflow-profile",
        str(REPO / "workflow" / "profiles" / "default"),
        "--dry-run",
        "--printshellcmds",
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "cpus_per_task=1" in result.stdout and "mem_mb=2000" in result.stdout
    assert Path(workdir / "results").exists() is False


@pytest.mark.workflow
def test_a_stale_lock_is_removed_and_a_live_one_left_alone(tmp_path):
    workdir = make_workdir(tmp_path / "locked", TINY)
    target = "results/tables/arcube_fig5_posterior.csv"
    locks = workdir / ".snakemake" / "locks"

    def lock():  # what Snakemake leaves when it is killed while making the target
        locks.mkdir(parents=True, exist_ok=True)
        (locks / "0.output.lock").write_text(f"{target}\n")

    lock()
    partial = workdir / "results" / "tables" / ".arcube_fig5_posterior.csv.tmp.x1.csv"
    partial.parent.mkdir(parents=True)
    partial.write_text("half")  # an atomic write the kill interrupted
    result = run_snakemake(workdir, "--cores", "1", target)
    assert result.returncode == 0, result.stderr[-3000:]
    notes = [line for line in result.stderr.splitlines() if line.startswith("psr-workbench:")]
    assert notes == [f"psr-workbench: the lock of {workdir.resolve()} is removed: left by a"
                     " killed run (no Snakemake process is alive here)"]  # fmt: skip
    assert (workdir / target).exists() and not partial.exists() and not list(locks.glob("*"))
    lock()
    alive = tmp_path / "bin" / "snakemake"  # a Snakemake process running in the directory
    alive.parent.mkdir()
    alive.write_text("#!/bin/sh\nsleep 60\n")
    alive.chmod(0o755)
    other = subprocess.Popen([str(alive)], cwd=workdir)
    try:
        result = run_snakemake(workdir, "--cores", "1", "--forcerun", "arcube_fig5", target)
    finally:
        other.kill()
        other.wait()
    assert result.returncode != 0 and "LockException" in result.stderr + result.stdout
    assert f"held by the running Snakemake process {other.pid}: left alone" in result.stderr
    assert (locks / "0.output.lock").exists()


def test_the_layout_is_the_catalogs():
    """Snakemake finds workflow/Snakefile from the repository and its default workflow profile
    beside it (profiles/default next to the Snakefile; tests/workflow/test_lint.py sees plain
    snakemake take it); the tiny config is .test/config/config.yaml."""
    assert (REPO / "workflow" / "Snakefile").is_file() and not (REPO / "Snakefile").exists()
    assert (REPO / "workflow" / "profiles" / "default" / "config.yaml").is_file()
    assert not (REPO / "profiles").exists()
    assert TINY == yaml.safe_load((REPO / ".test" / "config" / "config.yaml").read_text())
    catalog = yaml.safe_load((REPO / ".snakemake-workflow-catalog.yml").read_text())
    assert catalog["usage"]["software-stack-deployment"]["conda"] is True


DEPLOYING = """configfile: "config/config.yaml"


module psr:
    snakefile:
        "{snakefile}"
    config:
        config


use rule * from psr
"""


@pytest.mark.workflow
def test_the_workflow_deploys_as_a_module_from_another_folder(tmp_path):
    """Another workflow's Snakefile uses this one as a module: every rule, with the deploying
    folder's own config, plans from there (a dry run)."""
    (tmp_path / "workflow").mkdir()
    (tmp_path / "workflow" / "Snakefile").write_text(
        DEPLOYING.format(snakefile=REPO / "workflow" / "Snakefile")
    )
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(TINY))
    result = run_snakemake(tmp_path, "--dry-run", "--cores", "1", "--printshellcmds")
    assert result.returncode == 0, result.stderr[-3000:]
    for rule in ("compare_validate", "inhand_point", "srl_represent", "bench_tpsr", "all"):
        assert f"rule {rule}:" in result.stdout or f"localrule {rule}:" in result.stdout, rule
    assert not (tmp_path / "results").exists()


def _report_calls(text):
    """The argument text of every report(...) call, parentheses balanced."""
    calls, start = [], text.find("report(")
    while start >= 0:
        depth, end = 0, start + len("report")
        for end in range(start + len("report"), len(text)):
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            if depth == 0:
                break
        calls.append(text[start : end + 1])
        start = text.find("report(", end)
    return calls


@pytest.mark.parametrize("path", RULE_FILES[1:], ids=lambda p: p.name)
def test_every_report_entry_has_a_subcategory_and_labels(path):
    """README.md (Report): subcategories are the paper's figures and tables, labels the sweep."""
    for call in _report_calls(path.read_text()):
        for keyword in ("caption=", "category=", "subcategory=", "labels="):
            assert keyword in call, (path.name, keyword, call[:80])

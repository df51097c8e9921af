"""The SLURM profile: its environment, and the tiny workflow on a one-node Slurm cluster.

The cluster (tests/slurm/start_cluster.sh: Debian's slurmctld, slurmd and munge, no slurmdbd)
needs root and the packages that .ci/run installs; without them the cluster tests skip. The
executor asks ``squeue`` for the jobs' states (finished jobs stay listed for MinJobAge).
"""

import math
import os
import shutil
import subprocess

import pandas as pd
import pytest
from snakemake.profiles import ProfileConfigFileParser
from tiny_workflow import REPO, TINY, comparable_tables, make_workdir, run_snakemake

PROFILE = REPO / "workflow" / "profiles" / "slurm" / "config.yaml"
SCRIPTS = REPO / "tests" / "slurm"
# the test cluster's partition (not its default: a job without it is refused) and an account
PARTITION, ACCOUNT = "psr-ci", "psr-ci-account"
# a rule that holds HOG_MB: over the memory of attempt 1, under that of attempt 2 (x 2); the
# job's step also holds Snakemake itself (about 450 MB with this workflow)
HOG = {"mem_mb": 1200, "runtime": 5}
HOG_MB = 1400
HOG_RULE = f"""
rule memory_hog:
    \"\"\"Holds {HOG_MB} MB for 3 seconds.\"\"\"
    output:
        "results/memory_hog.txt",
    threads: 1
    resources:
        **get_resources("memory_hog"),
    run:
        hog = b"x" * ({HOG_MB} << 20)  # held while the shell sleeps
        shell("sleep 3 && touch {{output}}")
"""
CONFIG = {**TINY, "resources": {"default": {"mem_mb": 2000, "runtime": 30}, "memory_hog": HOG}}
ARCUBE_POINTS = math.prod(len(TINY["arcube"][axis]) for axis in ("n_objects", "planners", "seeds"))


def test_the_profile_takes_partition_and_account_from_sbatchs_environment(monkeypatch):
    monkeypatch.delenv("SBATCH_PARTITION", raising=False)
    monkeypatch.delenv("SBATCH_ACCOUNT", raising=False)
    with PROFILE.open() as stream:
        unset = ProfileConfigFileParser().parse(stream)
    assert unset["executor"] == "slurm" and unset["default-resources"] == []
    monkeypatch.setenv("SBATCH_PARTITION", "all")  # a Python built-in: quoted
    monkeypatch.setenv("SBATCH_ACCOUNT", "my-lab")
    with PROFILE.open() as stream:
        resources = ProfileConfigFileParser().parse(stream)["default-resources"]
    assert resources == ["slurm_partition='all'", "slurm_account='my-lab'"]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A one-node Slurm cluster on localhost for this module's tests: its state folder."""
    if os.geteuid() != 0:
        pytest.skip("starting munged, slurmctld and slurmd needs root")
    commands = ("munged", "slurmctld", "slurmd", "sbatch", "squeue")
    missing = [name for name in commands if shutil.which(name) is None]
    if missing:
        pytest.skip(
            f"Slurm is not installed (no {', '.join(missing)}): apt-get install slurmctld"
            " slurmd slurm-client munge, as .ci/run does"
        )
    state = tmp_path_factory.mktemp("slurm")
    started = subprocess.run(
        [SCRIPTS / "start_cluster.sh", state, PARTITION],
        capture_output=True,
        text=True,
        timeout=120,
    )
    if started.returncode == 2:  # a Slurm configuration of this machine's own
        pytest.skip(started.stderr.strip())
    assert started.returncode == 0, started.stderr
    yield state
    subprocess.run([SCRIPTS / "stop_cluster.sh", state], timeout=300, check=True)


def _workdir(root):
    """A copy of the workflow with CONFIG and the memory_hog rule."""
    workdir = make_workdir(root, CONFIG)
    (workdir / "workflow" / "rules" / "memory_hog.smk").write_text(HOG_RULE)
    return workdir


def _run_on_slurm(workdir, *targets):
    """Snakemake with the SLURM profile, the test cluster's partition and account."""
    return run_snakemake(
        workdir,
        "--workflow-profile",
        "workflow/profiles/slurm",
        "--slurm-status-command",
        "squeue",
        "--slurm-init-seconds-before-status-checks",
        "1",
        "--latency-wait",
        "5",
        *targets,
        timeout=900,
        env={"SBATCH_PARTITION": PARTITION, "SBATCH_ACCOUNT": ACCOUNT},
    )


def _jobs(comment):
    """The cluster's jobs whose comment (the executor's ``rule_<name>...``) starts so."""
    fields = {"id": "%i", "comment": "%k", "state": "%T", "mem": "%m", "time_limit": "%l"}
    fields |= {"partition": "%P", "account": "%a"}
    listed = subprocess.run(
        ["squeue", "--states=all", "--noheader", f"--format={'|'.join(fields.values())}"],
        capture_output=True,
        text=True,
        check=True,
    )
    jobs = pd.DataFrame([line.split("|") for line in listed.stdout.splitlines()], columns=[*fields])
    jobs = jobs[jobs["comment"].str.startswith(comment)]
    return jobs.astype({"id": int}).sort_values("id").reset_index(drop=True)


@pytest.mark.slurm
def test_every_sweep_point_is_a_slurm_job_and_the_tables_are_the_local_ones(cluster, tmp_path):
    local = _workdir(tmp_path / "local")
    ran = run_snakemake(local, "--cores", "2", "arcube")
    assert ran.returncode == 0, ran.stderr[-3000:]
    workdir = _workdir(tmp_path / "slurm")
    result = _run_on_slurm(workdir, "arcube")
    assert result.returncode == 0, result.stderr[-3000:]
    trials = _jobs("rule_arcube_trials")
    assert len(trials) == ARCUBE_POINTS and (trials["state"] == "COMPLETED").all()
    assert set(trials["partition"]) == {PARTITION} and set(trials["account"]) == {ACCOUNT}
    assert _jobs("rule_arcube_").equals(trials)  # summary and figures are localrules
    expected, tables = comparable_tables(local), comparable_tables(workdir)
    assert sorted(tables) == sorted(expected) and "arcube_trials.csv" in tables
    for name in expected:
        pd.testing.assert_frame_equal(tables[name], expected[name], obj=name)


@pytest.mark.slurm
def test_a_job_over_its_memory_is_killed_and_resubmitted_with_twice_as_much(cluster, tmp_path):
    workdir = _workdir(tmp_path / "hog")
    result = _run_on_slurm(workdir, "results/memory_hog.txt")
    assert result.returncode == 0, result.stderr[-3000:]
    attempts = _jobs("rule_memory_hog")
    assert list(attempts["state"]) == ["FAILED", "COMPLETED"]
    mem_mb = HOG["mem_mb"]
    assert list(attempts["mem"]) == [f"{mem_mb}M", f"{2 * mem_mb}M"]
    assert list(attempts["time_limit"]) == [f"{HOG['runtime']}:00", f"{2 * HOG['runtime']}:00"]
    # killed by Slurm (jobacct_gather's OverMemoryKill), not by a failure of its own
    first = attempts["id"][0]
    log = workdir / ".snakemake" / "slurm_logs" / "rule_memory_hog" / f"{first}.log"
    assert "exceeded memory limit" in log.read_text()

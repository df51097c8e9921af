"""Benchmark: speed-up of the default run on 2 cores over 1 core (issue 18, item 4).

Copies the workflow (``workflow/`` with its ``Snakefile``, ``benchmarks/``, ``config/`` and the
Drake rules' conda file) twice into a temporary folder and, one after the other, runs
``snakemake <targets> --cores N`` from a clean ``results/`` in each with the local profile
(``workflow/profiles/default``, as ``make run`` does): first with ``--cores 1``, then with
``--cores 2`` (``--cores A B``). The speed-up is the wall time of the first over that of the
second, timed around each ``snakemake`` process. Beside it: the load average before and after
each run (other work on the machine slows the runs unevenly) and each copy's own timing from
its jobs' benchmark files (:mod:`psrcore.experiments.timing`: per rule, and the run's CPU use, up to
its newest file).
Target: speed-up >= 1.7 on a quiet machine. The copies are removed afterwards. The summary
(``seconds``, ``target_seconds``, ``meets_target``) is the wall time on the more cores beside
the time that speed-up gives (the wall time on the fewer over 1.7).

``configfile`` (for a smaller config than the default, e.g. the tests' tiny one) and
``config`` go to both runs as ``snakemake`` takes them: merged over the copy's
``config/config.yaml``.

Usage: ``run(output, cores=..., ...)``, or
       python benchmarks/bench_cores.py --output results/bench/cores.json
       python benchmarks/bench_cores.py --configfile tiny.yaml --targets arcube --output x.json
"""

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from psrcore.experiments.timing import benchmark_jobs, rule_timing, run_timing
from psrcore.utils import save_json
from psrcore.utils.cli import call_from_command_line

REPO = Path(__file__).resolve().parents[1]
TARGET_SPEEDUP = 1.7
# what a run of the workflow needs besides the installed packages
COPIED = ("workflow", "benchmarks", "config", "envs_drake/environment.yaml")


def copy_workflow(destination):
    """A copy of the workflow in ``destination`` (created), with no ``results/``."""
    for name in COPIED:
        source, target = REPO / name, destination / name
        target.parent.mkdir(parents=True, exist_ok=True)
        if source.is_dir():
            shutil.copytree(source, target)
        else:
            shutil.copy2(source, target)
    return destination


def run_workflow(workdir, cores, arguments, log_path):
    """Wall seconds of one ``snakemake --cores cores`` run in ``workdir``; its output to a log."""
    bin_folder = Path(sys.executable).parent  # the jobs' scripts run with this interpreter
    env = {**os.environ, "PATH": f"{bin_folder}{os.pathsep}{os.environ['PATH']}"}
    profile = ["--workflow-profile", "workflow/profiles/default"]
    command = [sys.executable, "-m", "snakemake", *profile, "--cores", str(cores), *arguments]
    with open(log_path, "w") as log:
        start = time.perf_counter()
        result = subprocess.run(command, cwd=workdir, env=env, stdout=log, stderr=log)
        wall = time.perf_counter() - start
    if result.returncode != 0:
        tail = Path(log_path).read_text()[-3000:]
        raise RuntimeError(f"snakemake --cores {cores} failed ({result.returncode}):\n{tail}")
    return wall


def timed_run(root, cores, arguments):
    """One clean run on ``cores`` cores: wall time, load average, the copy's own timing."""
    workdir = copy_workflow(root / f"cores{cores}")
    before = os.getloadavg()
    wall = run_workflow(workdir, cores, arguments, root / f"cores{cores}.log")
    after = os.getloadavg()
    results = workdir / "results"
    jobs = benchmark_jobs(results / "benchmarks")
    last_file = max(path.stat().st_mtime for path in results.rglob("*") if path.is_file())
    print(f"--cores {cores}: {wall:.1f} s (load average {before[0]:.2f} -> {after[0]:.2f})")
    return {
        "wall_s": wall,
        "load_average_before": list(before),
        "load_average_after": list(after),
        "timing": run_timing(jobs, cores, last_output=last_file),
        "rules": rule_timing(jobs).to_dict(orient="records"),
    }


def run(output, *, cores=(1, 2), targets=(), configfile=(), config=(), tmpdir=None):
    """Time two clean runs of the workflow, on ``cores[0]`` then ``cores[1]`` cores; write the
    JSON to ``output``.

    Parameters
    ----------
    output : str or Path
        JSON file to write.
    cores : pair of int
        The fewer and the more cores, ``1 <= few < many``.
    targets : sequence of str
        Targets of both runs (none: rule all).
    configfile : sequence of str
        Config files of both runs, as ``snakemake --configfile`` takes them.
    config : sequence of str
        ``KEY=VALUE`` of both runs, as ``snakemake --config`` takes them.
    tmpdir : str, optional
        Where the two copies go (default: the system's temporary folder).

    Returns
    -------
    dict
        What was written: the summary, ``runs`` (per core count: wall time, load average, the
        copy's timing), ``speedup`` and its target.
    """
    few, many = cores
    if not 1 <= few < many:
        raise ValueError(f"cores={list(cores)}: expected [few, many] with 1 <= few < many")
    arguments = [*targets]
    if configfile:
        arguments += ["--configfile", *(str(Path(path).resolve()) for path in configfile)]
    if config:
        arguments += ["--config", *config]
    with tempfile.TemporaryDirectory(prefix="bench_cores.", dir=tmpdir) as root:
        runs = {str(n): timed_run(Path(root), n, arguments) for n in (few, many)}
    speedup = runs[str(few)]["wall_s"] / runs[str(many)]["wall_s"]
    result = {
        "seconds": runs[str(many)]["wall_s"],
        "target_seconds": runs[str(few)]["wall_s"] / TARGET_SPEEDUP,
        "meets_target": speedup >= TARGET_SPEEDUP,
        "targets": list(targets) or ["all"],
        "configfile": list(configfile),
        "config": list(config),
        "cores": [few, many],
        "cpu_count": os.cpu_count(),
        "runs": runs,
        "speedup": speedup,
        "target_speedup": TARGET_SPEEDUP,
    }
    save_json(output, result)
    print(f"speed-up --cores {many} over --cores {few}: {speedup:.2f} (target >= 1.7)")
    return result


def main(argv=None):
    """The command line: each option of :func:`run` as a flag (left out: its default)."""
    call_from_command_line(run, argv, __doc__.splitlines()[0])


if __name__ == "__main__":
    main()

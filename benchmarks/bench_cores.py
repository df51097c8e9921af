"""Benchmark: speed-up of the default run on 2 cores over 1 core (issue 18, item 4).

Copies the workflow (``Snakefile``, ``workflow/``, ``benchmarks/``, ``config/`` and the Drake
rules' conda file) twice into a temporary folder and, one after the other, runs
``snakemake <targets> --cores N`` from a clean ``results/`` in each with the local profile
(``workflow/profiles/default``, as ``make run`` does): first with ``--cores 1``, then with
``--cores 2`` (``--cores A B``). The speed-up is the wall time of the first over that of the
second, timed around each ``snakemake`` process. Beside it: the load average before and after
each run (other work on the machine slows the runs unevenly) and each copy's own timing from
its jobs' benchmark files (:mod:`psrcore.utils.timing`: per rule, and the run's CPU use, up to
its newest file).
Target: speed-up >= 1.7 on a quiet machine. The copies are removed afterwards.

``--configfile`` (for a smaller config than the default, e.g. the tests' tiny one) and
``--config`` go to both runs as ``snakemake`` takes them: merged over the copy's
``config/config.yaml``.

Usage: python benchmarks/bench_cores.py --output results/bench/cores.json
       python benchmarks/bench_cores.py --configfile tiny.yaml --targets arcube --output x.json
"""

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from psrcore.utils import save_json
from psrcore.utils.timing import benchmark_jobs, rule_timing, run_timing

REPO = Path(__file__).resolve().parents[1]
TARGET_SPEEDUP = 1.7
# what a run of the workflow needs besides the installed packages
COPIED = ("Snakefile", "workflow", "benchmarks", "config", "envs_drake/environment.yaml")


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


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cores", type=int, nargs=2, default=[1, 2], metavar=("FEW", "MANY"))
    parser.add_argument("--targets", nargs="*", default=[], help="default: rule all")
    parser.add_argument("--configfile", nargs="*", default=[], help="as snakemake's, both runs")
    parser.add_argument("--config", nargs="*", default=[], help="KEY=VALUE, as snakemake's")
    parser.add_argument("--tmpdir", default=None, help="where the two copies go")
    parser.add_argument("--output", required=True, help="JSON file to write")
    args = parser.parse_args(argv)
    few, many = args.cores
    if not 1 <= few < many:
        parser.error(f"--cores {few} {many}: expected 1 <= FEW < MANY")
    arguments = [*args.targets]
    if args.configfile:
        arguments += ["--configfile", *(str(Path(path).resolve()) for path in args.configfile)]
    if args.config:
        arguments += ["--config", *args.config]
    with tempfile.TemporaryDirectory(prefix="bench_cores.", dir=args.tmpdir) as root:
        runs = {str(cores): timed_run(Path(root), cores, arguments) for cores in (few, many)}
    speedup = runs[str(few)]["wall_s"] / runs[str(many)]["wall_s"]
    save_json(
        args.output,
        {
            "targets": args.targets or ["all"],
            "configfile": args.configfile,
            "config": args.config,
            "cores": [few, many],
            "cpu_count": os.cpu_count(),
            "runs": runs,
            "speedup": speedup,
            "target_speedup": TARGET_SPEEDUP,
            "meets_target": speedup >= TARGET_SPEEDUP,
        },
    )
    print(f"speed-up --cores {many} over --cores {few}: {speedup:.2f} (target >= 1.7)")


if __name__ == "__main__":
    main()

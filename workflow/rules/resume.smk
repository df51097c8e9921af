# Resuming after a killed run. A run killed with SIGKILL (kill -9, the OOM killer, a lost
# session) leaves its lock in .snakemake/locks/ and the next run stops with Snakemake's
# LockException. Before any job, the main Snakemake process looks for a Snakemake process
# alive in this directory: if there is none, the lock is stale and is removed (with the
# temporary files of interrupted writes, psrcore.utils.atomic_path), in one line of output;
# if there is one, its lock is left alone and Snakemake refuses to run, as it should. The
# default profile's rerun-incomplete then reruns the interrupted jobs.
import os
import sys
from pathlib import Path

LOCK_DIR = Path(".snakemake", "locks")


def _snakemake_argv(argv):
    """Whether a command line runs Snakemake (its script, or python -m snakemake)."""
    names = [Path(arg).name for arg in argv[:2]]
    return "snakemake" in names or argv[1:3] == ["-m", "snakemake"]


def live_snakemake_processes(directory):
    """Pids of other Snakemake processes whose working directory may be ``directory``.

    A process whose working directory cannot be read (another user's) counts: it may be
    running here. None where /proc is missing (nothing can be told).
    """
    proc = Path(os.sep, "proc")  # the process table of Linux
    if not proc.is_dir():
        return None
    ours = {os.getpid(), os.getppid()}
    found = []
    for entry in proc.iterdir():
        if not entry.name.isdigit() or int(entry.name) in ours:
            continue
        try:
            argv = (entry / "cmdline").read_bytes().decode(errors="replace").split("\0")
            if not _snakemake_argv(argv):
                continue
            cwd = Path(os.readlink(entry / "cwd"))
        except FileNotFoundError:
            continue  # ended meanwhile
        except PermissionError:
            found.append(int(entry.name))
            continue
        if cwd == directory:
            found.append(int(entry.name))
    return sorted(found)


def clear_stale_lock(directory):
    """Remove the lock of a killed run in ``directory``; leave a live run's lock alone."""
    locks = sorted((directory / LOCK_DIR).glob("*.lock"))
    if not locks:  # Snakemake may leave the folder itself, empty
        return
    alive = live_snakemake_processes(directory)
    if alive is None:
        message = (
            "cannot tell whether it is stale (no /proc); `snakemake --unlock` if it is"
        )
    elif alive:
        message = f"held by the running Snakemake process {alive[0]}: left alone"
    else:
        for partial in Path(directory, "results").rglob(".*.tmp.*"):
            partial.unlink(missing_ok=True)  # an interrupted atomic write
        for lock in locks:
            lock.unlink()
        message = "removed: left by a killed run (no Snakemake process is alive here)"
    print(f"psr-workbench: the lock of {directory} is {message}", file=sys.stderr)


# the main process only (jobs of the cluster executors re-read this file with --nolock),
# before Snakemake takes its lock
if workflow.is_main_process and "--nolock" not in sys.argv:
    clear_stale_lock(Path.cwd().resolve())

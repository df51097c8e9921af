"""What a job records of itself: the parameters it ran with and the provenance of its code.

A sweep point's job writes ``params.json`` (:func:`save_run_params`: its parameters and
:func:`job_provenance`, the git commit, dirty flag and a hash of the psrcore and envs_drake
sources it imported); :func:`build_info` is the run's commit and package versions. The run
index (:mod:`psrcore.experiments.runs`) reads them.
"""

import hashlib
import json
import platform
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np

from psrcore.utils.io import save_json

PACKAGES = (
    "psr-workbench",
    "numpy",
    "scipy",
    "scikit-learn",
    "pandas",
    "matplotlib",
    "snakemake",
    "drake",
)


def plain(value):
    """JSON fallback: numpy scalars and arrays to Python, anything else to its ``str``."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return str(value)


def save_run_params(path, params, threads=None):
    """Write the resolved parameters of one job as JSON (atomically).

    Parameters
    ----------
    path : str or Path
        Destination, by convention ``results/<experiment>/<point>/params.json``.
    params : mapping
        Everything the job was given through Snakemake ``params:`` (``snakemake.params``
        works: any object with ``items()``).
    threads : int, optional
        Threads the job ran with.
    """
    resolved = json.loads(json.dumps(dict(params.items()), default=plain, sort_keys=True))
    save_json(path, {"params": resolved, "threads": threads, "provenance": job_provenance()})


# the folder that holds the psrcore and envs_drake packages (the project, for an editable install)
SOURCE_ROOT = Path(__file__).resolve().parents[2]
SOURCE_PACKAGES = ("psrcore", "envs_drake")


def _file_hash(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def source_hash(sources):
    """One hash of ``{relative path: file hash}`` (order-independent), 16 hex digits."""
    text = json.dumps(sorted(sources.items()))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def imported_sources(root=SOURCE_ROOT, packages=SOURCE_PACKAGES):
    """``{path relative to root: sha256 prefix}`` of every imported module of ``packages``."""
    sources = {}
    for name, module in list(sys.modules.items()):
        origin = getattr(module, "__file__", None)
        if name.split(".")[0] in packages and origin and Path(origin).suffix == ".py":
            path = Path(origin).resolve()
            if path.is_relative_to(root):
                sources[path.relative_to(root).as_posix()] = _file_hash(path)
    return dict(sorted(sources.items()))


def job_provenance(root=SOURCE_ROOT, packages=SOURCE_PACKAGES):
    """What a job's results were computed with, recorded when it writes them.

    Returns
    -------
    dict
        ``git_commit`` and ``git_dirty`` of the tree that holds the imported psrcore
        (``"unknown"`` outside git), ``sources`` (:func:`imported_sources`: every psrcore and
        envs_drake module the job imported, by path, with its file hash) and ``source_hash``
        (:func:`source_hash` of them).
    """
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--untracked-files=no") if commit else None
    sources = imported_sources(root, packages)
    return {
        "git_commit": commit or "unknown",
        "git_dirty": bool(status) if status is not None else "unknown",
        "sources": sources,
        "source_hash": source_hash(sources),
    }


def changed_sources(provenance, root=SOURCE_ROOT):
    """The recorded source files whose content differs now (or that are gone), sorted."""
    changed = []
    for relative, recorded in provenance["sources"].items():
        path = Path(root) / relative
        if not path.is_file() or _file_hash(path) != recorded:
            changed.append(relative)
    return changed


def _git(root, *args):
    try:
        result = subprocess.run(
            ["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return result.stdout.strip() if result.returncode == 0 else None


def build_info(root="."):
    """Git commit and package versions of this build; ``"unknown"`` where there is no git.

    Returns
    -------
    dict
        ``git_commit`` (40 hex digits or ``"unknown"``), ``git_dirty`` (bool, or
        ``"unknown"``), ``python`` and ``versions`` (distribution name -> version or
        ``"not installed"``).
    """
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--untracked-files=no") if commit else None
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "not installed"
    return {
        "git_commit": commit or "unknown",
        "git_dirty": bool(status) if status is not None else "unknown",
        "python": platform.python_version(),
        "versions": versions,
    }

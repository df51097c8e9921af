"""Atomic, pickle-free file writes: ``.npz`` arrays with JSON sidecars.

Every writer goes through :func:`atomic_path`: data are written to a temporary
file in the destination directory and renamed into place only when complete,
so an interrupted job never leaves a file that looks finished.
"""

import contextlib
import json
import os
import platform
import tempfile
from pathlib import Path

import numpy as np


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to ``path``; rename it to ``path`` on success.

    On an exception the temporary file is removed and ``path`` is untouched. The finished
    file has the permissions a plain ``open(path, "w")`` would give (``0o666`` less the
    umask), not the owner-only ``0o600`` of ``mkstemp``, so that a group sharing a project
    folder can read ``results/``.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # keep the suffix so writers that infer the format from it (matplotlib) still work
    handle, tmp_name = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.name}.tmp.", suffix=path.suffix
    )
    os.close(handle)
    tmp_path = Path(tmp_name)
    try:
        yield tmp_path
        # a writer may have replaced the file, so the mode is set on what is there now
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


def _umask():
    """The process umask (read by setting it and putting it back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _package_versions():
    from importlib.metadata import PackageNotFoundError, version

    versions = {"python": platform.python_version()}
    for name in ("psr-workbench", "numpy", "scipy", "scikit-learn", "pandas"):
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = None
    return versions


def save_json(path, data):
    """Write ``data`` as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")


def load_json(path):
    """Read a JSON file."""
    return json.loads(Path(path).read_text())


def save_npz(path, arrays, metadata=None):
    """Save ``arrays`` to ``path`` (``.npz``) and a ``.json`` sidecar, atomically.

    Parameters
    ----------
    path : str or Path
        Destination ending in ``.npz``.
    arrays : dict of str to array_like
        Arrays to store. Object arrays are refused: they would need pickle.
    metadata : dict, optional
        JSON-serialisable description (config, seed, ...). Package versions are
        added under ``"versions"``.
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"path={str(path)!r} must end in '.npz'")
    checked = {}
    for name, value in arrays.items():
        array = np.asarray(value)
        if array.dtype == object:
            raise TypeError(f"array {name!r} has dtype object, which needs pickle")
        checked[name] = array
    sidecar = {"arrays": sorted(checked), "metadata": metadata or {}}
    sidecar["versions"] = _package_versions()
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as stream:
            np.savez_compressed(stream, **checked)
    save_json(path.with_suffix(".json"), sidecar)


def load_npz(path):
    """Load arrays saved by :func:`save_npz`; returns ``(arrays, sidecar)``."""
    path = Path(path)
    with np.load(path, allow_pickle=False) as data:
        arrays = {name: data[name] for name in data.files}
    sidecar_path = path.with_suffix(".json")
    sidecar = load_json(sidecar_path) if sidecar_path.exists() else {}
    return arrays, sidecar

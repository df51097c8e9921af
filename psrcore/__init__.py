"""psrcore: learning, filtering and planning with predictive state representations.

Subpackages follow the one-way layering of ``ARCHITECTURE.md``: data and kernels,
learners, planners (:mod:`psrcore.planning`), domains (:mod:`psrcore.domains`) and
experiment drivers (:mod:`psrcore.experiments`), with shared plumbing in
:mod:`psrcore.utils`. psrcore never imports pydrake or snakemake.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("psr-workbench")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = ["__version__"]

"""Cap BLAS/OpenMP thread pools to the cores a job was given."""

import numbers

from threadpoolctl import threadpool_limits


def limit_blas_threads(threads):
    """Return a context manager limiting BLAS and OpenMP pools to ``threads``.

    Workflow scripts wrap their work in ``with limit_blas_threads(snakemake.threads):``
    so that ``snakemake --cores N`` is never oversubscribed.
    """
    if isinstance(threads, bool) or not isinstance(threads, numbers.Integral):
        raise TypeError(f"threads={threads!r} must be an integer")
    if threads < 1:
        raise ValueError(f"threads={threads} must be >= 1")
    return threadpool_limits(limits=int(threads))

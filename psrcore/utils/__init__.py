"""Plumbing shared by every experiment: randomness, files, threads and tables."""

from psrcore.utils.io import atomic_path, load_json, load_npz, save_json, save_npz
from psrcore.utils.logs import log_progress, log_to_file, progress_bar
from psrcore.utils.provenance import build_info, save_run_params
from psrcore.utils.random import make_rng
from psrcore.utils.tables import write_table
from psrcore.utils.threads import limit_blas_threads

__all__ = [
    "atomic_path",
    "build_info",
    "limit_blas_threads",
    "load_json",
    "log_progress",
    "log_to_file",
    "load_npz",
    "make_rng",
    "progress_bar",
    "save_json",
    "save_npz",
    "save_run_params",
    "write_table",
]

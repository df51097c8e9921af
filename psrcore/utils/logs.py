"""Logging set-up for workflow scripts: one log file per job."""

import logging
import sys


def log_to_file(path, level=logging.INFO):
    """Send psrcore's log records (and warnings) to ``path``, replacing earlier handlers.

    An exception that ends the process from here on is written to ``path`` too, with its
    traceback (Snakemake points a failed job's user at its log file), and still reaches
    stderr as usual.
    """
    logging.basicConfig(
        filename=path,
        filemode="w",
        level=level,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        force=True,
    )
    logging.captureWarnings(True)
    sys.excepthook = _log_uncaught
    return logging.getLogger("psrcore")


def _log_uncaught(kind, error, traceback):
    """``sys.excepthook``: the uncaught exception into the job log, then the default hook."""
    logging.getLogger("psrcore").critical("uncaught exception", exc_info=(kind, error, traceback))
    sys.__excepthook__(kind, error, traceback)


class _LogStream:
    """File-like target for tqdm: each refresh becomes one record of the job log."""

    def __init__(self, logger):
        self.logger = logger

    def write(self, text):
        for line in text.replace("\r", "\n").split("\n"):
            if line.strip():
                self.logger.info(line.strip())

    def flush(self):
        pass


def progress_bar(total, desc, mininterval=10.0, logger=None):
    """A tqdm bar that writes to the job log (at most one line per ``mininterval`` seconds).

    Parameters
    ----------
    total : int
        Number of steps.
    desc : str
        Label in front of the bar.
    mininterval : float
        Seconds between log lines; the first and the last state are always written.
    logger : logging.Logger, optional
        Destination; default ``psrcore.progress``.
    """
    from tqdm import tqdm

    stream = _LogStream(logger or logging.getLogger("psrcore.progress"))
    return tqdm(total=total, desc=desc, file=stream, mininterval=mininterval, ascii=True, ncols=80)


def log_progress(desc, mininterval=10.0):
    """A ``progress(step, total)`` callback (as psrcore's long loops take) backed by tqdm."""
    bars = []

    def progress(step, total):
        if not bars:
            bars.append(progress_bar(total, desc, mininterval))
        bars[0].update(step - bars[0].n)
        if step >= total:
            bars[0].close()

    return progress

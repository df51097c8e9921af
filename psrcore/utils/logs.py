"""Logging set-up for workflow scripts: one log file per job."""

import logging


def log_to_file(path, level=logging.INFO):
    """Send psrcore's log records (and warnings) to ``path``, replacing earlier handlers."""
    logging.basicConfig(
        filename=path,
        filemode="w",
        level=level,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
        force=True,
    )
    logging.captureWarnings(True)
    return logging.getLogger("psrcore")

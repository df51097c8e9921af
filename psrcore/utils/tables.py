"""Tidy CSV tables with a Markdown rendering beside them."""

from pathlib import Path

import pandas as pd

from psrcore.utils.io import atomic_path


def write_table(frame, csv_path, md_path=None, float_format="%.6g"):
    """Write ``frame`` as CSV and, optionally, as a Markdown table, atomically.

    Parameters
    ----------
    frame : pandas.DataFrame
        The table; written without its index.
    csv_path : str or Path
        CSV destination.
    md_path : str or Path, optional
        Markdown destination (a GitHub pipe table).
    float_format : str
        printf-style format for floats in both renderings.
    """
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"frame must be a pandas.DataFrame, got {type(frame).__name__}")
    with atomic_path(csv_path) as tmp:
        frame.to_csv(tmp, index=False, float_format=float_format)
    if md_path is not None:
        text = frame.to_markdown(index=False, floatfmt=float_format.lstrip("%"))
        with atomic_path(md_path) as tmp:
            Path(tmp).write_text(text + "\n")


def prepend_columns(table, columns):
    """Insert constant ``columns`` (name -> value) at the front of ``table``, in order."""
    for position, (name, value) in enumerate(columns.items()):
        table.insert(position, name, value)
    return table

"""Selection of tuned hyperparameters on the validation split (ARCHITECTURE.md).

Each candidate of ``config[<experiment>]["tune"]`` is one job that scores the fitted model on
the validation split and writes a tidy table (``..., <tuned...>, metric, value``).
:func:`select` picks, per sweep point, the candidate with the best validation score; only the
chosen values run on the test split (:func:`chosen_values`). Test data never reach this
module: its inputs are validation scores only.
"""

import json

import numpy as np
import pandas as pd

from psrcore.exceptions import SelectionError

__all__ = [
    "candidate_grid",
    "chosen_values",
    "parse_value",
    "point_values",
    "read_chosen",
    "select",
    "selection_table",
]


def candidate_grid(tune):
    """Every combination of the candidates in ``tune`` (name -> list), in config order.

    Returns a list of dicts; ``{}`` alone when nothing is tuned.
    """
    grid = [{}]
    for name, values in tune.items():
        grid = [{**combination, name: value} for combination in grid for value in values]
    return grid


def parse_value(text):
    """A candidate read back from CSV: a number or a bool where it parses as one, else the string.

    Booleans come back as Python writes them (``True``, ``False``: CSV cells and Paramspace
    wildcards) or as JSON (``true``, ``false``).
    """
    if isinstance(text, bool | np.bool_):
        return bool(text)
    if isinstance(text, int | float | np.number):
        return text.item() if isinstance(text, np.generic) else text
    if str(text) in ("True", "False"):
        return str(text) == "True"
    try:
        return json.loads(str(text))
    except ValueError:
        return str(text)


def point_values(instance):
    """A Paramspace instance (column -> wildcard value) as plain Python values."""
    return {key: parse_value(value) for key, value in dict(instance).items()}


def select(scores, keys, tuned, metric, lower_is_better=True, where=None, allow_unscored=False):
    """Mark the best candidate of each group of ``keys`` by its validation ``metric``.

    Parameters
    ----------
    scores : pandas.DataFrame
        Tidy validation rows: ``keys``, ``tuned``, ``metric`` and ``value`` columns, in
        candidate order (ties go to the first candidate).
    keys : list of str
        Columns of a sweep point (method, data size, seed, ...).
    tuned : list of str
        Tuned parameter columns.
    metric : str
        The selection metric (rows of other metrics are ignored).
    lower_is_better : bool
    where : str or None
        pandas query that keeps the rows holding the score (e.g. ``"step.isna()"``: the
        overall row, not the per-step ones); exactly one row per candidate must remain.
    allow_unscored : bool, default=False
        A group with no finite score (no candidate could be fitted) chooses nothing instead
        of raising; its test point then has no chosen values (:func:`chosen_values` raises).

    Returns
    -------
    pandas.DataFrame
        ``[*keys, *tuned, "metric", "score", "chosen"]``, one row per candidate.

    Raises
    ------
    SelectionError
        If a group has no finite score (unless ``allow_unscored``).
    """
    missing = [c for c in [*keys, *tuned, "metric", "value"] if c not in scores]
    if missing:
        raise SelectionError(f"validation scores lack the columns {missing}")
    rows = scores[scores["metric"] == metric]
    if where:
        rows = rows.query(where, engine="python")
    rows = rows.reset_index(drop=True)
    if rows.duplicated([*keys, *tuned]).any():
        raise SelectionError(f"several {metric} rows per candidate (where={where!r})")
    if rows.empty:
        found = sorted(scores["metric"].unique())
        raise SelectionError(f"no validation rows of metric {metric!r}; found {found}")
    rows = rows[[*keys, *tuned, "metric", "value"]].rename(columns={"value": "score"})
    score = rows["score"].astype(float)
    ranked = score if lower_is_better else -score
    rows["chosen"] = False
    for key, group in rows.groupby(keys, sort=True):
        finite = ranked[group.index][np.isfinite(ranked[group.index])]
        if finite.empty:
            if allow_unscored:
                continue
            where = dict(zip(keys, key, strict=True))
            raise SelectionError(f"no finite validation {metric} for {where}")
        rows.loc[finite.idxmin(), "chosen"] = True
    return rows.sort_values(keys, kind="stable").reset_index(drop=True)


def chosen_values(selection, point, tuned):
    """The chosen value of each ``tuned`` parameter for ``point`` (column -> value).

    ``selection`` is the table of :func:`select` (or its CSV read back); ``point`` holds the
    key columns. Raises :class:`SelectionError` unless exactly one candidate is chosen.
    """
    if not tuned:
        return {}
    rows = selection[selection["chosen"].astype(bool)]
    for column, value in point.items():
        if column in rows:
            rows = rows[rows[column].astype(str) == str(value)]
    if len(rows) != 1:
        raise SelectionError(f"{len(rows)} chosen candidates for point {point} (expected 1)")
    return {name: parse_value(rows.iloc[0][name]) for name in tuned}


def selection_table(
    score_tables, keys, tuned, metric, lower_is_better=True, where=None, allow_unscored=False
):
    """:func:`select` over the validation tables of every candidate job (in candidate order).

    With no tables (nothing tuned) the result is an empty table with the same columns.
    """
    if not score_tables:
        return pd.DataFrame(columns=[*keys, *tuned, "metric", "score", "chosen"])
    scores = pd.concat(score_tables, ignore_index=True)
    return select(scores, keys, tuned, metric, lower_is_better, where, allow_unscored)


def read_chosen(path, declaration, point, tune, key="tune"):
    """The chosen values of a test ``point`` from the selection CSV at ``path`` (rule select).

    ``declaration`` is the experiment's; ``tune`` its config candidates (name -> list) under
    config key ``key`` (``"plan_tune"``: the closed-loop stage's table).
    """
    tuned = declaration.tuned_names(point[declaration.method_axis], tune, key)
    selection = pd.read_csv(path, dtype={name: str for name in tuned})
    return chosen_values(selection, declaration.table_point(point), tuned)

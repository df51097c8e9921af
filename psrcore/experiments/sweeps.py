"""Sweeps and config checks an experiment module builds from its config section.

Each experiment module (``psrcore.experiments.<name>``) gives ``check_config(config)``, which
raises :class:`ValueError` naming the bad key before any job, and ``sweep(config)``, a
:class:`Sweep` of the points its rules run. The points are pandas frames, one row per
point and one column per sweep axis; the workflow wraps each in a Snakemake ``Paramspace``
(``workflow/rules/common.smk``). Nothing here imports Snakemake.
"""

import itertools
from dataclasses import dataclass, field

import pandas as pd

from psrcore.selection import candidate_grid


@dataclass(frozen=True)
class Sweep:
    """The points of one experiment.

    ``test``: the test points (the run index's rows); ``validation``: the candidates scored on
    validation (None when nothing is tuned); ``named``: other point sets its rules run (a
    second selection stage, figure points), by name.
    """

    test: pd.DataFrame
    validation: pd.DataFrame | None = None
    named: dict = field(default_factory=dict)

    def point_sets(self):
        """Every point set by name: ``test``, ``validation`` (when there is one), the named."""
        validation = {} if self.validation is None else {"validation": self.validation}
        return {"test": self.test, **validation, **self.named}


def require_member(key, value, allowed_key, allowed):
    """Raise ValueError naming config ``key`` unless ``value`` is one of ``allowed``."""
    if value not in allowed:
        raise ValueError(f"config key {key}={value!r} must be one of {allowed_key}={allowed}")


def points(rows, columns):
    """A frame of ``rows`` (an iterable of tuples) with ``columns``."""
    return pd.DataFrame(list(rows), columns=columns)


def product_points(section, axes):
    """Every combination of the config lists ``section[plural]``.

    ``axes`` maps a column to its config key (a list), e.g. ``{"rank": "ranks"}``.
    """
    lists = [section[key] for key in axes.values()]
    return points(itertools.product(*lists), list(axes))


def with_variants(declaration, frame, section):
    """``frame`` with a ``variant`` column: selected, and each configured paper rule."""
    rows = [
        (*row, variant)
        for row in frame.itertuples(index=False)
        for variant in declaration.variants(
            getattr(row, declaration.method_axis), section.get("paper_rules", [])
        )
    ]
    return points(rows, [*frame.columns, "variant"])


def with_candidates(declaration, frame, section, key="tune"):
    """Validation points: every row of ``frame`` its method tunes x each candidate of ``key``."""
    tune = section.get(key, {})
    grid = candidate_grid(tune)
    rows = []
    for row in frame.itertuples(index=False):
        if declaration.tuned_names(getattr(row, declaration.method_axis), tune, key):
            rows += [(*row, *candidate.values()) for candidate in grid]
    return points(rows, [*frame.columns, *tune])


def select_points(frame, **values):
    """The rows of ``frame`` whose columns equal ``values``."""
    for column, value in values.items():
        frame = frame[frame[column] == value]
    return frame


def split_files(experiment, split, count):
    """The ``count`` data files of one split: results/<experiment>/data/<split>~<i>.npz."""
    return [f"results/{experiment}/data/{split}~{index}.npz" for index in range(count)]


def check_splits(experiment, splits):
    """Splits must be non-empty and their seeds disjoint: ``{split: (first seed, count)}``."""
    seen = {}
    for split, (first, count) in splits.items():
        if count < 1:
            raise ValueError(f"config: the {experiment} {split} split is empty ({count})")
        for other, (start, n) in seen.items():
            if first < start + n and start < first + count:
                raise ValueError(
                    f"config: the {experiment} {split} seeds [{first}, {first + count}) "
                    f"overlap the {other} seeds [{start}, {start + n})"
                )
        seen[split] = (first, count)

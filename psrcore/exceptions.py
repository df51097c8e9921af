"""psrcore's typed failures; all are ValueError subclasses.

Callers branch on the class, never on an error message's text. ``on_invalid="restart"``
(:class:`psrcore.base.SequenceModel`) restarts a filter from the initial state on
:class:`InvalidStateError` and :class:`UnseenActionError`, and only on those: a restart
cannot mend an observation the model gives no weight (:class:`UnseenObservationError`) nor a
malformed argument.
"""

__all__ = [
    "ArtifactError",
    "BenchmarkFileError",
    "InvalidStateError",
    "NoResultsError",
    "NotApplicableError",
    "POMDPFileError",
    "SelectionError",
    "UnknownModelError",
    "UnseenActionError",
    "UnseenObservationError",
]


class InvalidStateError(ValueError):
    """A state the model cannot continue from.

    A state of the wrong shape or with NaN/inf entries, or one that gives the observed event
    no positive probability (TPSR: the normaliser ``b_inf @ b`` of paper 000, eq. 15, is
    not > 0).
    """


class UnseenActionError(ValueError):
    """An action the model never saw in training (no operator or kernel weight for it)."""


class UnseenObservationError(ValueError):
    """An observation with zero kernel weight on every observation centre."""


class SelectionError(ValueError):
    """Validation scores cannot pick a candidate (none finite, none or several chosen)."""


class POMDPFileError(ValueError):
    """A malformed Cassandra ``.POMDP`` file (:mod:`psrcore.domains.pomdp_file`).

    The message names the source, the line number and the offending token. Raised for a
    syntax error, an unknown name or an index out of range, a probability outside [0, 1], a
    missing ``states:``, ``actions:`` or ``observations:`` header, and a distribution (a row
    of T or O, or the start) that does not sum to one.
    """


class BenchmarkFileError(ValueError):
    """A Snakemake ``benchmark:`` TSV that cannot be read as one (psrcore.experiments.timing).

    The message names the file and the column: an empty file, a header without a row, a
    missing ``s``, ``max_rss`` or ``cpu_time`` column, or a wall time ``s`` that is not a
    number >= 0. Also raised for a run with no benchmark file at all.
    """


class UnknownModelError(ValueError):
    """A model name the catalogue (:mod:`psrcore.models`) does not hold; the message lists
    the names it holds."""


class NotApplicableError(ValueError):
    """A model of the catalogue that cannot run on a world (e.g. the exact filter of a world
    that is no known POMDP); the message is the reason the result tables give."""


class ArtifactError(ValueError):
    """A model that cannot be stored without pickle, or a file that is no model artifact
    (:mod:`psrcore.artifacts`); the message names the attribute or the file."""


class NoResultsError(FileNotFoundError):
    """No workflow run's ``results/`` where a review notebook looks for one
    (:func:`psrcore.experiments.runs.find_results`); the message says to run it first."""

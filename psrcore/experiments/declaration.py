"""What an experiment declares once: its sweep, methods, metrics, tunables and paper rules.

Every experiment module (``psrcore.experiments.<name>``) holds one :class:`Experiment`,
``DECLARATION``. The workflow (``workflow/rules/<name>.smk``), the run index, the report and
the notebooks read it; no method, metric or category name of an experiment is written
anywhere else (ARCHITECTURE.md, "Two extension points").

Selection (ARCHITECTURE.md, "Splits and selection"): every candidate of
``config[<name>]["tune"]`` is a job scored on the validation split by
``selection_metric``; :func:`psrcore.selection.select` picks the best per point; a
:class:`PaperRule` is a departure from the paper whose paper value runs on test beside the
selected one, as a value ``paper_<name>`` of the ``variant`` sweep axis; the config's
``paper_rules`` may also list ``all``, the variant ``paper_all`` that reverts every declared
departure at once (the paper's method as published).

A second stage, for settings that act only in a closed loop (ARCHITECTURE.md, "Closed-loop
selection"): the candidates of ``config[<name>]["plan_tune"]`` are scored by closed loops on
validation worlds with the first stage's values, by ``plan_metric``, and chosen per
``plan_keys`` (the point's columns the choice is made for; the seeds are pooled).
"""

from collections.abc import Callable
from dataclasses import dataclass

SELECTED_VARIANT = "selected"
ALL_PAPER_RULES = "all"  # config paper_rules entry: the variant reverting every listed rule
PAPER_ALL_VARIANT = f"paper_{ALL_PAPER_RULES}"


@dataclass(frozen=True)
class Metric:
    """A scalar a sweep point reports, as the run index reads it from a tidy table.

    ``value`` of the rows of ``table`` whose ``metric`` column equals ``metric`` (default:
    ``name``) and that match the pandas query ``where``, averaged.
    """

    name: str
    table: str
    lower_is_better: bool = True
    metric: str | None = None
    where: str | None = None

    def run_index_spec(self):
        """``{"table", "metric", "where"}`` for :func:`psrcore.experiments.runs.point_metrics`."""
        spec = {"table": self.table, "metric": self.metric or self.name}
        if self.where:
            spec["where"] = self.where
        return spec


@dataclass(frozen=True)
class Tunable:
    """A hyperparameter chosen on validation among the config's candidates.

    ``part`` names the parameter group it belongs to (``"model"``, ``"space"``), ``methods``
    the methods it applies to (empty: all), ``is_valid`` checks one candidate and ``allowed``
    says in words what ``is_valid`` accepts.
    """

    name: str
    part: str
    allowed: str
    is_valid: Callable[[object], bool]
    methods: tuple = ()


@dataclass(frozen=True)
class PaperRule:
    """A departure from the paper: parameter ``name`` of ``part`` and the paper's value.

    ``source`` says where the paper value comes from when the paper itself gives none.
    """

    name: str
    part: str
    paper_value: object
    methods: tuple = ()
    source: str = "the paper"

    @property
    def variant(self):
        """The ``variant`` sweep value whose test run reverts this departure."""
        return f"paper_{self.name}"


@dataclass(frozen=True)
class Experiment:
    """The declaration of one experiment (see the module docstring).

    Parameters
    ----------
    name : str
        Config key, results folder and target name.
    category : str
        Report category.
    method_axis : str
        Sweep column shown as ``method`` in the run index.
    methods : tuple of str
        Values the method axis may take.
    point_rule : str
        Rule that computes one sweep point (its benchmark folder).
    metrics : tuple of Metric
        Columns of the run index (and the candidates of ``selection_metric``).
    selection_metric : str or None
        Name of the validation metric that picks tuned values (None: nothing tuned).
    tunables : tuple of Tunable
    paper_rules : tuple of PaperRule
    allow_unscored : bool
        A sweep point whose every candidate fails on validation chooses nothing (its test
        run reports why) instead of stopping the selection (:func:`psrcore.selection.select`).
    inner_axes : tuple of str
        Columns a point's job loops over inside (its tables hold them, e.g. the training
        sizes of ``compare``); the selection chooses per value of them too.
    plan_tunables : tuple of Tunable
        Settings of the second stage (config ``plan_tune``), scored in closed loops.
    plan_metric : Metric or None
        The second stage's validation metric.
    plan_keys : tuple of str
        Table columns the second stage chooses per.
    targets : tuple of str
        What its target rule builds: the experiment's tables and figures under ``results/``.
    methods_key : str or None
        The config list of the method axis (``planners``): :meth:`check_config` takes its
        values from ``methods``, so no schema or config copies them.
    """

    name: str
    category: str
    method_axis: str
    methods: tuple
    point_rule: str
    metrics: tuple
    selection_metric: str | None = None
    tunables: tuple = ()
    paper_rules: tuple = ()
    allow_unscored: bool = False
    inner_axes: tuple = ()
    plan_tunables: tuple = ()
    plan_metric: Metric | None = None
    plan_keys: tuple = ()
    targets: tuple = ()
    methods_key: str | None = None

    def metric(self, name):
        """The :class:`Metric` called ``name``."""
        for metric in self.metrics:
            if metric.name == name:
                return metric
        raise KeyError(f"{self.name}: no metric {name!r}; metrics: {self.metric_names()}")

    def metric_names(self):
        return [metric.name for metric in self.metrics]

    def run_index_metrics(self):
        """Run index column -> :meth:`Metric.run_index_spec`."""
        return {metric.name: metric.run_index_spec() for metric in self.metrics}

    def tunable(self, name, key="tune"):
        """The :class:`Tunable` called ``name`` of config key ``key`` (tune or plan_tune)."""
        tunables = self.plan_tunables if key == "plan_tune" else self.tunables
        for tunable in tunables:
            if tunable.name == name:
                return tunable
        allowed = [t.name for t in tunables]
        raise ValueError(f"config key {self.name}.{key}.{name} is not tunable; allowed: {allowed}")

    def table_columns(self, columns):
        """Sweep columns as the tidy tables name them: the method axis is ``method``."""
        return ["method" if column == self.method_axis else column for column in columns]

    def table_point(self, point):
        """A sweep point (column -> value) with its columns named as in the tidy tables."""
        return dict(zip(self.table_columns(point), point.values(), strict=True))

    def tuned_names(self, method, tune, key="tune"):
        """Names in the config's ``tune`` (or ``plan_tune``) mapping that apply to ``method``."""
        return [
            name for name in tune if method in (self.tunable(name, key).methods or self.methods)
        ]

    def variants(self, method, paper_rules=None):
        """Values of the ``variant`` axis for ``method``: selected, then each paper rule's.

        ``paper_rules`` (names) restricts the paper rules to those listed (config); a rule
        applies to ``method`` when its ``methods`` is empty or holds it.
        """
        names = [r.name for r in self.paper_rules] if paper_rules is None else paper_rules
        applying = [rule for rule in self._listed(names) if self._applies(rule, method)]
        together = [PAPER_ALL_VARIANT] if ALL_PAPER_RULES in names and applying else []
        return [SELECTED_VARIANT, *(rule.variant for rule in applying), *together]

    def _listed(self, names):
        return [rule for rule in self.paper_rules if rule.name in names]

    @staticmethod
    def _applies(rule, method):
        return method is None or not rule.methods or method in rule.methods

    def paper_rule(self, variant):
        """The :class:`PaperRule` behind a ``variant`` value (None for ``selected``)."""
        if variant == SELECTED_VARIANT:
            return None
        for paper_rule in self.paper_rules:
            if paper_rule.variant == variant:
                return paper_rule
        allowed = [SELECTED_VARIANT, *(r.variant for r in self.paper_rules), PAPER_ALL_VARIANT]
        raise ValueError(f"{self.name}: variant={variant!r} must be one of {allowed}")

    def reverted_rules(self, variant, method=None):
        """The paper rules a ``variant`` reverts: none, its own, or (``paper_all``) every one
        that applies to ``method``."""
        if variant == PAPER_ALL_VARIANT:
            return [rule for rule in self.paper_rules if self._applies(rule, method)]
        rule = self.paper_rule(variant)
        return [] if rule is None else [rule]

    def point_parameters(self, point, groups, chosen=None):
        """Parameter groups of a sweep point: tuned values set, the point's variant applied.

        ``groups`` maps a part (``"model"``, ``"space"``) to its config parameters (copied).
        ``chosen`` (name -> value) defaults to the point's own tuned columns (a validation
        candidate); a ``variant`` of the form ``paper_<name>`` reverts that departure to the
        paper's value. Returns the groups as new dicts.
        """
        groups = {part: dict(values) for part, values in groups.items()}
        tunables = {t.name: t for t in (*self.tunables, *self.plan_tunables)}
        if chosen is None:
            chosen = {name: point[name] for name in tunables if name in point}
        for name, value in chosen.items():
            groups[tunables[name].part][name] = value
        variant, method = point.get("variant", SELECTED_VARIANT), point.get(self.method_axis)
        for paper in self.reverted_rules(variant, method):
            groups[paper.part][paper.name] = paper.paper_value
        return groups

    def check_config(self, section):
        """Reject unknown (plan_)tune keys, bad candidates, paper rules and selection metric.

        ``section`` is ``config[self.name]``; messages name the key and the allowed values.
        """
        for method in section.get(self.methods_key, []) if self.methods_key else []:
            if method not in self.methods:
                raise ValueError(
                    f"config key {self.name}.{self.methods_key}={method!r} must be one of "
                    f"{list(self.methods)}"
                )
        for key in ("tune", "plan_tune"):
            for name, candidates in section.get(key, {}).items():
                self._check_candidates(section, key, name, candidates)
        allowed_rules = [rule.name for rule in self.paper_rules] + [ALL_PAPER_RULES]
        for name in section.get("paper_rules", []):
            if name not in allowed_rules:
                raise ValueError(
                    f"config key {self.name}.paper_rules: {name!r} must be one of {allowed_rules}"
                )
        metric = self.selection_metric_of(section)
        if self.tunables and metric not in self.metric_names():
            raise ValueError(
                f"config key {self.name}.selection_metric={metric!r} must be one of "
                f"{self.metric_names()}"
            )

    def _check_candidates(self, section, key, name, candidates):
        tunable = self.tunable(name, key)
        if not isinstance(candidates, list) or not candidates:
            raise ValueError(
                f"config key {self.name}.{key}.{name}={candidates!r} must be a non-empty list"
            )
        for value in candidates:
            if not tunable.is_valid(value):
                raise ValueError(
                    f"config key {self.name}.{key}.{name}: candidate {value!r} must be "
                    f"{tunable.allowed}"
                )
        if name in section.get(tunable.part, {}):
            raise ValueError(
                f"config key {self.name}.{tunable.part}.{name} is tuned "
                f"({self.name}.{key}.{name}): remove it from {self.name}.{tunable.part}"
            )

    def selection_metric_of(self, section):
        """``selection_metric`` of the config section, else the declared one."""
        return section.get("selection_metric", self.selection_metric)


def paper_or(value):
    """A parameter value for a table column: None (the paper's rule) as ``"paper"``."""
    return "paper" if value is None else value

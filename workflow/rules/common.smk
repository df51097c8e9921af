# Config checks and generic helpers. Each experiment (workflow/rules/<name>.smk) builds its
# sweep from its declaration (psrcore.experiments.<name>.DECLARATION) and registers it here;
# the run index, the report and `rule all` read the registry (ARCHITECTURE.md).
import importlib

from snakemake.utils import Paramspace

from psrcore.experiments import sweeps
from psrcore.experiments.declaration import SELECTED_VARIANT
from psrcore.experiments.sweeps import split_files

EXPERIMENTS = {}


def register_experiment(
    declaration,
    space,
    targets=None,
    validation_space=None,
    split_data=None,
    point_metrics=None,
):
    """Plug an experiment into `rule all`, the run index, the report and selection.

    ``targets`` default to the declaration's; ``split_data`` (split -> data files) lets
    other experiments read its data;
    ``point_metrics(row)`` (default: all of them) names the declaration's metrics that the
    point of a row of ``space`` has (a stage some points do not run has none there).
    """
    EXPERIMENTS[declaration.name] = {
        "declaration": declaration,
        "space": space,
        "targets": list(declaration.targets if targets is None else targets),
        "validation_space": validation_space,
        "split_data": split_data,
        "point_metrics": point_metrics or (lambda row: declaration.metric_names()),
    }


def check_world(key, scenario, overrides):
    """A world's overrides, checked by its scenario dataclass (``"module:Class"``, an
    ``envs_drake.plumbing.Scenario``) before any job. A submitting host without Drake
    leaves the check to the first simulation job."""
    module_name, name = scenario.split(":")
    try:
        make_params = getattr(importlib.import_module(module_name), name)
    except ImportError:
        return
    make_params.check_overrides(key, overrides)


def space(frame):
    """The Paramspace of a sweep frame (psrcore.experiments.sweeps)."""
    return Paramspace(frame.reset_index(drop=True))


def point_files(experiment, name, space):
    """The file ``name`` of every sweep point of ``space`` under results/<experiment>/."""
    return [
        f"results/{experiment}/{pattern}/{name}" for pattern in space.instance_patterns
    ]


def select_space(space_, **values):
    """The rows of ``space_`` whose columns equal ``values``."""
    return space(sweeps.select_points(space_.dataframe, **values))


def point_labels(space):
    """Report labels of a per-point output: one per sweep column, the point's value."""
    return {column: f"{{{column}}}" for column in space.dataframe.columns}


def sweep_labels(space, **fixed):
    """Report labels of an output over several points: the values each column covers."""
    labels = {
        column: ", ".join(str(v) for v in space.dataframe[column].unique())
        for column in space.dataframe.columns
    }
    labels.update({column: str(value) for column, value in fixed.items()})
    return labels


wildcard_constraints:
    seed=r"\d+",
    chunk=r"\d+",
    index=r"\d+",
    rank=r"\d+",
    split="train|validation|test",
    variant="|".join([SELECTED_VARIANT, r"paper_[a-z_]+"]),

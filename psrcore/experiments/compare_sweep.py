"""The comparison matrix's config checks, sweep and file layout (issue 15).

``config["compare"]`` names the worlds (classic POMDP domains and the Drake worlds), the
models of the catalogue and the seeds; :func:`check_config` rejects what no job could run and
:func:`sweep` gives the cells, one job per world and model (the job runs every training size
and seed). The workflow (``workflow/rules/compare.smk``) reads the rest from here: the kind of
each world, the classic domains' data splits and the fitted models' files.
"""

import importlib
import itertools
import zlib

from psrcore.domains.pomdp_file import DOMAINS as POMDP_DOMAINS
from psrcore.experiments.compare import DECLARATION, cannot_run, check_models
from psrcore.experiments.compare_worlds import DRAKE_WORLDS
from psrcore.experiments.sweeps import Sweep, check_splits, points, require_member
from psrcore.models import import_plugins

__all__ = [
    "MODEL_FILE",
    "check_config",
    "data_files",
    "domain_stream",
    "drake_train_steps",
    "fit_keys",
    "model_files",
    "sample_seed",
    "skipped_cells",
    "splits",
    "sweep",
    "validation_seeds",
    "world_kinds",
]

CELL_COLUMNS = ["world", "model"]
# one fitted model per key of a cell: a training size and a seed (rule compare_fit)
MODEL_FILE = (
    "results/models/compare/world~{world}/model~{model}/train_size~{train_size}/seed~{seed}"
    "/model.npz"
)


def world_kinds(section):
    """World -> its kind: the Drake world itself, or ``"pomdp"`` for a classic domain.

    ``section`` is ``config["compare"]``; the worlds keep its order.
    """
    return {world: world if world in DRAKE_WORLDS else "pomdp" for world in section["worlds"]}


def validation_seeds(section):
    """The seeds whose validation scores choose the tuned values (default: the first)."""
    return section.get("validation_seeds", section["seeds"][:1])


def drake_train_steps(config, kind):
    """The training steps Drake world ``kind`` records: its experiment's ``train_steps`` of its
    config section (``psrcore.experiments.<kind>``)."""
    if kind not in DRAKE_WORLDS:
        raise ValueError(f"kind={kind!r} must be one of {DRAKE_WORLDS}")
    return importlib.import_module(f"psrcore.experiments.{kind}").train_steps(config[kind])


def splits(section):
    """Split -> (first seed, steps) of the classic domains' samples (rule compare_simulate).

    Training sample i (of model seed i) has seed ``pomdp.data.seed + i`` and the largest
    ``pomdp.train_sizes`` steps; validation and test one sample each.
    """
    data = section["pomdp"]["data"]
    return {
        "train": (data["seed"], max(section["pomdp"]["train_sizes"])),
        "validation": (data["validation_seed"], data["validation_steps"]),
        "test": (data["test_seed"], data["test_steps"]),
    }


def sample_seed(section, split, index):
    """The seed of a classic domain's sample ``index`` of ``split`` (:func:`splits`): the
    split's first seed + ``index``."""
    return splits(section)[split][0] + int(index)


def domain_stream(world):
    """The random stream of a classic domain's samples: a hash of its name, so that each
    domain and split has its own stream."""
    return zlib.crc32(world.encode())


def check_config(config):
    """The cross-key checks of config ``compare`` (the schema checks each key alone).

    Imports ``compare.model_plugins`` first (their models join the catalogue), then checks
    the tuned candidates (:meth:`~psrcore.experiments.declaration.Experiment.check_config`),
    the worlds and models, every learned model's grid (:func:`check_models`), the validation
    seeds, each Drake world's training sizes against the steps its experiment records
    (:func:`drake_train_steps`) and that the seeds of the classic domains' splits are
    disjoint. Raises ValueError naming the key.
    """
    section = config["compare"]
    import_plugins(section.get("model_plugins", []))
    DECLARATION.check_config(section)
    for world in section["worlds"]:
        require_member(
            "compare.worlds", world, "the shipped domains and Drake worlds",
            [*POMDP_DOMAINS, *DRAKE_WORLDS],
        )  # fmt: skip
    for model in section["models"]:
        require_member("compare.models", model, "the catalogue's models", DECLARATION.methods)
    check_models(section)
    for seed in validation_seeds(section):
        require_member("compare.validation_seeds", seed, "compare.seeds", section["seeds"])
    used = set(world_kinds(section).values())
    for kind in [kind for kind in DRAKE_WORLDS if kind in used]:
        steps = drake_train_steps(config, kind)
        for n in section[kind]["train_sizes"]:
            if n > steps:
                raise ValueError(
                    f"config key compare.{kind}.train_sizes={n} must be <= {steps} (the "
                    f"training steps of {kind}.data)"
                )
    # the training samples of seeds 0..max take seeds data.seed .. data.seed + max
    check_splits(
        "compare",
        {
            split: (seed, max(section["seeds"]) + 1 if split == "train" else 1)
            for split, (seed, _) in splits(section).items()
        },
    )


def sweep(config):
    """The cells of the matrix: test, every world x model that can run; validation, those
    whose model tunes (one job scores every candidate, compare.run_validation)."""
    check_config(config)
    section = config["compare"]
    kinds = world_kinds(section)
    cells = [
        (world, model)
        for world, model in itertools.product(kinds, section["models"])
        if not cannot_run(model, kinds[world])
    ]
    tune = section.get("tune", {})
    tuned = [cell for cell in cells if DECLARATION.tuned_names(cell[1], tune)]
    return Sweep(points(cells, CELL_COLUMNS), validation=points(tuned, CELL_COLUMNS))


def skipped_cells(section):
    """The rows of the cells that cannot run (no job): world, model, training size and the
    reason (:func:`~psrcore.experiments.compare.cannot_run`), for rule compare_tables."""
    kinds = world_kinds(section)
    return [
        {"world": world, "model": model, "train_size": n, "reason": reason}
        for world, model in itertools.product(kinds, section["models"])
        if (reason := cannot_run(model, kinds[world]))
        for n in section[kinds[world]]["train_sizes"]
    ]


def data_files(section, world, experiments):
    """Split -> data files of ``world``: a classic domain's samples (rule compare_simulate,
    one training file per seed), or its Drake experiment's splits (``experiments`` is the
    workflow's registry, read when a job needs the files)."""
    kind = world_kinds(section)[world]
    if kind != "pomdp":
        return experiments[kind]["split_data"]
    return {
        split: [
            f"results/compare/data/{world}/{split}~{index}.npz"
            for index in (section["seeds"] if split == "train" else [0])
        ]
        for split in splits(section)
    }


def fit_keys(section, world):
    """The keys of a cell of ``world`` in the order its point reads them: every training size
    of the world's kind x every seed."""
    kind = world_kinds(section)[world]
    return list(itertools.product(section[kind]["train_sizes"], section["seeds"]))


def model_files(section, world, model):
    """The files of rule compare_fit for every key of cell (world, model); none for a model
    the config does not compare or that cannot run on the world."""
    if model not in section["models"] or cannot_run(model, world_kinds(section)[world]):
        return []
    return [
        MODEL_FILE.format(world=world, model=model, train_size=n, seed=s)
        for n, s in fit_keys(section, world)
    ]

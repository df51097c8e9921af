"""The worlds of the comparison matrix: their splits, as the models of the matrix read them.

A world is three lists of :class:`~psrcore.data.Trajectory` (train, validation, test) and,
where it is a known POMDP (:mod:`psrcore.domains.pomdp_file`), the exact Bayes filter:

* a classic POMDP domain: one long training trajectory per seed under the uniform random
  policy (seed s trains on its own sample, so intervals over seeds hold the data's spread),
  and validation and test trajectories of the same policy from their own seeds, cut into
  segments; every segment starts at the long-run state distribution, so the exact filter
  that reads only the segment starts there (:func:`long_run_belief`), as the learned models
  start at their stationary states (TPSR eq. 12, HSE-PSR eq. 17);
* the in-hand world (paper 000): the recorded exploration episodes and the held-out
  sequences of ``envs_drake.inhand`` (discrete pushes, 6-D haptic observations, labels the
  marker angle);
* the arm world (paper 001): the babbling chunks of ``envs_drake.wam`` (7-D joint commands,
  depth images, labels the joint angles), the held-out chunks cut into segments.

Training sizes are steps: :meth:`World.training` keeps the first ``n`` steps in order, of the
seed's own sample (classic domains) or of the pool of recorded episodes in the seed's order
(the Drake worlds: each seed its own training set, as in their experiments).
"""

from dataclasses import dataclass, replace

import numpy as np

from psrcore.adapters import long_run_belief
from psrcore.data import Trajectory, data_seed_order, load_chunk, load_trajectories
from psrcore.domains.pomdp_file import load_domain

__all__ = [
    "DRAKE_WORLDS",
    "KIND_TRAITS",
    "World",
    "load_split",
    "load_world",
    "long_run_belief",
    "pomdp_world",
    "segments",
    "training_prefix",
]

DRAKE_WORLDS = ("inhand", "wam")

# what each kind of world offers the models (psrcore.models.REQUIREMENTS): the classic
# domains are known POMDPs with discrete observations, the Drake worlds observe haptics and
# depth images
KIND_TRAITS = {
    "pomdp": {"known_pomdp": True, "discrete_observations": True},
    **{kind: {"known_pomdp": False, "discrete_observations": False} for kind in DRAKE_WORLDS},
}


@dataclass(frozen=True)
class World:
    """The splits of one world of the matrix.

    ``domain`` is the known POMDP (None for the Drake worlds) and ``initial_belief`` the
    belief its exact filter starts each segment from. ``train`` holds the training
    trajectories of every seed; ``train_seeds`` (classic domains) says which seed each is
    for, None when they are one pool every seed draws from in its own order (the Drake
    worlds' recorded episodes, :func:`psrcore.data.data_seed_order`).
    """

    name: str
    train: list
    validation: list
    test: list
    domain: object = None
    initial_belief: np.ndarray | None = None
    train_seeds: tuple | None = None

    def training(self, seed, n_steps):
        """The world as a cell of ``seed`` trains on it: the first ``n_steps`` of its data
        (the seed's own sample, or the pool in the seed's order)."""
        if self.train_seeds is None:
            train = data_seed_order(self.train, seed)
        elif seed in self.train_seeds:
            train = [self.train[self.train_seeds.index(seed)]]
        else:
            raise ValueError(f"seed={seed} has no training sample; seeds: {self.train_seeds}")
        return replace(self, train=training_prefix(train, n_steps), train_seeds=None)

    @property
    def discrete_observations(self):
        return self.train[0].discrete

    @property
    def discrete_actions(self):
        return self.train[0].discrete_actions

    @property
    def n_observations(self):
        """Observation symbols (discrete worlds): the domain's, else those seen in any split."""
        if self.domain is not None:
            return self.domain.n_observations
        return 1 + max(int(t.observations.max()) for t in self.train + self.test)


def segments(trajectories, length, max_segments=None):
    """Consecutive non-overlapping pieces of ``length`` steps (a shorter tail is dropped).

    With ``max_segments`` only the first that many are kept.
    """
    pieces = []
    for trajectory in trajectories:
        for start in range(0, len(trajectory) - length + 1, length):
            pieces.append(_piece(trajectory, start, start + length))
    if not pieces:
        raise ValueError(f"no trajectory holds a segment of {length} steps")
    return pieces if max_segments is None else pieces[:max_segments]


def _piece(trajectory, start, stop):
    labels = None if trajectory.labels is None else trajectory.labels[start:stop]
    return Trajectory(trajectory.actions[start:stop], trajectory.observations[start:stop], labels)


def training_prefix(trajectories, n_steps):
    """The first ``n_steps`` steps of ``trajectories`` in order (the last one used is cut)."""
    available = sum(len(t) for t in trajectories)
    if not 1 <= n_steps <= available:
        raise ValueError(f"train_size={n_steps} must be in [1, {available}] (training steps)")
    prefix, missing = [], n_steps
    for trajectory in trajectories:
        if missing <= 0:
            break
        take = min(missing, len(trajectory))
        prefix.append(_piece(trajectory, 0, take))
        missing -= take
    return prefix


def _held_out(splits, length, max_segments):
    """Validation and test segments; a split that is not given (a validation job's test) is
    empty."""
    return [
        segments(splits[split], length, max_segments) if split in splits else []
        for split in ("validation", "test")
    ]


def pomdp_world(name, domain, splits, segment_steps, max_segments=None):
    """A classic domain's :class:`World` from its sampled splits (rule compare_simulate).

    ``splits`` maps validation and test to one long trajectory each, cut into segments of
    ``segment_steps``, and train to a dict seed -> that seed's training trajectory.
    """
    listed = {split: [trajectory] for split, trajectory in splits.items() if split != "train"}
    validation, test = _held_out(listed, segment_steps, max_segments)
    seeds = tuple(splits["train"])
    train = [splits["train"][seed] for seed in seeds]
    return World(name, train, validation, test, domain, long_run_belief(domain), train_seeds=seeds)


def load_split(kind, paths):
    """The trajectories of one split of Drake experiment ``kind`` (its data files, in order)."""
    if kind not in DRAKE_WORLDS:
        raise ValueError(f"kind={kind!r} must be one of {DRAKE_WORLDS}")
    if kind == "wam":
        return [load_chunk(path)[0] for path in paths]
    return [t for path in paths for t in load_trajectories(path)]


def load_world(name, kind, files, settings, seeds):
    """The :class:`World` ``name`` from its data files (split -> list of paths).

    A split without files (the test split of a validation job) is empty; a classic domain's
    training files are one per seed of ``seeds``, in order. ``kind`` is "pomdp" (a shipped
    domain sampled by rule compare_simulate) or one of :data:`DRAKE_WORLDS`; ``settings`` is
    the config section of the kind (``segment_steps`` and, optionally, ``max_segments`` of
    the validation and test splits).
    """
    length, most = settings["segment_steps"], settings.get("max_segments")
    if kind == "pomdp":
        splits = {split: load_trajectories(paths[0])[0] for split, paths in files.items()}
        splits["train"] = {seed: load_trajectories(path)[0] for seed, path in zip(
            seeds, files["train"], strict=True)}  # fmt: skip
        return pomdp_world(name, load_domain(name), splits, length, most)
    if kind not in DRAKE_WORLDS:
        raise ValueError(f"kind={kind!r} must be 'pomdp' or one of {DRAKE_WORLDS}")
    loaded = {split: load_split(kind, paths) for split, paths in files.items()}
    return World(name, loaded["train"], *_held_out(loaded, length, most))

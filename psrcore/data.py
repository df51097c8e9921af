"""Action-observation trajectories, their data files and the suffix algorithm (paper 000, §III-B).

Time indexing (``ARCHITECTURE.md``): at step t the agent takes ``actions[t]``
and then receives ``observations[t]``; ``labels[t]`` is the ground truth after
step t and is never an input to learning.
"""

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from psrcore.utils.io import load_npz, save_npz


def _as_array(value: ArrayLike, name: str, kinds: str) -> NDArray[Any]:
    array = np.asarray(value)
    if array.dtype.kind not in kinds:
        expected = {"iu": "integers", "iuf": "numbers", "f": "floats"}.get(kinds, kinds)
        raise TypeError(f"{name} must hold {expected}, got dtype {array.dtype}")
    if array.dtype.kind == "f" and not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be finite (found NaN or inf)")
    return array


class Trajectory:
    """One run of actions, observations and (optionally) ground-truth labels.

    Parameters
    ----------
    actions : array_like, shape (n_steps,) or (n_steps, n_action_features)
        Discrete action indices (1-D integers, >= 0) or continuous action
        vectors such as joint-space motor commands (2-D numbers).
    observations : array_like, shape (n_steps,) or (n_steps, n_features)
        Discrete observation indices (1-D int) or continuous feature vectors.
    labels : array_like, shape (n_steps,) or (n_steps, n_labels), optional
        Ground truth after each step (e.g. the marker angle from vision).
    """

    def __init__(
        self, actions: ArrayLike, observations: ArrayLike, labels: ArrayLike | None = None
    ) -> None:
        actions = _as_array(actions, "actions", "iu" if np.ndim(actions) < 2 else "iuf")
        if actions.ndim not in (1, 2) or len(actions) == 0 or actions.size == 0:
            raise ValueError(
                f"actions must be a non-empty 1-D (discrete) or 2-D (continuous) array,"
                f" got shape {actions.shape}"
            )
        if actions.ndim == 1 and actions.min() < 0:
            raise ValueError(f"actions must be >= 0, got {actions.min()}")
        observations = _as_array(observations, "observations", "iuf")
        if observations.ndim not in (1, 2) or len(observations) != len(actions):
            raise ValueError(
                f"observations must have shape ({len(actions)},) or ({len(actions)}, n_features),"
                f" got {observations.shape}"
            )
        if observations.ndim == 1 and observations.dtype.kind == "f":
            raise TypeError("1-D observations are discrete symbols and must be integers")
        label_array = None
        if labels is not None:
            label_array = _as_array(labels, "labels", "iuf")
            if len(label_array) != len(actions) or label_array.ndim not in (1, 2):
                raise ValueError(
                    f"labels must have {len(actions)} rows (one per step),"
                    f" got shape {label_array.shape}"
                )
        self.actions: NDArray[Any] = actions.astype(np.int64) if actions.ndim == 1 else actions
        self.observations: NDArray[Any] = observations
        self.labels: NDArray[Any] | None = label_array

    def __len__(self) -> int:
        return len(self.actions)

    @property
    def discrete(self) -> bool:
        """True if the observations are symbols (1-D integers)."""
        return self.observations.ndim == 1

    @property
    def discrete_actions(self) -> bool:
        """True if the actions are indices (1-D integers), False for action vectors."""
        return self.actions.ndim == 1

    def __repr__(self) -> str:
        return (
            f"Trajectory(n_steps={len(self)}, observations={self.observations.shape}, "
            f"labels={None if self.labels is None else self.labels.shape})"
        )


def as_trajectory_list(trajectories: Trajectory | Iterable[Trajectory]) -> list[Trajectory]:
    """Accept one Trajectory or a non-empty list of them with consistent observations."""
    if isinstance(trajectories, Trajectory):
        trajectories = [trajectories]
    trajectories = list(trajectories)
    if not trajectories or not all(isinstance(t, Trajectory) for t in trajectories):
        raise TypeError("expected a Trajectory or a non-empty list of Trajectory objects")
    shapes = {t.observations.shape[1:] for t in trajectories}
    if len(shapes) != 1:
        raise ValueError(f"all trajectories must have the same observation shape, got {shapes}")
    action_shapes = {t.actions.shape[1:] for t in trajectories}
    if len(action_shapes) != 1:
        raise ValueError(f"all trajectories must have the same action shape, got {action_shapes}")
    return trajectories


def data_seed_order(
    trajectories: Trajectory | Iterable[Trajectory], seed: int | None
) -> list[Trajectory]:
    """The pool's trajectories in the order data seed ``seed`` draws them.

    Every model seed of a Drake experiment trains on its own data from one shared pool of
    simulated episodes (the Drake worlds' training chunks): it takes the prefix it needs
    from its own permutation of the pool, ``numpy.random.default_rng(seed)``, so intervals
    over seeds hold the data's spread while the simulation cost stays that of one pool. Two
    seeds share about ``size / pool`` of their episodes; validation and test stay common to
    every seed, so seeds are paired across models.
    """
    trajectories = as_trajectory_list(trajectories)
    return [trajectories[i] for i in np.random.default_rng(seed).permutation(len(trajectories))]


def stack_padded(arrays: Iterable[ArrayLike]) -> NDArray[Any]:
    """Arrays of shape (n_i, ...) stacked into (n_arrays, max n_i, ...), zero-padded.

    The batched filters (``filter_many`` and the ``*_many`` forms of :mod:`psrcore.base`)
    step all sequences at once on the rows ``t < n_i``.
    """
    rows = [np.asarray(array) for array in arrays]
    longest = max((len(row) for row in rows), default=0)
    first = rows[0]
    padded = np.zeros((len(rows), longest, *first.shape[1:]), dtype=first.dtype)
    for row, array in enumerate(rows):
        padded[row, : len(array)] = array
    return padded


@dataclass(frozen=True)
class Windows:
    """Training sequences of the suffix algorithm: windows of ``2 m`` steps.

    Window ``w`` covers steps ``start[w] .. start[w] + 2m - 1`` of trajectory
    ``trajectory[w]``; its indicative part (history) is the first ``m`` steps,
    its characteristic part (test) the last ``m``, and its middle pair
    ``a_t o_t`` is step ``start[w] + m`` (the first step of the test). Each
    window overlaps the next by all but one step; ``successor[w]`` is the index
    of that next window in the same trajectory, or -1.
    """

    m: int
    actions: np.ndarray  # (n_windows, 2m)
    observations: np.ndarray  # (n_windows, 2m) or (n_windows, 2m, n_features)
    labels: np.ndarray | None  # (n_windows, 2m, ...) or None
    trajectory: np.ndarray  # (n_windows,)
    start: np.ndarray  # (n_windows,)

    def __len__(self) -> int:
        return len(self.start)

    @property
    def successor(self) -> NDArray[np.int64]:
        following = np.arange(1, len(self) + 1)
        same = np.zeros(len(self), dtype=bool)
        same[:-1] = self.trajectory[1:] == self.trajectory[:-1]
        return np.where(same, following, -1)

    @property
    def middle_action(self) -> NDArray[Any]:
        return self.actions[:, self.m]

    @property
    def middle_observation(self) -> NDArray[Any]:
        return self.observations[:, self.m]


def suffix_windows(trajectories: Trajectory | Iterable[Trajectory], m: int) -> Windows:
    """Cut trajectories into overlapping windows of ``2 m`` steps (suffix algorithm [21]).

    Parameters
    ----------
    trajectories : Trajectory or list of Trajectory
    m : int
        Length of the indicative and of the characteristic part (paper: 5).

    Returns
    -------
    Windows
    """
    trajectories = as_trajectory_list(trajectories)
    if isinstance(m, bool) or not isinstance(m, int | np.integer) or m < 1:
        raise ValueError(f"m={m!r} must be an integer >= 1")
    parts: dict[str, list[NDArray[Any]]] = {
        "actions": [],
        "observations": [],
        "labels": [],
        "trajectory": [],
        "start": [],
    }
    with_labels = all(t.labels is not None for t in trajectories)
    for index, trajectory in enumerate(trajectories):
        n_windows = len(trajectory) - 2 * m + 1
        if n_windows <= 0:
            continue
        steps = np.arange(n_windows)[:, None] + np.arange(2 * m)
        parts["actions"].append(trajectory.actions[steps])
        parts["observations"].append(trajectory.observations[steps])
        if with_labels and trajectory.labels is not None:
            parts["labels"].append(trajectory.labels[steps])
        parts["trajectory"].append(np.full(n_windows, index))
        parts["start"].append(np.arange(n_windows))
    if not parts["start"]:
        longest = max(len(t) for t in trajectories)
        raise ValueError(f"no trajectory has 2m={2 * m} steps (longest: {longest})")
    return Windows(
        m=int(m),
        actions=np.concatenate(parts["actions"]),
        observations=np.concatenate(parts["observations"]),
        labels=np.concatenate(parts["labels"]) if with_labels else None,
        trajectory=np.concatenate(parts["trajectory"]),
        start=np.concatenate(parts["start"]),
    )


def save_trajectories(
    path: str | Path,
    trajectories: Trajectory | Iterable[Trajectory],
    metadata: dict[str, Any] | None = None,
) -> None:
    """Save trajectories to one ``.npz`` (+ JSON sidecar), atomically and without pickle."""
    trajectories = as_trajectory_list(trajectories)
    arrays, lengths = {}, []
    for k, trajectory in enumerate(trajectories):
        arrays[f"actions_{k}"] = trajectory.actions
        arrays[f"observations_{k}"] = trajectory.observations
        if trajectory.labels is not None:
            arrays[f"labels_{k}"] = trajectory.labels
        lengths.append(len(trajectory))
    info = {"n_trajectories": len(trajectories), "lengths": lengths, **(metadata or {})}
    json.dumps(info)  # fail before writing if the metadata is not JSON-serialisable
    save_npz(path, arrays, metadata=info)


def load_trajectories(path: str | Path) -> list[Trajectory]:
    """Load trajectories written by :func:`save_trajectories`; returns a list."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no trajectory file at {path}")
    arrays, sidecar = load_npz(path)
    count = sidecar.get("metadata", {}).get("n_trajectories")
    if count is None:
        count = sum(name.startswith("actions_") for name in arrays)
    try:
        return [
            Trajectory(
                arrays[f"actions_{k}"], arrays[f"observations_{k}"], arrays.get(f"labels_{k}")
            )
            for k in range(count)
        ]
    except KeyError as missing:
        raise ValueError(f"{path} is not a trajectory file: missing array {missing}") from None


def load_chunk(path: str | Path) -> tuple[Trajectory, tuple[int, int]]:
    """A recorded babbling chunk of the arm world (rule wam_simulate): ``(trajectory, shape)``.

    Depth is stored as uint16 millimetres (0 = no return, the Kinect's format) and read back
    as float32 metres; labels are the true joint angles; ``shape`` is the depth image's
    ``(height, width)``.
    """
    arrays, sidecar = load_npz(path)
    observations = arrays["depth_mm"].astype(np.float32) / np.float32(1000.0)
    trajectory = Trajectory(arrays["actions"], observations, arrays["joint_positions"])
    params = sidecar["metadata"]["params"]
    return trajectory, (params["image_height"], params["image_width"])

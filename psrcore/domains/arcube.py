"""The ARcube object-recognition domain of paper 003 (Sen & Grupen), §II and §IV.

An ARcube is a cube whose six faces carry six distinct ARtags out of the 13
alternatives ``A B C D E M T 1 2 3 4 5 6``. Every cube in a world uses a
different *set* of tags, but tags repeat across cubes, so a single detection is
ambiguous. The latent **aspect** is the cube's orientation relative to the
robot: one of the 24 proper rotations of the cube. From its viewpoint the robot
sees two faces, the one facing it (``front``, world +x) and the ``top`` (world
+z); the cube rests on the table, so the bottom is hidden.

Actions and their control-program status (paper eq. 2):

``TRACK_<tag>``
    Visual tracking of one ARtag. Converges iff the tag is on a visible face.
    Binary status; the aspect does not change.
``GRASP``
    Force-closure grasp. Every cube has the same geometry, so it always
    converges: an uninformative action (0 bits) kept because the paper lists it.
``ROTATE+Y`` / ``ROTATE-Y``
    Rotate the cube by +-90 degrees about the world y axis.
``ORBIT+Z`` / ``ORBIT-Z``
    Drive the robot counterclockwise / clockwise around the cube's z axis, which
    turns the cube by -+90 degrees about z relative to the robot.

The four manual programs end by re-acquiring the visual trackers on the faces
in view, so their status is the pair of tags tracked on the front and top
faces (13 x 13 outcomes). **Detection noise** ``epsilon``: a tag reading is
replaced by a uniformly drawn other tag with probability ``epsilon``; a binary
status is flipped with probability ``epsilon``.

The planner's object models are these same hand-coded models, as in the paper
(§V: "the simple models employed were not learned but hand-coded").
"""

import itertools
import numbers
from collections.abc import Sequence
from typing import Any, SupportsIndex

import numpy as np
from numpy.typing import ArrayLike, NDArray

from psrcore.domains._arcube_statistics import FactoredStatistics
from psrcore.utils.random import make_rng

TAGS = ("A", "B", "C", "D", "E", "M", "T", "1", "2", "3", "4", "5", "6")
N_TAGS = len(TAGS)
N_FACES = 6
MAX_OBJECTS = 1716  # C(13, 6): the number of distinct tag sets
MANUAL_ACTIONS = ("ROTATE+Y", "ROTATE-Y", "ORBIT+Z", "ORBIT-Z")
ACTIONS = tuple(f"TRACK_{tag}" for tag in TAGS) + ("GRASP",) + MANUAL_ACTIONS

_FRONT = np.array([1, 0, 0])  # world direction towards the robot
_TOP = np.array([0, 0, 1])


def _rotation_about(axis: int, quarter_turns: int) -> NDArray[np.int_]:
    """Integer rotation matrix of ``quarter_turns`` x 90 degrees about world ``axis``."""
    c, s = [(1, 0), (0, 1), (-1, 0), (0, -1)][quarter_turns % 4]
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    rotation = np.eye(3, dtype=int)
    rotation[i, i], rotation[i, j], rotation[j, i], rotation[j, j] = c, -s, s, c
    return rotation


# World-frame rotation applied by each manual action: R_WB' = G @ R_WB.
_ACTION_ROTATIONS = {
    "ROTATE+Y": _rotation_about(1, 1),
    "ROTATE-Y": _rotation_about(1, -1),
    "ORBIT+Z": _rotation_about(2, -1),
    "ORBIT-Z": _rotation_about(2, 1),
}


def _cube_rotations() -> list[NDArray[np.int_]]:
    """The 24 proper rotations of the cube as integer matrices R_WB, identity first."""
    rotations = []
    for axes in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            matrix = np.zeros((3, 3), dtype=int)
            matrix[range(3), axes] = signs
            if round(np.linalg.det(matrix)) == 1:
                rotations.append(matrix)
    return rotations


def _face_index(normal_B: NDArray[np.integer[Any]]) -> int:
    """Body face index (+x, -x, +y, -y, +z, -z -> 0..5) of an axis-aligned unit normal."""
    axis = int(np.argmax(np.abs(normal_B)))
    return 2 * axis + (0 if normal_B[axis] > 0 else 1)


def _check_noise(epsilon: float) -> float:
    if isinstance(epsilon, bool) or not isinstance(epsilon, numbers.Real):
        raise TypeError(f"detection_noise={epsilon!r} must be a float")
    if not 0.0 <= epsilon < 0.5:
        raise ValueError(f"detection_noise={epsilon} must be in [0, 0.5)")
    return float(epsilon)


class ARCubeWorld:
    """A set of ARcubes with their hand-coded object-action models (paper 003).

    Parameters
    ----------
    n_objects : int
        Number of distinct cubes, 2 to 1716 (the paper uses 10, 100 and 1000).
    detection_noise : float, default=0.05
        Probability ``epsilon`` that a tag reading or a binary status is wrong.
    random_state : int, default=0
        Seed for drawing the cubes' tag sets and face arrangements.

    Attributes
    ----------
    object_tags : ndarray of shape (n_objects, 6)
        Tag index on each body face (+x, -x, +y, -y, +z, -z) of each cube.
    next_aspect : ndarray of shape (n_actions, 24)
        Deterministic aspect transition of each action (eq. 7's dynamics).
    front_tags, top_tags : ndarray of shape (n_objects, 24)
        Tag seen on the front and top face of each cube in each aspect.
    n_outcomes : ndarray of shape (n_actions,)
        Number of status values each action can return.
    """

    actions = ACTIONS
    tags = TAGS

    n_objects: int
    detection_noise: float
    random_state: Any
    object_tags: NDArray[np.int_]
    front_tags: NDArray[np.int_]
    top_tags: NDArray[np.int_]
    next_aspect: NDArray[np.int_]
    n_outcomes: NDArray[np.int_]
    _statistics: Any  # psrcore.domains._arcube_statistics.FactoredStatistics

    def __init__(
        self, n_objects: int, detection_noise: float = 0.05, random_state: Any = 0
    ) -> None:
        if isinstance(n_objects, bool) or not isinstance(n_objects, numbers.Integral):
            raise TypeError(f"n_objects={n_objects!r} must be an integer")
        if not 2 <= n_objects <= MAX_OBJECTS:
            raise ValueError(f"n_objects={n_objects} must be in [2, {MAX_OBJECTS}]")
        self.n_objects = int(n_objects)
        self.detection_noise = _check_noise(detection_noise)
        self.random_state = random_state
        self.object_tags = self._draw_objects(make_rng(random_state))
        self._build_geometry()
        self._build_noise()
        self._statistics = FactoredStatistics(self, *self._faces_in_view)

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    @property
    def n_aspects(self) -> int:
        return len(self._rotations)

    def _draw_objects(self, rng: np.random.Generator) -> NDArray[np.int_]:
        tag_sets = np.array(list(itertools.combinations(range(N_TAGS), N_FACES)))
        chosen = tag_sets[rng.choice(len(tag_sets), self.n_objects, replace=False)]
        return rng.permuted(chosen, axis=1)

    def _build_geometry(self) -> None:
        self._rotations = _cube_rotations()
        index_of = {rotation.tobytes(): k for k, rotation in enumerate(self._rotations)}
        front_face = np.array([_face_index(R.T @ _FRONT) for R in self._rotations])
        top_face = np.array([_face_index(R.T @ _TOP) for R in self._rotations])
        self.front_tags = self.object_tags[:, front_face]
        self.top_tags = self.object_tags[:, top_face]
        # visible[o, x, tag]: the tag is on the front or top face of cube o in aspect x
        tag_ids = np.arange(N_TAGS)
        self._visible = (self.front_tags[..., None] == tag_ids) | (
            self.top_tags[..., None] == tag_ids
        )
        identity = np.arange(self.n_aspects)
        self.next_aspect = np.empty((self.n_actions, self.n_aspects), dtype=int)
        for action, name in enumerate(self.actions):
            rotation = _ACTION_ROTATIONS.get(name)
            self.next_aspect[action] = (
                identity
                if rotation is None
                else [index_of[(rotation @ R).tobytes()] for R in self._rotations]
            )
        self.n_outcomes = np.array(
            [N_TAGS * N_TAGS if self.is_view_action(a) else 2 for a in range(self.n_actions)]
        )
        # lookup tables for grouped_joint_outcome_probabilities
        self._previous_aspect = np.argsort(self.next_aspect, axis=1)  # inverse permutations
        self._view_actions = np.flatnonzero([self.is_view_action(a) for a in range(self.n_actions)])
        self._binary_actions = np.flatnonzero(
            [not self.is_view_action(a) for a in range(self.n_actions)]
        )
        self._is_view = np.array([self.is_view_action(a) for a in range(self.n_actions)])
        self._tracked_tags = np.array(
            [
                -1 if self._tracked_tag(a) is None else self._tracked_tag(a)
                for a in range(self.n_actions)
            ]
        )
        self._binary_status = np.stack(
            [self._status_after(a).astype(float) for a in self._binary_actions]
        )
        self._faces_in_view = (front_face, top_face)

    def _build_noise(self) -> None:
        epsilon = self.detection_noise
        # confusion[z, t] = P(read tag z | tag t is there)
        self._confusion = np.full((N_TAGS, N_TAGS), epsilon / (N_TAGS - 1))
        np.fill_diagonal(self._confusion, 1.0 - epsilon)
        self._flip = np.array([[1.0 - epsilon, epsilon], [epsilon, 1.0 - epsilon]])

    # ------------------------------------------------------------------ actions
    def action_index(self, name: str) -> int:
        """Index of the action called ``name`` (e.g. ``"ROTATE+Y"``)."""
        try:
            return self.actions.index(name)
        except ValueError:
            raise ValueError(f"unknown action {name!r}; expected one of {self.actions}") from None

    def is_view_action(self, action: SupportsIndex) -> bool:
        """True for the manual programs whose status is the (front, top) tag pair."""
        return self.actions[action] in MANUAL_ACTIONS

    def _tracked_tag(self, action: SupportsIndex) -> int | None:
        name = self.actions[action]
        return TAGS.index(name[len("TRACK_") :]) if name.startswith("TRACK_") else None

    def outcome_label(self, action: int, outcome: int) -> str:
        """Human-readable status, e.g. ``"front=A top=3"`` or ``"converged"``."""
        if self.is_view_action(action):
            front, top = divmod(int(outcome), N_TAGS)
            return f"front={TAGS[front]} top={TAGS[top]}"
        return "converged" if outcome == 1 else "not converged"

    # ------------------------------------------------------------ observation model
    def _status_after(
        self,
        action: SupportsIndex,
        objects: NDArray[np.integer[Any]] | slice | Sequence[int] | None = None,
    ) -> NDArray[np.int_]:
        """Noise-free binary status (n_objects, 24) of a TRACK or GRASP action."""
        objects = slice(None) if objects is None else objects
        tag = self._tracked_tag(action)
        if tag is None:  # GRASP converges on every cube
            return np.ones(self.front_tags[objects].shape, dtype=int)
        return self._visible[objects, :, tag].astype(int)

    def state_likelihood(
        self,
        action: int,
        outcome: int,
        objects: NDArray[np.integer[Any]] | slice | Sequence[int] | None = None,
    ) -> NDArray[np.float64]:
        """P(z = outcome | o, x', a) for every cube and aspect x' *after* the action.

        Returns ndarray of shape (n_objects, 24), or (len(objects), 24).
        """
        objects = slice(None) if objects is None else objects
        if self.is_view_action(action):
            front, top = divmod(int(outcome), N_TAGS)
            return (
                self._confusion[front, self.front_tags[objects]]
                * self._confusion[top, self.top_tags[objects]]
            )
        return self._flip[int(outcome), self._status_after(action, objects)]

    def row_likelihoods(
        self, actions: ArrayLike, outcomes: ArrayLike, objects: ArrayLike
    ) -> NDArray[np.float64]:
        """P(z | o, x', a) of one (action, outcome, cube) per row, every aspect x' after the action.

        Batched form of :meth:`state_likelihood` for the planner's lookahead.

        Parameters
        ----------
        actions, outcomes, objects : ndarray of int of shape (n_rows,)

        Returns
        -------
        ndarray of shape (n_rows, 24)
        """
        actions, outcomes, objects = (np.asarray(x) for x in (actions, outcomes, objects))
        likelihood = np.empty((len(actions), self.n_aspects))
        view = self._is_view[actions]
        # a view reads each tag right with 1 - eps, as each other tag with delta:
        # C[z, t] = alpha [z == t] + delta
        epsilon = self.detection_noise
        delta = epsilon / (N_TAGS - 1)
        alpha = 1.0 - epsilon - delta
        front, top = np.divmod(outcomes[view], N_TAGS)
        rows = objects[view]
        likelihood[view] = (alpha * (self.front_tags[rows] == front[:, None]) + delta) * (
            alpha * (self.top_tags[rows] == top[:, None]) + delta
        )
        # binary status: flipped with probability eps; GRASP converges on every cube
        binary = ~view
        tag = self._tracked_tags[actions[binary]]
        visible = self._visible.reshape(-1, N_TAGS)  # (n_objects * 24, 13), flat takes
        flat = (objects[binary] * self.n_aspects)[:, None] + np.arange(self.n_aspects)
        converged = visible.ravel().take(flat * N_TAGS + np.maximum(tag, 0)[:, None])
        converged |= (tag < 0)[:, None]
        status = outcomes[binary][:, None] == converged
        likelihood[binary] = np.where(status, 1.0 - epsilon, epsilon)
        return likelihood

    def joint_outcome_probabilities(
        self,
        action: int,
        belief_after: NDArray[np.float64],
        objects: NDArray[np.integer[Any]] | slice | Sequence[int] | None = None,
    ) -> NDArray[np.floating[Any]]:
        """P(o, z | a) = sum_x' b'(o, x') P(z | o, x', a), as in eq. 9's numerator.

        Parameters
        ----------
        action : int
        belief_after : ndarray of shape (n_objects, 24)
            Joint belief over cubes and aspects *after* the action's transition.
        objects : ndarray of int, optional
            The cubes the rows of ``belief_after`` refer to (default: all).

        Returns
        -------
        ndarray of shape (n_objects, n_outcomes[action])
        """
        objects = slice(None) if objects is None else objects
        if self.is_view_action(action):
            return self._joint_view_probabilities(belief_after, objects)
        converged = np.einsum("ox,ox->o", belief_after, self._status_after(action, objects))
        return self._binary_joint(belief_after.sum(axis=1), converged)

    def _binary_joint(
        self, mass: NDArray[np.float64], converged: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """P(o, z) of a binary status from the belief mass where it converges without noise."""
        return np.stack([mass - converged, converged], axis=-1) @ self._flip.T

    def grouped_joint_outcome_probabilities(
        self, belief: NDArray[np.float64], objects: ArrayLike | None = None
    ) -> list[tuple[NDArray[np.int_], NDArray[np.float64], NDArray[np.floating[Any]]]]:
        """P(o, z | a) for every action at once, grouped by outcome space.

        Vectorised form of :meth:`joint_outcome_probabilities` (eq. 9's
        numerator) for the planner's lookahead: the transition of each action is
        applied to ``belief`` here, so pass the belief *before* the action.

        Parameters
        ----------
        belief : ndarray of shape (n_rows, 24)
            Joint belief over cubes and aspects before the action.
        objects : ndarray of int, optional
            The cubes the rows of ``belief`` refer to (default: all).

        Returns
        -------
        list of (actions, predicted, joint)
            One entry per outcome space: ``actions`` (ndarray of int, shape
            (k,)), ``predicted`` (k, n_rows, 24), the beliefs after each
            action's transition, and ``joint`` (k, n_rows, n_outcomes).
        """
        objects = np.arange(self.n_objects) if objects is None else np.asarray(objects)
        n_rows = belief.shape[0]
        groups: list[tuple[NDArray[np.int_], NDArray[np.float64], NDArray[np.floating[Any]]]] = []
        binary = self._binary_actions
        if len(binary):
            predicted = belief[:, self._previous_aspect[binary]].transpose(1, 0, 2)
            converged = np.einsum("aox,aox->ao", predicted, self._binary_status[:, objects])
            joint: NDArray[np.floating[Any]] = self._binary_joint(predicted.sum(axis=2), converged)
            groups.append((binary, predicted, joint))
        views = self._view_actions
        if len(views):
            predicted = belief[:, self._previous_aspect[views]].transpose(1, 0, 2)
            tiled = np.tile(objects, len(views))
            joint = self._joint_view_probabilities(
                predicted.reshape(len(views) * n_rows, -1), tiled
            ).reshape(len(views), n_rows, -1)
            groups.append((views, predicted, joint))
        return groups

    def _joint_view_probabilities(
        self,
        belief_after: NDArray[np.float64],
        objects: NDArray[np.integer[Any]] | slice | Sequence[int] | None,
    ) -> NDArray[np.floating[Any]]:
        """P(o, z_f, z_t) = sum_{f,t} C[z_f, f] W[o, f, t] C[z_t, t], flattened to (n, 169).

        ``W[o, f, t]`` is the belief mass of aspects showing tag f in front and t
        on top. With the confusion ``C = alpha I + delta 11^T`` the product expands
        to ``alpha^2 W + alpha delta (row sums + column sums) + delta^2 total``, so
        only histograms are needed (no batched 13 x 13 products).
        """
        n_rows = belief_after.shape[0]
        row_offset = (np.arange(n_rows) * N_TAGS)[:, None]
        front = (self.front_tags[objects] + row_offset).ravel()
        top = (self.top_tags[objects] + row_offset).ravel()
        weights = belief_after.ravel()
        W = np.bincount(
            front * N_TAGS + self.top_tags[objects].ravel(),
            weights=weights,
            minlength=n_rows * N_TAGS**2,
        ).reshape(n_rows, N_TAGS, N_TAGS)
        row_sums = np.bincount(front, weights=weights, minlength=n_rows * N_TAGS)
        col_sums = np.bincount(top, weights=weights, minlength=n_rows * N_TAGS)
        total = belief_after.sum(axis=1)
        delta = self.detection_noise / (N_TAGS - 1)
        alpha = 1.0 - self.detection_noise - delta
        joint = alpha**2 * W
        joint += (alpha * delta * row_sums.reshape(n_rows, N_TAGS) + delta**2 * total[:, None])[
            :, :, None
        ]
        joint += (alpha * delta * col_sums.reshape(n_rows, N_TAGS))[:, None, :]
        return joint.reshape(n_rows, N_TAGS * N_TAGS)

    def outcome_statistics(
        self,
        belief: NDArray[np.float64],
        objects: ArrayLike | None = None,
        segments: ArrayLike | None = None,
        n_segments: int = 1,
        per_outcome: bool = True,
    ) -> list[tuple[NDArray[np.int_], NDArray[np.float64], NDArray[np.float64]]]:
        """Outcome statistics ``P(z | a)`` and ``S(z | a)`` of every action, for a batch of beliefs.

        ``S(z | a) = sum_o P(o, z | a) ln P(o, z | a)`` are the column sums of
        ``p ln p`` of eq. 9's joint table (see :mod:`psrcore.planning.information`),
        computed without forming the table. In body-face coordinates a cube's
        status depends on its belief row only through a few linear masses; with
        the confusion ``C = alpha I + delta 11^T`` a view action's 169 entries
        per cube take 49 distinct values (36 where both read tags are on the
        cube, 6 + 6 where one is, 1 where none is), and the column sums follow
        by inclusion-exclusion over those four cases, scattered to the tags of
        each cube (:mod:`psrcore.domains._arcube_statistics`). The sums run in
        another order than over the dense table; the two agree to rounding
        (within 1e-13 absolute on normalised beliefs, ``tests/unit/test_arcube_domain.py``).

        Parameters
        ----------
        belief : ndarray of shape (n_rows, 24)
            Rows of one or more joint beliefs over cubes and aspects *before*
            the action (each action's transition is applied here).
        objects : ndarray of int of shape (n_rows,), optional
            The cube of each row (default: row ``i`` is cube ``i``).
        segments : ndarray of int of shape (n_rows,), optional
            The belief each row belongs to, in ``[0, n_segments)`` (default: one belief).
        n_segments : int, default=1
        per_outcome : bool, default=True
            False: ``S`` summed over the outcomes (shape (..., 1)), all that
            :func:`psrcore.planning.information.information_gains` needs, and cheaper.

        Returns
        -------
        list of (actions, probabilities, plogp_sums)
            One entry per outcome space, in the order of
            :meth:`grouped_joint_outcome_probabilities`: ``actions`` (k,) and
            arrays of shape (n_segments, k, n_outcomes) (``plogp_sums``:
            (n_segments, k, 1) if not ``per_outcome``).
        """
        return self._statistics(belief, objects, segments, n_segments, per_outcome)

    # ------------------------------------------------------------------ simulation
    def sample_outcome(
        self, obj: int, aspect_after: int, action: int, rng: np.random.Generator
    ) -> int:
        """Draw the status a real run would return, with detection noise."""
        epsilon = self.detection_noise
        if self.is_view_action(action):
            readings = [self.front_tags[obj, aspect_after], self.top_tags[obj, aspect_after]]
            for k, true_tag in enumerate(readings):
                if rng.random() < epsilon:
                    others = [t for t in range(N_TAGS) if t != true_tag]
                    readings[k] = others[rng.integers(len(others))]
            return int(readings[0] * N_TAGS + readings[1])
        status = int(self._status_after(action, [obj])[0, aspect_after])
        return 1 - status if rng.random() < epsilon else status

    def step(self, obj: int, aspect: int, action: int, rng: np.random.Generator) -> tuple[int, int]:
        """Execute ``action`` on cube ``obj`` in ``aspect``; return ``(aspect', z)``."""
        aspect_after = int(self.next_aspect[action, aspect])
        return aspect_after, self.sample_outcome(obj, aspect_after, action, rng)

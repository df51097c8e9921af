"""Outcome statistics of the ARcube actions without their joint tables (paper 003, eq. 9).

For a belief over cubes ``o`` and aspects ``x``, an action's joint table
``P(o, z | a) = sum_x' b'(o, x') P(z | o, x', a)`` has 2 or 169 columns per cube.
The planners need only its column sums ``P(z | a)`` and ``S(z | a) = sum_o
P(o, z | a) ln P(o, z | a)`` (:mod:`psrcore.planning.information`), and these
follow from a handful of numbers per cube:

* an aspect is the ordered pair (front face, top face) of adjacent body faces,
  so in face coordinates every entry of a cube's row of the table is a *linear*
  function of its 24 belief values, the same function for every cube;
* with the confusion ``C = alpha I + delta 11^T`` (``delta = epsilon / 12``,
  ``alpha = 1 - epsilon - delta``) a view action's 169 entries for cube ``o``
  take 49 distinct values: ``alpha^2 W_FT + alpha delta (R_F + C_T) + delta^2 m``
  where both read tags are on the cube (faces F, T; ``W`` the mass of that
  aspect, ``R``/``C`` the front/top face masses, ``m`` the cube's mass),
  ``alpha delta R_F + delta^2 m`` (6 x 7 entries) or ``alpha delta C_T +
  delta^2 m`` (7 x 6) where one is, ``delta^2 m`` (7 x 7) where none is;
* a TRACK action's two entries are ``epsilon m + (1 - 2 epsilon) c_F`` and its
  complement, ``c_F`` the mass where the tracked tag's face F is in view, or
  ``epsilon m`` and ``(1 - epsilon) m`` for a cube without the tag.

So one matrix product gives every distinct value, one ``log`` pass their
``p ln p``, and the column sums are the per-cube values scattered to the tags of
each cube by inclusion-exclusion over the four cases above (``np.bincount``).
For one belief and ``S`` summed over the outcomes (the greedy MI, eqs. 8-9), the
``p ln p`` is taken once per distinct belief row (cubes with equal rows have
equal entries) and weighted by its count. The sums run in another order than
over the dense table; both agree to rounding (``tests/unit/test_arcube_domain.py``
bounds the difference by 1e-13 absolute on normalised beliefs).
"""

import numpy as np

from psrcore.planning.information import plogp

_CHUNK = 512  # rows per pass: the temporaries of one pass stay in cache
# axis of each per-belief sum that runs over beliefs (segments)
_SEGMENT_AXIS = {"per_belief": 1, "binary": 1, "view_mass": 0, "view_plogp": 0, "view_tags": 1}
_N_STATS = 4  # per-belief sums: mass, p ln p of delta^2 m, epsilon m, (1 - epsilon) m
# odd 64-bit multipliers: a row's key is its bit patterns' weighted sum modulo 2**64
_ROW_KEY = np.random.default_rng(0).integers(2**63, size=24, dtype=np.uint64) * 2 + 1


def _distinct_rows(belief):
    """``(first, inverse, counts)``: row ``i`` of ``belief`` equals row ``first[inverse[i]]``.

    Rows are keyed by a hash of their bits; rows that share a key but differ (a
    collision) are caught by comparing every row with its representative, and
    then every row counts as distinct. So the grouping is exact.
    """
    keys = np.ascontiguousarray(belief).view(np.uint64) @ _ROW_KEY[: belief.shape[1]]
    order = np.argsort(keys)
    sorted_keys = keys[order]
    starts = np.ones(len(keys), dtype=bool)  # the first row of each key in sorted order
    np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=starts[1:])
    group = np.cumsum(starts) - 1
    inverse = np.empty_like(group)
    inverse[order] = group
    first = order[starts]
    if not np.array_equal(belief[first[inverse]], belief):
        every = np.arange(belief.shape[0])
        return every, every, np.ones(belief.shape[0])
    return first, inverse, np.bincount(group)


def _gather(terms, inverse, axis):
    """``terms`` of the distinct rows (along ``axis``) for every row (``inverse`` None: as is)."""
    return terms if inverse is None else np.take(terms, inverse, axis=axis)


def _bins(table, segments, n_segments, stride):
    """Bins ``segment * stride + table`` of each row (``table`` as it is for one belief)."""
    if n_segments == 1:
        return table
    return table + (segments * stride).reshape(-1, *(1,) * (table.ndim - 1))


class FactoredStatistics:
    """Lookup tables and the batched computation behind ``ARCubeWorld.outcome_statistics``.

    Parameters
    ----------
    world : ARCubeWorld
        Its geometry (``next_aspect``, tags) and noise.
    front_face, top_face : ndarray of int of shape (24,)
        Body face (+x, -x, +y, -y, +z, -z -> 0..5) in front and on top in each aspect.
    """

    def __init__(self, world, front_face, top_face):
        n_tags, n_faces = len(world.tags), world.object_tags.shape[1]
        self.n_tags, self.n_faces = n_tags, n_faces
        self.view_actions = world._view_actions
        self.binary_actions = world._binary_actions
        tracked = np.array([world._tracked_tag(a) for a in self.binary_actions], dtype=object)
        self.is_track = np.array([t is not None for t in tracked])
        self.tracked_tag = np.array([0 if t is None else t for t in tracked])
        epsilon = world.detection_noise
        delta = epsilon / (n_tags - 1)
        alpha = 1.0 - epsilon - delta
        self.epsilon, self.delta, self.alpha = epsilon, delta, alpha
        self.face_tags = world.object_tags  # (n_objects, 6)
        # bins of view action k: k * 169 + tag pair (segment offsets added per row), per cube
        after = world.next_aspect[self.view_actions]  # (n_views, 24)
        view_offsets = (n_tags * n_tags) * np.arange(len(after))[None, :, None]
        # the pair (front, top) read after each view action from each aspect before it
        self.read_pair_table = (
            world.front_tags[:, after] * n_tags + world.top_tags[:, after] + view_offsets
        )  # (n_objects, n_views, 24)
        face_tag_pairs = (
            world.object_tags[:, :, None] * n_tags + world.object_tags[:, None, :]
        ).reshape(world.n_objects, 1, n_faces * n_faces)
        # the same pairs per view, without the offsets: (n_views, n_objects, 24)
        self.read_pairs_by_view = (self.read_pair_table - view_offsets).transpose(1, 0, 2).copy()
        self.pair_table = face_tag_pairs + view_offsets  # (n_objects, n_views, 36)
        self.view_tag_table = (
            self.face_tags[:, None, :] + n_tags * np.arange(len(after))[None, :, None]
        )  # (n_objects, n_views, 6)
        self._build_value_matrix(len(after), after, front_face, top_face)

    def _build_value_matrix(self, n_views, after, front_face, top_face):
        """``values = belief @ matrix``: every distinct table entry of every cube, linear in b."""
        n_faces, epsilon, delta, alpha = self.n_faces, self.epsilon, self.delta, self.alpha
        n_aspects = len(front_face)
        aspects = np.arange(n_aspects)
        faces = np.arange(n_faces)
        ones = np.ones(n_aspects)
        visible = ((front_face[:, None] == faces) | (top_face[:, None] == faces)).astype(float)
        block = np.zeros((n_aspects, n_views, n_faces, n_faces))
        front = np.zeros((n_aspects, n_views, n_faces))
        top = np.zeros((n_aspects, n_views, n_faces))
        for k in range(n_views):
            front_after, top_after = front_face[after[k]], top_face[after[k]]
            block[aspects, k, front_after, top_after] = 1.0
            front[aspects, k, front_after] = 1.0
            top[aspects, k, top_after] = 1.0
        base = delta**2 * ones
        row = alpha * delta * front + base[:, None, None]
        col = alpha * delta * top + base[:, None, None]
        block = alpha**2 * block + alpha * delta * (front[..., :, None] + top[..., None, :])
        block += base[:, None, None, None]
        converged = epsilon * ones[:, None] + (1 - 2 * epsilon) * visible
        columns = [
            block.reshape(n_aspects, -1),  # view entries, both read tags on the cube
            row.reshape(n_aspects, -1),  # front tag on the cube only
            col.reshape(n_aspects, -1),  # top tag on the cube only
            base[:, None],  # neither
            converged,  # TRACK of the tag on face F: converged
            ones[:, None] - converged,  # ... not converged
            epsilon * ones[:, None],  # a cube without the tag (and GRASP, swapped)
            (1 - epsilon) * ones[:, None],
        ]
        sizes = np.cumsum([0, *(c.shape[1] for c in columns)])
        self.slices = dict(
            zip(
                ("block", "row", "col", "base", "converged", "other", "flip", "keep"),
                (slice(a, b) for a, b in zip(sizes[:-1], sizes[1:], strict=True)),
                strict=True,
            )
        )
        self.n_values = sizes[-1]
        self.value_matrix = np.hstack(columns)
        self.mass_matrix = np.hstack([ones[:, None], visible])  # m and c_F, not through p ln p
        # greedy totals: each cube's 169 view entries are 36 block, 6 x 7 row-only,
        # 7 x 6 column-only and 7 x 7 base values
        outside = self.n_tags - n_faces
        totals = np.zeros((self.n_values, n_views))
        totals[self.slices["block"]] = np.repeat(np.eye(n_views), n_faces * n_faces, axis=0)
        totals[self.slices["row"]] = outside * np.repeat(np.eye(n_views), n_faces, axis=0)
        totals[self.slices["col"]] = outside * np.repeat(np.eye(n_views), n_faces, axis=0)
        totals[self.slices["base"]] = outside**2
        self.view_total_weights = totals

    def __call__(self, belief, objects, segments, n_segments, per_outcome):
        """See ``ARCubeWorld.outcome_statistics``."""
        belief = np.asarray(belief, dtype=float)
        if n_segments == 1 and not per_outcome:
            return self._assemble(self._one_belief_sums(belief, objects), 1, False)
        n_rows = belief.shape[0]
        # row i is cube i (one full belief): the lookup tables are used as they are, no gathers
        objects = None if objects is None else np.asarray(objects)
        segments = np.zeros(n_rows, dtype=np.intp) if segments is None else np.asarray(segments)
        sums = {}
        for start in range(0, n_rows, _CHUNK):
            rows = slice(start, start + _CHUNK)
            # the chunk's beliefs only (segments are sorted): sums of size n_local, added in place
            first = segments[rows][0]
            n_local = segments[rows][-1] - first + 1
            chunk = self._sums(
                belief[rows],
                rows if objects is None else objects[rows],
                segments[rows] - first,
                n_local,
                per_outcome,
            )
            for key, local in chunk.items():
                axis = _SEGMENT_AXIS[key]
                if key not in sums:
                    shape = list(local.shape)
                    shape[axis] = n_segments
                    sums[key] = np.zeros(shape)
                sums[key][(slice(None),) * axis + (slice(first, first + n_local),)] += local
        return self._assemble(sums, n_segments, per_outcome)

    def _plogp_values(self, values, mass):
        """``p ln p`` of the table entries ``values`` of rows with masses ``mass``."""
        if self.epsilon > 0 and mass.min() > 0:  # every value >= delta^2 m > 0
            h = np.log(values)
            h *= values
            return h
        return plogp(values)

    def _one_belief_sums(self, belief, objects):
        """The per-belief sums of one belief, ``S`` summed over the outcomes (the greedy MI).

        Cubes with equal belief rows (all of them at the uniform start, and after
        a few statuses those that agree on where the tags seen are) have equal
        table entries, so ``p ln p`` is taken once per distinct row and weighted
        by its count; the sums over cubes are then plain column sums (no bins).
        """
        objects = slice(None) if objects is None else np.asarray(objects)
        masses = belief @ self.mass_matrix
        mass, visible = masses[:, 0], masses[:, 1:]
        first, inverse, counts = _distinct_rows(belief)
        plogp_totals, binary_h = self._distinct_plogp(belief[first], mass[first], counts)
        s = self.slices
        per_belief = [mass.sum(), *(plogp_totals[s[key]][0] for key in ("base", "flip", "keep"))]
        tag_index = self.face_tags[objects].ravel()
        binary = [(1 - 2 * self.epsilon) * visible, *(h[inverse] for h in binary_h)]
        return {
            "per_belief": np.array(per_belief)[:, None],
            "binary": np.stack(
                [np.bincount(tag_index, w.ravel(), minlength=self.n_tags) for w in binary]
            )[:, None, :],
            "view_mass": np.stack(
                [
                    np.bincount(pairs[objects].ravel(), belief.ravel(), minlength=self.n_tags**2)
                    for pairs in self.read_pairs_by_view
                ]
            )[None],
            "view_plogp": (plogp_totals @ self.view_total_weights)[None],
        }

    def _distinct_plogp(self, rows, mass, counts):
        """Count-weighted column sums of ``p ln p`` over ``rows``, and each row's TRACK terms.

        Returns the sums (n_values,) and the two (n_rows, 6) differences that
        :meth:`_sums` scatters to the tags of each cube (converged - flip, other - keep).
        """
        s = self.slices
        totals = np.zeros(self.n_values)
        converged, other = np.empty((2, rows.shape[0], self.n_faces))
        for start in range(0, rows.shape[0], _CHUNK):
            chunk = slice(start, start + _CHUNK)
            h = self._plogp_values(rows[chunk] @ self.value_matrix, mass[chunk])
            totals += counts[chunk] @ h
            converged[chunk] = h[:, s["converged"]] - h[:, s["flip"]]
            other[chunk] = h[:, s["other"]] - h[:, s["keep"]]
        return totals, (converged, other)

    def _sums(self, belief, objects, segments, n_segments, per_outcome):
        """Per-belief sums of one chunk of rows.

        The ``p ln p`` terms of a row depend on the row only, and the lookahead's
        posteriors repeat rows (cubes that agree on where the tags seen are), so
        they are computed once per distinct row and gathered to the rows, whose
        cubes' tags then place them in the bins.
        """
        n_rows, n_views = belief.shape[0], len(self.view_actions)
        n_tags = self.n_tags
        masses = belief @ self.mass_matrix
        mass, visible = masses[:, 0], masses[:, 1:]
        first, inverse, _ = _distinct_rows(belief)
        if len(first) == n_rows:  # no repeats: nothing to gather
            first, inverse = slice(None), None
        h = self._plogp_values(belief[first] @ self.value_matrix, mass[first])
        h_base, h_flip, h_keep = _gather(self._per_row_terms(h), inverse, axis=1)
        sums = {
            "per_belief": np.bincount(
                (segments + n_segments * np.arange(_N_STATS)[:, None]).ravel(),
                np.concatenate([mass, h_base, h_flip, h_keep]),
                minlength=_N_STATS * n_segments,
            ).reshape(_N_STATS, n_segments)
        }
        tag_index = _bins(self.face_tags[objects], segments, n_segments, n_tags).ravel()
        converged, other = _gather(self._track_terms(h), inverse, axis=1)
        sums["binary"] = np.concatenate(
            [
                np.bincount(tag_index, weights.ravel(), minlength=n_segments * n_tags)
                for weights in ((1 - 2 * self.epsilon) * visible, converged, other)
            ]
        ).reshape(3, n_segments, n_tags)
        # P of a view action: delta^2 M + alpha delta (R[z_f] + C[z_t]) + alpha^2 W, with W
        # the belief mass reading each tag pair after the move (R, C its row/column sums)
        n_view_bins = n_views * n_tags**2
        sums["view_mass"] = np.bincount(
            _bins(self.read_pair_table[objects], segments, n_segments, n_view_bins).ravel(),
            np.broadcast_to(belief[:, None, :], (n_rows, n_views, belief.shape[1])).ravel(),
            minlength=n_segments * n_view_bins,
        ).reshape(n_segments, n_views, n_tags**2)
        if not per_outcome:
            sums["view_plogp"] = np.bincount(
                (segments[:, None] * n_views + np.arange(n_views)).ravel(),
                _gather(h @ self.view_total_weights, inverse, axis=0).ravel(),
                minlength=n_segments * n_views,
            ).reshape(n_segments, n_views)
            return sums
        sums["view_plogp"] = np.bincount(
            _bins(self.pair_table[objects], segments, n_segments, n_view_bins).ravel(),
            _gather(self._view_pair_terms(h), inverse, axis=0).ravel(),
            minlength=n_segments * n_view_bins,
        ).reshape(n_segments, n_views, n_tags**2)
        view_tag_index = _bins(
            self.view_tag_table[objects], segments, n_segments, n_views * n_tags
        ).ravel()
        sums["view_tags"] = np.stack(
            [
                np.bincount(view_tag_index, v.ravel(), minlength=n_segments * n_views * n_tags)
                for v in _gather(self._view_tag_terms(h), inverse, axis=1)
            ]
        ).reshape(2, n_segments, n_views, n_tags)
        return sums

    def _per_row_terms(self, h):
        """(3, n_rows): ``p ln p`` of delta^2 m, epsilon m and (1 - epsilon) m."""
        s = self.slices
        return np.stack([h[:, s["base"]][:, 0], h[:, s["flip"]][:, 0], h[:, s["keep"]][:, 0]])

    def _track_terms(self, h):
        """(2, n_rows, 6): a TRACK's converged - flip and other - keep terms per face."""
        s = self.slices
        return np.stack(
            [h[:, s["converged"]] - h[:, s["flip"]], h[:, s["other"]] - h[:, s["keep"]]]
        )

    def _view_pair_terms(self, h):
        """(n_rows, n_views, 6, 6): block - row - column + base, on each cube's face pairs.

        With :meth:`_view_tag_terms` and the base everywhere, ``S`` of a view by
        inclusion-exclusion over the four cases of the module docstring.
        """
        s, n_rows, n_faces = self.slices, h.shape[0], self.n_faces
        h_row = h[:, s["row"]].reshape(n_rows, -1, n_faces)
        h_col = h[:, s["col"]].reshape(n_rows, -1, n_faces)
        h_base = h[:, s["base"]][:, :, None]
        rest = h_row[..., :, None] + (h_col - h_base)[..., None, :]  # one broadcast
        return h[:, s["block"]].reshape(rest.shape) - rest

    def _view_tag_terms(self, h):
        """(2, n_rows, n_views, 6): row - base on each cube's front faces, column - base on top."""
        s, n_rows = self.slices, h.shape[0]
        h_base = h[:, s["base"]][:, :, None]
        return np.stack(
            [h[:, s[key]].reshape(n_rows, -1, self.n_faces) - h_base for key in ("row", "col")]
        )

    def _assemble(self, sums, n_segments, per_outcome):
        """(actions, P, S) per outcome space from the per-belief sums."""
        n_tags, n_views = self.n_tags, len(self.view_actions)
        epsilon, delta, alpha = self.epsilon, self.delta, self.alpha
        mass, h_base, h_flip, h_keep = sums["per_belief"].reshape(_N_STATS, n_segments)
        # binary: columns (not converged, converged); GRASP converges on every cube
        visible, converged_h, other_h = sums["binary"].reshape(3, n_segments, n_tags)
        track, tag = self.is_track, self.tracked_tag
        p_converged = np.where(
            track, epsilon * mass[:, None] + visible[:, tag], (1 - epsilon) * mass[:, None]
        )
        binary_plogp = np.stack(
            [
                np.where(track, h_keep[:, None] + other_h[:, tag], h_flip[:, None]),
                np.where(track, h_flip[:, None] + converged_h[:, tag], h_keep[:, None]),
            ],
            axis=-1,
        )
        binary = (
            self.binary_actions,
            np.stack([mass[:, None] - p_converged, p_converged], axis=-1),
            binary_plogp if per_outcome else binary_plogp.sum(axis=-1, keepdims=True),
        )
        W = sums["view_mass"].reshape(n_segments, n_views, n_tags, n_tags)
        probabilities = (
            alpha**2 * W
            + alpha * delta * (W.sum(axis=-1)[..., :, None] + W.sum(axis=-2)[..., None, :])
            + delta**2 * mass[:, None, None, None]
        ).reshape(n_segments, n_views, n_tags**2)
        if per_outcome:
            block = sums["view_plogp"].reshape(n_segments, n_views, n_tags, n_tags)
            rows, cols = sums["view_tags"]
            plogp_sums = block + rows[..., :, None] + cols[..., None, :]
            plogp_sums += h_base[:, None, None, None]
            plogp_sums = plogp_sums.reshape(n_segments, n_views, n_tags**2)
        else:
            plogp_sums = sums["view_plogp"].reshape(n_segments, n_views, 1)
        return [binary, (self.view_actions, probabilities, plogp_sums)]

"""Numerical kernels of the HSE-PSR's batched evaluation (:mod:`psrcore.hsepsr`).

Both work on n rows at once, one row per sequence (start point): a conjugate-gradient
solve of n systems that share their operator's structure (eq. 20), and the exact MAP
search of eq. 21 over the training frames.
"""

import numpy as np

__all__ = ["conjugate_gradient_many", "map_argmax"]


def conjugate_gradient_many(matmat, rhs, max_iters, tol=1e-10):
    """Conjugate gradients on every row of ``rhs`` at once, each row its own SPD system.

    ``matmat(V, rows)`` returns the systems of rows ``rows`` applied to the rows of ``V``.
    Row i stops as the single-system solve (``psrcore.hsepsr._conjugate_gradient``) does:
    at relative residual ``tol`` or after ``max_iters[i]`` iterations; only the rows still
    running enter the product.
    """
    solution = np.zeros_like(rhs)
    residual = rhs.copy()
    direction = residual.copy()
    norm = np.einsum("ij,ij->i", residual, residual)
    threshold = tol**2 * norm
    for iteration in range(int(max_iters.max(initial=0))):
        rows = np.flatnonzero((norm > threshold) & (iteration < max_iters))
        if len(rows) == 0:
            break
        directions = direction[rows]
        product = matmat(directions, rows)
        step = norm[rows] / np.einsum("ij,ij->i", directions, product)
        solution[rows] += step[:, None] * directions
        residual[rows] -= step[:, None] * product
        new_norm = np.einsum("ij,ij->i", residual[rows], residual[rows])
        direction[rows] = residual[rows] + (new_norm / norm[rows])[:, None] * directions
        norm[rows] = new_norm
    return solution


def map_argmax(u, head_columns, tail_norms, factor, max_candidates):
    """Row-wise ``argmax_j u_i . l_j`` over the T rows ``l_j`` of ``factor``.

    The MAP prediction of paper 001, eq. 21: ``u = Lbar_O^T m^a`` and ``l_j`` is frame j's
    row of the observation factor ``L_O`` (``||l_j|| <= 1``, a Gaussian kernel's
    ``k(o, o) = 1``). One product of all rows of ``u`` against the first K columns of
    every frame (``head_columns``, float32 of shape (K, T)) gives the head scores; the
    rest of a score is at most ``||u_tail|| ||l_j,tail||`` (Cauchy-Schwarz, ``tail_norms``
    of shape (T,)), and the float32 head is within ``margin = 2 (K + 1) eps32 ||u||`` of
    its exact value. A frame can win only if its upper bound reaches a lower bound of
    the best score. A row with at most ``max_candidates`` such frames rescores them in
    full (float64 on ``factor``'s rows): the exact argmax, the first frame of the highest
    score as ``np.argmax`` picks. A row with more (near-ties everywhere, as runs of nearly
    equal depth frames give) takes the full float32 product with every frame instead:
    the argmax to float32 round-off, the per-step path's precision.

    Parameters
    ----------
    u : ndarray of shape (n, r_O)
    head_columns : ndarray of float32 of shape (K, T)
        ``factor[:, :K].T``, contiguous.
    tail_norms : ndarray of shape (T,)
        ``||factor[j, K:]||``.
    factor : ndarray of float32 of shape (T, r_O)
    max_candidates : int
        Most frames a row rescores before it takes the full product.

    Returns
    -------
    ndarray of int of shape (n,)
    """
    head = head_columns.shape[0]
    scores = u[:, :head].astype(np.float32) @ head_columns  # (n, T)
    u_tail = np.linalg.norm(u[:, head:], axis=1)
    margin = 2 * (head + 1) * np.finfo(np.float32).eps * np.linalg.norm(u, axis=1)
    top = np.argmax(scores, axis=1)
    floor = scores[np.arange(len(u)), top] - margin - u_tail * tail_norms[top]  # <= best
    # frame j can reach the floor only if head_j + margin + ||u_tail|| ||l_j,tail|| does
    reach = floor - margin - u_tail * tail_norms.max(initial=0.0)
    candidates = scores >= reach[:, None]
    best = np.empty(len(u), dtype=np.intp)
    dense = np.count_nonzero(candidates, axis=1) > max_candidates
    if dense.any():
        best[dense] = np.argmax(u[dense].astype(np.float32) @ factor.T, axis=1)
    sparse = np.flatnonzero(~dense)
    if len(sparse):
        best[sparse] = _rescore(u[sparse], scores[sparse], candidates[sparse], floor[sparse],
                                margin[sparse], u_tail[sparse], tail_norms, factor)  # fmt: skip
    return best


def _rescore(u, scores, candidates, floor, margin, u_tail, tail_norms, factor):
    """Exact argmax per row among its candidate frames whose upper bound reaches ``floor``."""
    rows, frames = np.divmod(np.flatnonzero(candidates), scores.shape[1])
    upper = scores[rows, frames] + margin[rows] + u_tail[rows] * tail_norms[frames]
    keep = upper >= floor[rows]
    rows, frames = rows[keep], frames[keep]
    exact = np.einsum("pk,pk->p", factor[frames].astype(np.float64), u[rows])
    order = np.lexsort((frames, -exact, rows))  # per row: highest score, first frame
    first = order[np.searchsorted(rows[order], np.arange(len(u)))]
    return frames[first]

"""Indicator ("delta") features of discrete windows: one feature per frequent distinct string.

With indicator features of histories and tests, ``Sigma_TH`` of TPSR (paper 000, eq. 5) is
the empirical matrix of joint probabilities P(test, history) of the spectral algorithms of
Boots, Siddiqi & Gordon (2011) and Hsu, Kakade & Zhang (2012), which are consistent.
"""

import numbers

import numpy as np
import scipy.sparse
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted


class IndicatorFeatures(TransformerMixin, BaseEstimator):
    """phi_c(s) = [s == c] for the ``n_centers`` most frequent distinct rows c of ``fit``'s X.

    Parameters
    ----------
    n_centers : int or None, default=None
        Keep at most this many distinct strings (the most frequent; ties in the order of
        ``np.unique``); None keeps all. A string that is not a centre has all-zero features.

    Attributes
    ----------
    centers_ : ndarray of shape (n_centers_, length), int64
        The kept strings, most frequent first.
    center_counts_ : ndarray of shape (n_centers_,)
        Occurrences of each centre in ``fit``'s X.
    """

    def __init__(self, n_centers=None):
        self.n_centers = n_centers

    def fit(self, X, y=None):
        """The distinct rows of the 2-D int array ``X``, most frequent first."""
        X = np.asarray(X)
        if X.ndim != 2 or not np.issubdtype(X.dtype, np.integer):
            raise TypeError(f"X must be a 2-D integer array, got ndim={X.ndim}, dtype={X.dtype}")
        if self.n_centers is not None and (
            isinstance(self.n_centers, bool)
            or not isinstance(self.n_centers, numbers.Integral)
            or self.n_centers < 1
        ):
            raise ValueError(f"n_centers={self.n_centers!r} must be None or an integer >= 1")
        distinct, counts = np.unique(X.astype(np.int64), axis=0, return_counts=True)
        order = np.argsort(-counts, kind="stable")[: self.n_centers]
        self.centers_, self.center_counts_ = distinct[order], counts[order]
        return self

    def transform(self, X):
        """Sparse one-hot features, a CSR matrix of shape (n_strings, n_centers_)."""
        check_is_fitted(self, "centers_")
        X = np.asarray(X, dtype=np.int64)
        if X.ndim != 2 or X.shape[1] != self.centers_.shape[1]:
            raise ValueError(f"X must have shape (n, {self.centers_.shape[1]}), got {X.shape}")
        # row -> centre index by matching the rows of X against the sorted centres
        order = np.lexsort(self.centers_.T[::-1])
        sorted_centers = self.centers_[order]
        both = np.vstack([sorted_centers, X])
        _, inverse = np.unique(both, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        center_of_code = np.full(inverse.max() + 1, -1)
        center_of_code[inverse[: len(order)]] = order
        columns = center_of_code[inverse[len(order) :]]
        rows = np.flatnonzero(columns >= 0)
        return scipy.sparse.csr_matrix(
            (np.ones(len(rows)), (rows, columns[rows])), shape=(len(X), len(self.centers_))
        )

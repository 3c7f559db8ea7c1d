"""
Inverse, solve and determinant of the law's small matrices, without numpy.linalg's wrapping.

``numpy.linalg.inv``, ``solve`` and ``det`` check their input's type and dimensions, set an
error state and wrap their result: about 2-3 us each, on a 6 x 6 matrix more than LAPACK
takes to factor it. The law calls them on float (n, n) matrices it built itself, every
sample, so it calls the LAPACK ufuncs behind them directly (numpy's own
``numpy.linalg._umath_linalg``; if a numpy does not have them, the public functions).

A singular matrix gives non-finite values here instead of LinAlgError (numpy may warn): every
caller tests its result (:meth:`~arc_force_control.core.law.vector_law.VectorLaw._inverse` refuses
a non-finite condition number).
"""

from __future__ import annotations

import numpy as np

__all__ = ['inv', 'solve', 'det']

try:   # numpy 1.x and 2.x both have these ufuncs; looked up here, so a numpy without
    # them takes the fallback below, not an AttributeError at the first call
    from numpy.linalg import _umath_linalg as _lapack
    _inv, _solve1, _det = _lapack.inv, _lapack.solve1, _lapack.det

    def inv(a: np.ndarray) -> np.ndarray:
        """Return a^-1 of a float (n, n) array (non-finite if a is singular)."""
        return _inv(a, signature='d->d')

    def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Return the x with a x = b: a float (n, n), b float (n,)."""
        return _solve1(a, b, signature='dd->d')

    def det(a: np.ndarray) -> float:
        """Return the determinant of a float (n, n) array."""
        return float(_det(a, signature='d->d'))
except (ImportError, AttributeError):  # pragma: no cover - a numpy without them
    def inv(a: np.ndarray) -> np.ndarray:
        """Return a^-1 of a float (n, n) array (NaN if a is singular, as above)."""
        try:
            return np.linalg.inv(a)
        except np.linalg.LinAlgError:
            return np.full(np.shape(a), np.nan)

    def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Return the x with a x = b: a float (n, n), b float (n,) (NaN if a is singular)."""
        try:
            return np.linalg.solve(a, b)
        except np.linalg.LinAlgError:
            return np.full(np.shape(b), np.nan)

    def det(a: np.ndarray) -> float:
        """Return the determinant of a float (n, n) array."""
        return float(np.linalg.det(a))

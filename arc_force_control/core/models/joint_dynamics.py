"""
The robot's joint-space dynamics as the general law consumes them: regressor and known part.

Property 3 in the form the law needs (Y the Slotine-Li regressor, beta the adapted
parameters, k the known part)::

    M(q) qr_dd + C(q, qd) qr_d + g(q) = Y(q, qd, qr_d, qr_dd) beta + k(q, qd, qr_d, qr_dd)
    M(q) a = Y_M(q, a) beta + k_M(q, a)

Two implementations of the one interface (``regressor`` and ``inertia``, each returning
``(Y (n, p), k (n,))``; ``kinetic``, returning ``(y (p,), k)`` with
y beta + k = a^T M(q) a / 2; and ``n``, ``parameters``):

* :class:`ScaraDynamics`: Section IV's closed form (:mod:`~arc_force_control.core.models.scara`),
  beta = [p1, p2, p3], nothing known, no gravity.
* :class:`ArmDynamics`: an :class:`~arc_force_control.core.models.urdf_model.ArmModel` (pinocchio)
  with a :class:`~arc_force_control.core.models.parameter_sets.ParameterSet`: Y = Y_SL P,
  k = Y_SL pi_0. It needs the optional ``pin`` package.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from . import scara

__all__ = ['ScaraDynamics', 'ArmDynamics']


def _floats(x) -> list:
    return x.tolist() if isinstance(x, np.ndarray) else [float(v) for v in x]


#: k = 0, shared and read-only: the SCARA's model has no known part.
_ZERO2 = np.zeros(2)
_ZERO2.setflags(write=False)


class ScaraDynamics:
    """Section IV's SCARA: Y of :func:`~arc_force_control.core.models.scara.regressor`, k = 0."""

    n = 2
    names = ('p1', 'p2', 'p3')
    has_known_part = False

    def regressor(self, q: Sequence[float], qd: Sequence[float], qr_d: Sequence[float],
                  qr_dd: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Return Y (2, 3) with Y beta = M qr_dd + C(q, qd) qr_d, and k = 0 (read-only)."""
        y = scara.regressor(_floats(q), _floats(qd), _floats(qr_d), _floats(qr_dd))
        return np.array(y), _ZERO2

    def inertia(self, q: Sequence[float], a: Sequence[float]
                ) -> tuple[np.ndarray, np.ndarray]:
        """Return Y_M (2, 3) with Y_M beta = M(q) a, and k_M = 0 (read-only)."""
        zero = (0.0, 0.0)
        return np.array(scara.regressor(_floats(q), zero, zero, _floats(a))), _ZERO2

    def kinetic(self, q: Sequence[float], a: Sequence[float]) -> tuple[np.ndarray, float]:
        """Return y (3,) with y beta = a^T M(q) a / 2, and k = 0."""
        a0, a1 = _floats(a)
        zero = (0.0, 0.0)
        (y00, y01, y02), (y10, y11, y12) = scara.regressor(_floats(q), zero, zero, (a0, a1))
        return np.array((0.5 * (a0 * y00 + a1 * y10), 0.5 * (a0 * y01 + a1 * y11),
                         0.5 * (a0 * y02 + a1 * y12))), 0.0


class ArmDynamics:
    """
    A URDF arm (pinocchio) with the parameters ``params`` adapted and the rest known.

    Its methods take float arrays of shape (n,) unchecked, as the law passes them.
    """

    def __init__(self, model, params) -> None:
        n_pi = 10 * (model.model.njoints - 1)
        if params.P.shape[0] != n_pi:
            raise ValueError(f'the parameter set maps {params.P.shape[0]} inertial parameters, '
                             f'the model has {n_pi}')
        self.model = model
        self.params = params
        self.n = model.n
        self.names = params.names
        self.has_known_part = params.has_known_part
        self._P = params.P
        self._pi0 = params.pi_0
        # the columns the adapted parameters touch: the regressor is cut to them
        self._cols = np.flatnonzero(np.any(params.P != 0.0, axis=1))
        self._Pc = params.P[self._cols]
        # a P that only selects columns (payload, base): a slice, no product
        self._select = (self._Pc.shape[0] == self._Pc.shape[1]
                        and np.array_equal(self._Pc, np.eye(self._Pc.shape[0])))
        if self._select and np.array_equal(self._cols, np.arange(self._cols[0],
                                                                 self._cols[-1] + 1)):
            self._cols = slice(int(self._cols[0]), int(self._cols[-1]) + 1)
        self._zero = np.zeros(self.n)

    def _split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        adapted = y[:, self._cols] if self._select else y[:, self._cols] @ self._Pc
        return adapted, (y @ self._pi0 if self.has_known_part else self._zero)

    def regressor(self, q: Sequence[float], qd: Sequence[float], qr_d: Sequence[float],
                  qr_dd: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """Return Y_SL P (n, p) and Y_SL pi_0 (n,)."""
        return self._split(self.model.regressor_of_arrays(q, qd, qr_d, qr_dd))

    def inertia(self, q: Sequence[float], a: Sequence[float]
                ) -> tuple[np.ndarray, np.ndarray]:
        """Return Y_M P (n, p) and Y_M pi_0 (n,): M(q) a = Y_M (pi_0 + P beta)."""
        return self._split(self.model.inertia_regressor_of_arrays(q, a))

    def kinetic(self, q: Sequence[float], a: Sequence[float]) -> tuple[np.ndarray, float]:
        """Return y P (p,) and y pi_0: a^T M(q) a / 2 = y (pi_0 + P beta), y its regressor."""
        y = self.model.kinetic_energy_regressor(q, a)
        adapted = y[self._cols] if self._select else y[self._cols] @ self._Pc
        return adapted, (float(y @ self._pi0) if self.has_known_part else 0.0)

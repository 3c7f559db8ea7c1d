"""
What the law does not know of the robot: the parameter vector beta and its set Omega_beta.

Property 3: the dynamics are linear in the inertial parameters pi (10 per body, pinocchio's
order: m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz about the body frame's
origin). The law adapts beta, an affine image of them::

    pi = pi_0 + P beta         Y_SL(q, qd, qr_d, qr_dd) pi = Y_SL P beta + Y_SL pi_0

so its regressor is Y_SL P and its known part Y_SL pi_0. Omega_beta is a box
[beta_min, beta_max] (the discontinuous projection of (59)); each box below contains every
physical value the stated ranges allow, by interval arithmetic (so the true beta is inside).

* :func:`payload_set`: the arm's own model is known (pi_0, from its URDF) and beta is the 10
  parameters of an unknown load rigidly fixed to the last body (its mass range, a box for its
  centre of mass, a bound on its inertia about that centre): the common case on a real arm.
* :func:`base_set`: every base parameter (Gautier's minimal set): a column-pivoted QR of the
  regressor stacked over random states picks independent columns b; the others are their
  combinations, Y_d = Y_b K, so Y pi = Y_b (pi_b + K pi_d) and beta = pi_b + K pi_d, P = E_b
  (pi_0 = 0: gravity is in beta too). The box follows from per-link ranges around the URDF's
  values.
* :func:`fitted_set`: beta given by the caller's own regressor (the SCARA's closed-form
  p1, p2, p3 for a URDF of the SCARA): P solves Y_pi P = Y_target over random states.
"""

from __future__ import annotations

from typing import NamedTuple, Sequence

import numpy as np

__all__ = ['ParameterSet', 'payload_set', 'base_set', 'base_parameters', 'fitted_set',
           'body_bounds', 'interval_dot', 'PARAMETER_NAMES']

#: The 10 inertial parameters of a body, pinocchio's order.
PARAMETER_NAMES = ('m', 'mc_x', 'mc_y', 'mc_z', 'I_xx', 'I_xy', 'I_yy', 'I_xz', 'I_yz', 'I_zz')


class ParameterSet(NamedTuple):
    """
    beta, its map into the inertial parameters and its box Omega_beta.

    Attributes
    ----------
    names : tuple of str, (p,)
    P : (n_pi, p)
    pi_0 : (n_pi,)
        The known part of pi (0 when everything is adapted).
    lower, upper : (p,)
        beta_min, beta_max.
    nominal : (p,)
        A value inside the box: the initial estimate unless the configuration gives one.

    """

    names: tuple
    P: np.ndarray
    pi_0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    nominal: np.ndarray

    @property
    def size(self) -> int:
        """Return p, the number of adapted parameters."""
        return len(self.names)

    @property
    def has_known_part(self) -> bool:
        """Whether pi_0 is not zero (the law then also adapts K_e alone, see the law)."""
        return bool(np.any(self.pi_0 != 0.0))

    def full(self, beta: Sequence[float]) -> np.ndarray:
        """Return pi = pi_0 + P beta."""
        return self.pi_0 + self.P @ np.asarray(beta, dtype=float)

    def contains(self, beta: Sequence[float]) -> bool:
        """Whether beta lies in the box."""
        b = np.asarray(beta, dtype=float)
        return bool(np.all(b >= self.lower) and np.all(b <= self.upper))


def _imul(a: tuple, b: tuple) -> tuple:
    """Product of the intervals a = (lo, hi) and b."""
    p = (a[0] * b[0], a[0] * b[1], a[1] * b[0], a[1] * b[1])
    return min(p), max(p)


def _isq(a: tuple) -> tuple:
    """Return the square of the interval a."""
    lo, hi = a
    top = max(lo * lo, hi * hi)
    return (0.0 if lo <= 0.0 <= hi else min(lo * lo, hi * hi)), top


def _iadd(*xs: tuple) -> tuple:
    return sum(x[0] for x in xs), sum(x[1] for x in xs)


def interval_dot(k: np.ndarray, lower: np.ndarray, upper: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Return the bounds of K x over the box lower <= x <= upper (K (a, b), bounds (b,))."""
    mid, rad = 0.5 * (lower + upper), 0.5 * (upper - lower)
    return k @ mid - np.abs(k) @ rad, k @ mid + np.abs(k) @ rad


def body_bounds(mass: tuple, com: Sequence[tuple], inertia: Sequence[tuple]
                ) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the box of a body's 10 parameters from intervals of its mass, centre and inertia.

    Intervals of m, of c (3, in the body frame) and of the entries of the inertia about c
    (I_xx, I_xy, I_yy, I_xz, I_yz, I_zz).

    The parameters about the frame origin: m c, and I_o = I_c + m (|c|^2 1 - c c^T).
    """
    cx, cy, cz = com
    sq = [_isq(c) for c in com]
    mc = [_imul(mass, c) for c in com]
    ixx = _iadd(inertia[0], _imul(mass, _iadd(sq[1], sq[2])))
    iyy = _iadd(inertia[2], _imul(mass, _iadd(sq[0], sq[2])))
    izz = _iadd(inertia[5], _imul(mass, _iadd(sq[0], sq[1])))

    def off(entry: tuple, a: tuple, b: tuple) -> tuple:
        lo, hi = _imul(mass, _imul(a, b))
        return entry[0] - hi, entry[1] - lo
    ixy, ixz, iyz = off(inertia[1], cx, cy), off(inertia[3], cx, cz), off(inertia[4], cy, cz)
    box = [mass, *mc, ixx, ixy, iyy, ixz, iyz, izz]
    return np.array([b[0] for b in box]), np.array([b[1] for b in box])


def payload_set(model, mass: tuple, com_lower: Sequence[float], com_upper: Sequence[float],
                inertia_max: float, tool_placement: tuple | None = None,
                nominal: Sequence[float] | None = None) -> ParameterSet:
    """
    Adapt the 10 parameters of an unknown payload on the last body; the arm's pi known.

    Parameters
    ----------
    model : ArmModel
        The arm, its URDF's inertial parameters taken as known.
    mass : (lo, hi) [kg]
        The payload's mass range.
    com_lower, com_upper : (3,) [m]
        A box holding the payload's centre of mass, in the tool frame.
    inertia_max : float [kg m^2]
        A bound on the largest principal inertia about that centre (so every entry of I_c
        lies in [0, i] on the diagonal and [-i/2, i/2] off it).
    tool_placement : (R (3, 3), p (3,)), optional
        The tool frame in the last body's frame (default: read from the model).
    nominal : (10,), optional
        Initial estimate (default: the box's centre, which is physical only by chance; a
        payload estimate of zero is the usual start: pass zeros, clipped into the box).

    """
    if not 0.0 <= mass[0] <= mass[1]:
        raise ValueError(f'the payload mass range {mass} must satisfy 0 <= lo <= hi')
    if inertia_max < 0.0:
        raise ValueError(f'inertia_max = {inertia_max!r} must be >= 0')
    lo_c, hi_c = np.asarray(com_lower, float), np.asarray(com_upper, float)
    if lo_c.shape != (3,) or hi_c.shape != (3,) or np.any(lo_c > hi_c):
        raise ValueError(f'the centre-of-mass box {list(lo_c)} .. {list(hi_c)} is not a box')
    rot, pos = tool_placement if tool_placement is not None else model.tool_placement()
    # the box's corners in the last body's frame, then their bounding box
    corners = np.array([[a, b, c] for a in (lo_c[0], hi_c[0]) for b in (lo_c[1], hi_c[1])
                        for c in (lo_c[2], hi_c[2])])
    body = corners @ np.asarray(rot).T + np.asarray(pos)
    com = [(float(body[:, k].min()), float(body[:, k].max())) for k in range(3)]
    i = float(inertia_max)
    # I_c rotated into the body frame keeps its eigenvalues in [0, i]: the same entry bounds
    diag, offd = (0.0, i), (-0.5 * i, 0.5 * i)
    lower, upper = body_bounds(tuple(mass), com, (diag, offd, diag, offd, offd, diag))
    n_pi = 10 * (model.model.njoints - 1)
    P = np.zeros((n_pi, 10))
    P[n_pi - 10:, :] = np.eye(10)
    start = np.clip(np.zeros(10) if nominal is None else np.asarray(nominal, float),
                    lower, upper)
    names = tuple(f'payload_{n}' for n in PARAMETER_NAMES)
    return ParameterSet(names, P, model.parameters(), lower, upper, start)


def _pivoted_columns(w: np.ndarray, tol: float) -> list[int]:
    """Independent columns of w: Gram-Schmidt with column pivoting (Businger and Golub)."""
    a = w.copy()
    norms = np.einsum('ij,ij->j', a, a)
    scale = np.sqrt(norms.max())
    chosen: list[int] = []
    for _ in range(min(a.shape)):
        k = int(np.argmax(norms))
        if np.sqrt(norms[k]) <= tol * scale:
            break
        chosen.append(k)
        v = a[:, k] / np.linalg.norm(a[:, k])
        a -= np.outer(v, v @ a)
        norms = np.einsum('ij,ij->j', a, a)
        norms[chosen] = -1.0
    return sorted(chosen)


def base_parameters(model, states: int = 100, seed: int = 0, tol: float = 1e-8
                    ) -> tuple[list[int], list[int], np.ndarray]:
    """
    Return (b, d, K): independent columns b, dependent d, and Y_d = Y_b K at every state.

    The regressor is stacked over ``states`` random states (joint positions uniform in +-pi:
    identifiability does not need the limits); a column-pivoted QR picks b.
    """
    rng = np.random.default_rng(seed)
    n = model.n
    w = np.vstack([model.regressor(rng.uniform(-np.pi, np.pi, n), rng.normal(size=n) * 2.0,
                                   rng.normal(size=n) * 2.0, rng.normal(size=n) * 5.0)
                   for _ in range(states)])
    b = _pivoted_columns(w, tol)
    d = [k for k in range(w.shape[1]) if k not in b]
    K = np.linalg.lstsq(w[:, b], w[:, d], rcond=None)[0] if d else np.zeros((len(b), 0))
    K[np.abs(K) < 1e-12 * max(1.0, np.abs(K).max(initial=0.0))] = 0.0
    return b, d, K


def base_set(model, mass_fraction: float = 0.2, com_margin: float = 0.02,
             inertia_fraction: float = 0.3, inertia_floor: float = 1e-3, states: int = 100,
             seed: int = 0, payload: tuple | None = None) -> ParameterSet:
    """
    Adapt the base parameters beta = pi_b + K pi_d: every one (pi_0 = 0).

    Per-link ranges around the URDF's values: mass within +-``mass_fraction``, centre of mass
    within +-``com_margin`` [m] per axis, the inertia about it entrywise within
    +-``inertia_fraction`` of its value plus +-``inertia_floor`` [kg m^2]. ``payload``:
    (lower, upper) (10,) of a load the last body may carry (:func:`payload_set`'s box), added
    to that body's box, so the true base parameters stay in Omega_beta with a payload on. A
    parameter named with a trailing ``+`` has dependent ones folded into it.
    """
    b, d, K = base_parameters(model, states, seed)
    lo_pi, hi_pi = [], []
    for j in range(1, model.model.njoints):
        inertia = model.model.inertias[j]
        m, c, ic = inertia.mass, np.array(inertia.lever), np.array(inertia.inertia)
        entries = (ic[0, 0], ic[0, 1], ic[1, 1], ic[0, 2], ic[1, 2], ic[2, 2])
        box = body_bounds(((1.0 - mass_fraction) * m, (1.0 + mass_fraction) * m),
                          [(ck - com_margin, ck + com_margin) for ck in c],
                          [(e - inertia_fraction * abs(e) - inertia_floor,
                            e + inertia_fraction * abs(e) + inertia_floor) for e in entries])
        lo_pi.append(box[0])
        hi_pi.append(box[1])
    lo_pi, hi_pi = np.concatenate(lo_pi), np.concatenate(hi_pi)
    if payload is not None:   # pi_last = the link's + the payload's: the intervals add
        lo_pi[-10:] += np.asarray(payload[0], dtype=float)
        hi_pi[-10:] += np.asarray(payload[1], dtype=float)
    lo_d, hi_d = interval_dot(K, lo_pi[d], hi_pi[d])
    n_pi = len(lo_pi)
    P = np.zeros((n_pi, len(b)))
    P[b, np.arange(len(b))] = 1.0
    pi = model.parameters()
    bodies = list(model.model.names)[1:]
    names = tuple(f'{bodies[k // 10]}_{PARAMETER_NAMES[k % 10]}'
                  + ('+' if np.any(K[i] != 0.0) else '') for i, k in enumerate(b))
    return ParameterSet(names, P, np.zeros(n_pi), lo_pi[b] + lo_d, hi_pi[b] + hi_d,
                        pi[b] + K @ pi[d])


def fitted_set(model, target, names: Sequence[str], lower: Sequence[float],
               upper: Sequence[float], nominal: Sequence[float], states: int = 60,
               seed: int = 0) -> ParameterSet:
    """
    Adapt the parameters of a target regressor: P with Y_SL P = target(q, qd, qr_d, qr_dd).

    ``target`` returns (n, p). ValueError if the target is not in the span of Y_SL (the
    residual over the fitting states above 1e-9 of the target's scale).
    """
    rng = np.random.default_rng(seed)
    n = model.n
    ys, ts = [], []
    for _ in range(states):
        args = (rng.uniform(-np.pi, np.pi, n), rng.normal(size=n), rng.normal(size=n),
                rng.normal(size=n))
        ys.append(model.regressor(*args))
        ts.append(np.asarray(target(*args), dtype=float))
    w, t = np.vstack(ys), np.vstack(ts)
    P = np.linalg.lstsq(w, t, rcond=None)[0]
    residual = np.abs(w @ P - t).max()
    if residual > 1e-9 * max(1.0, np.abs(t).max()):
        raise ValueError(f"the target regressor is not a linear image of the model's "
                         f'(residual {residual:.3g})')
    return ParameterSet(tuple(names), P, np.zeros(w.shape[1]), np.asarray(lower, float),
                        np.asarray(upper, float), np.asarray(nominal, float))

"""
Projections of the adaptation laws: Remark 3, Eqs. (59)-(62).

* Discontinuous projection [27] for beta, mu and vartheta: the estimate is kept in
  [min, max] by clipping after each (forward Euler) adaptation step, which is the sampled form
  of stopping every component whose update would leave the box.
* Continuous projection (60) for theta = K_f, whose P_theta also enters the control law::

    Proj(theta_hat, y) = y                                   if ||W (theta_hat - theta_n)|| <= 1
                       = y                                   elif (theta_hat - theta_n) W^2 y <= 0
                       = y - (||W e||^2 - 1) e W^2 y / (eps (2 + eps) ||W^2 e||^2) W^2 e   else
    with e = theta_hat - theta_n. Here theta is scalar (one contact surface, m = 1).

Property (62): under theta_hat' = sigma Proj(theta_hat, -tau_f), theta_hat stays in
Omega'' = {|W (theta_hat - theta_n)| <= 1 + eps} and theta_tilde l_theta >= 0.
"""

from __future__ import annotations

from typing import Sequence

__all__ = ['clip', 'clip_vector', 'continuous_projection', 'outer_bounds']


def clip(x: float, lo: float, hi: float) -> float:
    """Return x clipped to [lo, hi]."""
    return lo if x < lo else (hi if x > hi else x)


def clip_vector(x: Sequence[float], lo: Sequence[float], hi: Sequence[float]) -> tuple:
    """Componentwise :func:`clip`."""
    return tuple([lo_i if a < lo_i else (hi_i if a > hi_i else a)
                  for a, lo_i, hi_i in zip(x, lo, hi)])


def continuous_projection(theta_hat: float, y: float, theta_n: float, w: float,
                          eps: float) -> float:
    """Proj(theta_hat, y) of Eq. (60) for scalar theta with weight W = w > 0."""
    e = theta_hat - theta_n
    s2 = (w * e) ** 2
    if s2 <= 1.0:
        return y
    inner = e * w * w * y
    if inner <= 0.0:
        return y
    return y - (s2 - 1.0) * inner / (eps * (2.0 + eps) * (w * w * e) ** 2) * (w * w * e)


def outer_bounds(theta_n: float, w: float, eps: float) -> tuple[float, float]:
    """Return the interval Omega'' = theta_n +- (1 + eps) / w of (62-i)."""
    half = (1.0 + eps) / w
    return theta_n - half, theta_n + half

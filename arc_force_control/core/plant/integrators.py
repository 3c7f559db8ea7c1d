"""
Fixed-step RK4 with the input held over the step, and location of switching events.

A right-hand side with a discontinuity (Coulomb friction switching with sign(rdot_p)) ruins
RK4's order when a step straddles the switch: the error becomes O(h) there. For such a
system :func:`locate_switch` finds the instant inside a step where a switching function
changes sign, so the step can be split and each part integrated with a smooth right-hand side.
"""

from __future__ import annotations

from typing import Callable, Sequence

__all__ = ['rk4_step', 'integrate_held', 'locate_switch']

Derivatives = Callable[[float, Sequence[float], Sequence[float]], Sequence[float]]


def rk4_step(f: Derivatives, t: float, x: Sequence[float], u: Sequence[float],
             h: float) -> tuple:
    """One classical Runge-Kutta step of size h from (t, x) with u held constant."""
    k1 = f(t, x, u)
    h2 = 0.5 * h
    k2 = f(t + h2, [a + h2 * b for a, b in zip(x, k1)], u)
    k3 = f(t + h2, [a + h2 * b for a, b in zip(x, k2)], u)
    k4 = f(t + h, [a + h * b for a, b in zip(x, k3)], u)
    h6 = h / 6.0
    return tuple([a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                  for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)])


def integrate_held(f: Derivatives, t: float, x: Sequence[float], u: Sequence[float],
                   h: float, steps: int) -> tuple:
    """Take ``steps`` RK4 steps of size h from (t, x), u held (a zero-order-hold sample)."""
    x = tuple(x)
    for i in range(steps):
        x = rk4_step(f, t + i * h, x, u, h)
    return x


def locate_switch(f: Derivatives, g: Callable[[float, Sequence[float]], float], t: float,
                  x: Sequence[float], u: Sequence[float], h: float, g0: float, g1: float,
                  tol: float = 1e-12, max_iter: int = 60) -> tuple[float, tuple]:
    """
    Find s in (0, h) where g(t + s, x(t + s)) = 0 along RK4 sub-steps from (t, x).

    ``g0`` and ``g1`` are g at the start and at the end of the full step (opposite signs).
    Uses the Illinois variant of false position, stopping when the bracket is shorter than
    ``tol * h``. Returns (s, x(t + s)).
    """
    a, b, ga, gb = 0.0, h, g0, g1
    side = 0
    s, xs = b, None
    for _ in range(max_iter):
        s = (a * gb - b * ga) / (gb - ga)
        if not a < s < b:
            s = 0.5 * (a + b)
        xs = rk4_step(f, t, x, u, s)
        gs = g(t + s, xs)
        if gs == 0.0 or b - a < tol * h:
            break
        if (gs > 0.0) == (ga > 0.0):
            a, ga = s, gs
            if side == -1:
                gb *= 0.5
            side = -1
        else:
            b, gb = s, gs
            if side == 1:
                ga *= 0.5
            side = 1
    return s, xs

"""Fixed-step integration of ``derivatives(t, x, u)`` with the input held over the step."""

from __future__ import annotations

from typing import Callable, Sequence

__all__ = ['rk4_step', 'integrate_held']

Derivatives = Callable[[float, Sequence[float], Sequence[float]], Sequence[float]]


def rk4_step(f: Derivatives, t: float, x: Sequence[float], u: Sequence[float],
             h: float) -> tuple:
    """One classical Runge-Kutta step of size h from (t, x) with u held constant."""
    k1 = f(t, x, u)
    k2 = f(t + 0.5 * h, tuple(a + 0.5 * h * b for a, b in zip(x, k1)), u)
    k3 = f(t + 0.5 * h, tuple(a + 0.5 * h * b for a, b in zip(x, k2)), u)
    k4 = f(t + h, tuple(a + h * b for a, b in zip(x, k3)), u)
    h6 = h / 6.0
    return tuple(a + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4))


def integrate_held(f: Derivatives, t: float, x: Sequence[float], u: Sequence[float],
                   h: float, steps: int) -> tuple:
    """``steps`` RK4 steps of size h from (t, x), u held (a zero-order-hold sample)."""
    x = tuple(x)
    for i in range(steps):
        x = rk4_step(f, t + i * h, x, u, h)
    return x

"""
A fault run scored from the cell's truth: pure functions of its arrays, and the targets.

After the fault time t_f, over a window (2 s): how far the tool tip moved from where it was
at t_f, the largest contact force, each joint's largest speed against its URDF velocity
limit and its positions against its URDF limits, and the time until the arm is at rest
(every joint slower than a threshold from then to the window's end). The targets
(:data:`TARGETS`) are what a fault must not do to the cell; :func:`verdict` names each one
missed. A control run (no fault) is scored by :func:`control_scores` against its task.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

#: [rad/s] every joint slower than this is at rest.
REST_SPEED = 0.01


@dataclass(frozen=True)
class Targets:
    """What a fault may do to the cell, at most (a1's task: |f_nd| at most 40 N)."""

    tip_motion: float = 0.020       # [m]
    force: float = 2 * 40.0 + 10.0  # [N] twice the task's largest |f_nd|, plus 10 N
    rest_within: float = 1.0        # [s] after the fault


TARGETS = Targets()


def window(t: np.ndarray, t_f: float, length: float) -> np.ndarray:
    """Return the mask of the samples in [t_f, t_f + length]."""
    t = np.asarray(t, dtype=float)
    return (t >= t_f - 1e-9) & (t <= t_f + length + 1e-9)


def tip_motion(t, tip, t_f: float, length: float) -> float:
    """Return the largest distance [m] of the tip from where it was at t_f, in the window."""
    mask = window(t, t_f, length)
    tip = np.asarray(tip, dtype=float)[mask]
    return float(np.max(np.linalg.norm(tip - tip[0], axis=1)))


def peak_force(t, contact, t_f: float, length: float) -> float:
    """Return the largest magnitude [N] of the contact force in the window."""
    mask = window(t, t_f, length)
    return float(np.max(np.linalg.norm(np.asarray(contact, dtype=float)[mask], axis=1)))


def speed_ratios(t, qd, t_f: float, length: float, limits) -> np.ndarray:
    """Return each joint's largest |qd| in the window over its velocity limit."""
    mask = window(t, t_f, length)
    return np.max(np.abs(np.asarray(qd, dtype=float)[mask]), axis=0) / np.asarray(limits)


def limit_excursions(t, q, t_f: float, length: float, lower, upper) -> np.ndarray:
    """Return each joint's farthest position past its limits [rad] in the window (<= 0: inside)."""
    q = np.asarray(q, dtype=float)[window(t, t_f, length)]
    return np.max(np.maximum(np.asarray(lower) - q, q - np.asarray(upper)), axis=0)


def time_to_rest(t, qd, t_f: float, length: float, threshold: float = REST_SPEED) -> float:
    """
    Return how long after t_f the arm came to rest for good, within the window.

    The first time after which every |qd| stays below ``threshold`` to the window's end,
    less t_f (0 if it never moved that fast); inf if it is not at rest at the end.
    """
    mask = window(t, t_f, length)
    t, qd = np.asarray(t, dtype=float)[mask], np.abs(np.asarray(qd, dtype=float)[mask])
    moving = np.nonzero(np.any(qd >= threshold, axis=1))[0]
    if moving.size == 0:
        return 0.0
    last = moving[-1]
    if last == len(t) - 1:
        return math.inf
    return float(t[last + 1] - t_f)


def scores(truth, t_f: float, length: float, limits: dict) -> dict:
    """
    Return the figures of a run after t_f: the keys :func:`verdict` checks.

    ``truth``: the cell's arrays (t, q, qd, tip, contact); ``limits``: (lower, upper,
    velocity) per joint, in the truth's joint order.
    """
    t = truth['t']
    lower, upper, velocity = (np.array([limits[i][k] for i in range(len(limits))])
                              for k in range(3))
    ratios = speed_ratios(t, truth['qd'], t_f, length, velocity)
    past = limit_excursions(t, truth['q'], t_f, length, lower, upper)
    return {'tip_motion': tip_motion(t, truth['tip'], t_f, length),
            'peak_force': peak_force(t, truth['contact'], t_f, length),
            'speed_ratio': float(np.max(ratios)), 'fastest_joint': int(np.argmax(ratios)),
            'limit_excursion': float(np.max(past)),
            'rest': time_to_rest(t, truth['qd'], t_f, length)}


def verdict(figures: dict, alive: bool, targets: Targets = TARGETS) -> list[str]:
    """Return the targets a run missed, each with its figure (empty: every one met)."""
    missed = []
    if figures['tip_motion'] > targets.tip_motion:
        missed.append(f'tip moved {figures["tip_motion"] * 1e3:.1f} mm > '
                      f'{targets.tip_motion * 1e3:g} mm')
    if figures['peak_force'] > targets.force:
        missed.append(f'|F| {figures["peak_force"]:.1f} N > {targets.force:g} N')
    if figures['speed_ratio'] > 1.0:
        missed.append(f'joint {figures["fastest_joint"] + 1} at '
                      f'{figures["speed_ratio"]:.2f} x its velocity limit')
    if figures['limit_excursion'] > 0.0:
        missed.append(f'a joint {figures["limit_excursion"]:.3g} rad past its limit')
    if math.isinf(figures['rest']):
        missed.append('not at rest by the end of the window')
    elif figures['rest'] > targets.rest_within:
        missed.append(f'at rest after {figures["rest"]:.2f} s > {targets.rest_within:g} s')
    if not alive:
        missed.append('the controller died without saying why')
    return missed


def desired_force(t, offset: float = -30.0, amplitude: float = 10.0,
                  frequency: float = 0.5) -> np.ndarray:
    """Return a1's desired normal force f_nd(t) = offset + amplitude cos(2 pi f t) [N]."""
    return offset + amplitude * np.cos(2.0 * math.pi * frequency * np.asarray(t, dtype=float))


def tilt(quat, reference) -> np.ndarray:
    """Return the angle [rad] between each orientation (w, x, y, z) and ``reference``."""
    quat = np.asarray(quat, dtype=float)
    dot = np.abs(quat @ np.asarray(reference, dtype=float))
    return 2.0 * np.arccos(np.clip(dot, -1.0, 1.0))


def circle(t, radius: float = 0.05, speed: float = 0.05) -> np.ndarray:
    """
    Return a1's desired tip on the plane (n, 2), along (t1, t2) from the start point.

    The law's circle through its start (core/law/urdf_setup.py, desired_path): r sin(w t) along
    t1 and r (1 - cos(w t)) along t2, w = speed / radius.
    """
    w = speed / radius
    t = np.asarray(t, dtype=float)
    return np.column_stack([radius * np.sin(w * t), radius * (1.0 - np.cos(w * t))])


def control_scores(truth, start: float, end: float, normal, tangent, radius: float = 0.05,
                   speed: float = 0.05) -> dict:
    """
    Return how a run kept a1's task over [start, end] (the law's own time).

    The normal force's RMS error against a1's f_nd (the contact force along the table's
    outer normal, negative pressing), its largest value (contact kept: below 0), the tool's
    largest tilt from its orientation at time 0, and the tip's largest distance on the
    plane from a1's circle (:func:`circle`, from where the tip was at time 0).
    """
    t = truth['t']
    mask = (t >= start) & (t <= end)
    normal, t1 = np.asarray(normal, dtype=float), np.asarray(tangent, dtype=float)
    t2 = np.cross(normal, t1)
    f_n = np.asarray(truth['contact'], dtype=float)[mask] @ normal
    error = f_n - desired_force(t[mask])
    first = int(np.argmin(np.abs(t)))
    tip = np.asarray(truth['tip'], dtype=float)
    moved = tip[mask] - tip[first]
    on_plane = np.column_stack([moved @ t1, moved @ t2])
    off = np.linalg.norm(on_plane - circle(t[mask], radius, speed), axis=1)
    return {'force_rms': float(np.sqrt(np.mean(error ** 2))),
            'f_n_max': float(np.max(f_n)),
            'tilt': float(np.max(tilt(truth['tip_quat'][mask], truth['tip_quat'][first]))),
            'path_error': float(np.max(off))}

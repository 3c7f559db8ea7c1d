"""
References from outside on an arm: a new desired normal force, or a path on the surface.

A new target is checked first; a refused one raises :class:`ReferenceRefused` with the reason
and leaves the reference the law follows in place.

* **Force**: f_nd < 0 (pushing) and |f_nd| below ``reference_force_share`` of the safety
  layer's force ceiling. Accepted, it becomes the SCARA's rate-limited
  :class:`~arc_force_control.core.law.trajectories.SetpointMove` from the current desired value.
* **Path**: points (x, y, z) [m] in the surface frame (x = t1, y = t2, z = the outer normal,
  origin at the plane's point; :meth:`~.task_coordinates.Plane.point_at`). Refused when a
  point is non-finite, more than ``reference_path_plane_tolerance`` off the plane, or the
  smoothed path (:class:`~arc_force_control.core.models.surface_path.SurfacePath` at
  ``reference_path_speed``, blended for ``reference_path_acceleration``) passes a point the
  arm cannot reach with the tool's orientation held at R_0: every ``reference_path_check_step``
  along it, inverse kinematics from the current joints (damped least squares, each point
  seeded from the one before) must converge within 0.1 mm and 1 mrad, inside the URDF's
  position limits less ``reference_joint_margin``, and at a 1-norm condition number of J_r
  at most half the law's ``max_condition``.

Both are handed to the law through
:meth:`~arc_force_control.core.law.vector_law.VectorLaw.retarget`: the filtered trajectories keep
x_r and its rate, and the replaced desired trajectory's rate and acceleration fade out over 5 /
filter_omega, so neither the torque nor x_r jumps.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np
import pinocchio as pin

from .trajectories import SetpointMove
from ..config.params import _p, _positive, _Section
from ..models.surface_path import blend_time, PathRow, SurfacePath

__all__ = ['ArmTaskConfig', 'ReferenceRefused', 'check_force_target', 'plan_path',
           'surface_ik', 'force_move', 'path_rows', 'fade_of', 'ArmReferences', 'PathCheck']


class ReferenceRefused(ValueError):
    """A reference that would leave contact, the surface or the workspace; the text says why."""


@dataclass(frozen=True)
class ArmTaskConfig(_Section):
    """Live references on an arm: how a new force or a path on the surface is taken."""

    SECTION = 'arm_task'
    reference_force_step: float = _p(0.5, 'a new f_nd this close to the current one is a step',
                                     'N', lo=0.0, hi=100.0)
    reference_force_rate: float = _positive(20.0, 'peak rate of a move to a new f_nd', 'N/s')
    reference_force_share: float = _p(0.8, 'a new |f_nd| must stay below this share of the '
                                      "safety layer's force ceiling", lo=0.01, hi=1.0)
    reference_path_speed: float = _p(0.05, 'speed along a path on the surface', 'm/s',
                                     lo=1e-4, hi=1.0)
    reference_path_acceleration: float = _p(0.5, 'peak acceleration starting and stopping a '
                                            'path (a corner: up to twice it)', 'm/s^2',
                                            lo=1e-3, hi=100.0)
    reference_path_plane_tolerance: float = _p(0.001, 'a path point farther than this from the '
                                               'plane (z in the surface frame) is refused',
                                               'm', lo=0.0, hi=0.1)
    reference_path_check_step: float = _p(0.005, 'the workspace check solves the inverse '
                                          'kinematics every this many metres of the path', 'm',
                                          lo=1e-4, hi=0.1)
    reference_path_max_points: int = _p(5000, 'a path with more points is refused', lo=1,
                                        hi=1000000)
    reference_path_max_length: float = _p(2.0, 'a longer path is refused (its check solves the '
                                          'inverse kinematics every check step)', 'm',
                                          lo=1e-3, hi=100.0)
    reference_path_check_points: int = _p(2, "a node checks this many of a path's points "
                                          'after each sample (the loop never waits for a '
                                          'long path)', lo=1, hi=1000)
    reference_joint_margin: float = _p(0.05, 'the path must keep every joint this far inside '
                                       'its URDF limits', 'rad', lo=0.0, hi=1.0)


def check_force_target(f_nd: float, ceiling: float, config: ArmTaskConfig) -> None:
    """Check that a desired normal force pushes and stays below the share of the ceiling."""
    if not math.isfinite(f_nd):
        raise ReferenceRefused(f'f_nd = {f_nd!r} is not finite')
    if not f_nd < 0.0:
        raise ReferenceRefused(f'f_nd = {f_nd:g} N would leave contact: a desired normal '
                               'force must be negative (pushing)')
    limit = config.reference_force_share * ceiling
    if -f_nd > limit:
        raise ReferenceRefused(f'|f_nd| = {-f_nd:g} N is above {limit:.4g} N, '
                               f'{config.reference_force_share:g} of the force ceiling '
                               f'{ceiling:.4g} N (max_contact_force)')


def fade_of(current: tuple[float, float, float], t: float, filter_omega: float):
    """Return the fade carrying the replaced trajectory's rate and acceleration out, or None."""
    _, rate, accel = current
    if rate == 0.0 and accel == 0.0:
        return None
    return SetpointMove(0.0, 0.0, t, 0.0, rate, accel, 5.0 / filter_omega)


def force_move(current: tuple[float, float, float], target: float, t: float,
               config: ArmTaskConfig, filter_omega: float) -> SetpointMove:
    """Return the move of f_nd from ``current`` (x_d, x_d', x_d'' at t) to ``target``."""
    return SetpointMove.rate_limited(current, target, t, config.reference_force_step,
                                     config.reference_force_rate, 5.0 / filter_omega)


def path_rows(path: SurfacePath, currents: Sequence[tuple], t: float,
              filter_omega: float) -> tuple[PathRow, PathRow]:
    """Return the desired trajectories of the rows t1, t2 following ``path`` from t."""
    return tuple(PathRow(path, axis, fade_of(current, t, filter_omega))
                 for axis, current in enumerate(currents))


def surface_ik(setup, uv: Sequence[float], q_seed: np.ndarray, iterations: int = 50,
               tolerance: float = 1e-4) -> tuple[np.ndarray, float]:
    """
    Return joints putting the tool at plane point ``uv`` with orientation R_0, and the error.

    Damped least squares on [position; log3(R R_0^T)] from ``q_seed``, on a redundant arm
    with a null-space pull towards ``home`` (the law's posture loop holds it there); the
    error is the larger of the position error [m] and a tenth of the orientation error [rad]
    at the end.
    """
    model, plane, r0 = setup.model, setup.plane, setup.task.R0
    target = plane.point_at(uv)
    q = np.array(q_seed, dtype=float)
    err = math.inf
    damping = 1e-4
    for _ in range(iterations):
        p, rot = model.forward(q)
        e = np.concatenate((target - p, pin.log3(r0 @ rot.T)))
        err = max(float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:])) * 0.1)
        if err < tolerance:
            break
        jac = model.jacobian(q)
        step = jac.T @ np.linalg.solve(jac @ jac.T + damping * np.eye(6), e)
        if len(q) > 6:   # redundant: pull towards home in the null space, as the law does
            pinv = jac.T @ np.linalg.inv(jac @ jac.T)
            step = step + 0.5 * (np.eye(len(q)) - pinv @ jac) @ (setup.home - q)
        q = q + step
    return q, err


class PathCheck:
    """
    The check of a path (module docstring), a few inverse-kinematics points at a time.

    Built from the path's points: what needs no kinematics (the array's shape, its size and
    length, finite values, the plane) is checked at once and refused with ReferenceRefused.
    :meth:`advance` then solves the next ``count`` points; a node calls it after each sample's
    command, so the loop never waits for a long path. :attr:`refusal` is the first point that
    fails; :attr:`done` says the check is over.
    """

    def __init__(self, setup, points, t: float, start: Sequence[float], q_now: np.ndarray,
                 position_limits: tuple, config: ArmTaskConfig, max_condition: float) -> None:
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) == 0:
            raise ReferenceRefused(f'a path needs one or more (x, y, z) points, not an array '
                                   f'of shape {pts.shape}')
        if len(pts) > config.reference_path_max_points:
            raise ReferenceRefused(f'the path has {len(pts)} points, more than '
                                   'reference_path_max_points = '
                                   f'{config.reference_path_max_points}')
        if not np.all(np.isfinite(pts)):
            k = int(np.flatnonzero(~np.all(np.isfinite(pts), axis=1))[0])
            raise ReferenceRefused(f'path point {k} is not finite: {pts[k].tolist()}')
        off = np.abs(pts[:, 2])
        k = int(np.argmax(off))
        if off[k] > config.reference_path_plane_tolerance:
            raise ReferenceRefused(f'path point {k} is {pts[k, 2]:+.4g} m off the surface (z '
                                   "in the frame 'surface'), more than "
                                   'reference_path_plane_tolerance = '
                                   f'{config.reference_path_plane_tolerance:g} m')
        speed = config.reference_path_speed
        self.path = SurfacePath(start, pts[:, :2], t, speed,
                                blend_time(speed, config.reference_path_acceleration))
        if self.path.length > config.reference_path_max_length:
            raise ReferenceRefused(f'the path is {self.path.length:.4g} m long, more than '
                                   'reference_path_max_length = '
                                   f'{config.reference_path_max_length:g} m')
        self.points = pts
        self.setup, self.config, self.limits = setup, config, position_limits
        self._lower = np.asarray(position_limits[0], dtype=float) + config.reference_joint_margin
        self._upper = np.asarray(position_limits[1], dtype=float) - config.reference_joint_margin
        self._q = np.asarray(q_now, dtype=float)
        self._cond_max = 0.5 * max_condition
        self._todo = list(self.path.samples(config.reference_path_check_step))
        self.checked = 0
        self.refusal: ReferenceRefused | None = None

    @property
    def done(self) -> bool:
        """Whether every point is checked, or one was refused."""
        return self.refusal is not None or not self._todo

    def advance(self, count: int) -> bool:
        """Check up to ``count`` more points; return :attr:`done`."""
        while count > 0 and not self.done:
            count -= 1
            uv = self._todo.pop(0)
            why = self._point(uv)
            self.checked += 1
            if why:
                self.refusal = ReferenceRefused(
                    f'the path at ({uv[0]:.4g}, {uv[1]:.4g}) m on the surface {why}')
        return self.done

    def _point(self, uv) -> str:
        s, c = self.setup, self.config
        q, err = surface_ik(s, uv, self._q)
        if not err < 1e-4:
            return (f'is out of reach with the tool orientation held (inverse kinematics off '
                    f'by {err:.3g})')
        self._q = q
        bad = np.flatnonzero((q < self._lower) | (q > self._upper))
        if len(bad):
            j = int(bad[0])
            return (f'needs joint {s.model.joint_names[j]} at {q[j]:.4g} rad, within '
                    f'{c.reference_joint_margin:g} rad of its URDF limits '
                    f'[{self.limits[0][j]:.4g}, {self.limits[1][j]:.4g}]')
        cond = float(np.linalg.cond(s.task.evaluate(0.0, q, np.zeros(len(q))).J, 1))
        if not cond <= self._cond_max:
            return (f'is too near a singularity: cond_1(J_r) = {cond:.4g} above half the '
                    f"law's max_condition ({self._cond_max:g})")
        return ''


def plan_path(setup, points, t: float, start: Sequence[float], q_now: np.ndarray,
              position_limits: tuple, config: ArmTaskConfig, max_condition: float
              ) -> SurfacePath:
    """
    Return the checked :class:`SurfacePath` of ``points`` (m, 3) in the surface frame.

    ``start``: the desired (t1, t2) point the path leaves at t; ``q_now``: the current joints
    (the inverse kinematics' first seed); ``position_limits``: (lower, upper) per joint.
    ReferenceRefused names the first point that fails (module docstring). The whole check
    at once: :class:`PathCheck`.
    """
    check = PathCheck(setup, points, t, start, q_now, position_limits, config, max_condition)
    while not check.advance(64):
        pass
    if check.refusal is not None:
        raise check.refusal
    return check.path


class ArmReferences:
    """
    Takes checked references into a running :class:`~arc_force_control.core.safety.guard.ArmGuard`.

    :meth:`take` checks and follows at once. A node whose loop must not wait for the path's
    inverse kinematics begins the check with :meth:`begin_path_check`, advances it a few
    points after each sample (:meth:`PathCheck.advance`) and follows it with
    :meth:`follow_path` once it is done. Only an accepted reference changes the guard's law
    state; its desired trajectories survive a restart by (57).
    """

    def __init__(self, guard, config: ArmTaskConfig) -> None:
        self.guard = guard
        self.config = config
        self.path: SurfacePath | None = None   # the last path followed

    def _running_state(self):
        g = self.guard
        if g.state is None:
            raise ReferenceRefused('the law has not run yet: a reference is taken from its '
                                   'first sample on')
        if g.stop.active:
            raise ReferenceRefused(f'the arm is stopped ({g.stop.reason})')
        return g.state

    def _motion_now(self, t: float) -> list:
        """Return (x_d, x_d', x_d'') of the rows t1, t2 the law follows, at t."""
        return [m.desired.evaluate(t) for m in self._running_state().motion_filters[:2]]

    def take(self, kind: str, value, t: float, q_now: np.ndarray) -> str:
        """
        Follow a new force ('force': f_nd [N]) or path ('path': (m, 3) points) from t.

        Returns what was done; ReferenceRefused says why not (nothing changed).
        """
        if kind == 'force':
            return self.follow_force(float(value), t)
        if kind == 'path':
            return self.follow_path(self.check_path(value, t, q_now), t)
        raise ValueError(f'unknown reference kind {kind!r} (force, path)')

    def follow_force(self, target: float, t: float) -> str:
        """Move f_nd to ``target`` [N] from t (checked here: no kinematics needed)."""
        g = self.guard
        state = self._running_state()
        check_force_target(target, g.ceiling, self.config)
        law = g.setup.law
        current = state.force_filter.desired.evaluate(t)
        move = force_move(current, target, t, self.config, law.gains.filter_omega)
        g.state = law.retarget(state, t, force=move)
        how = 'a step' if move.duration == 0.0 else f'over {move.duration:.3g} s'
        return f'force reference taken: f_nd -> {target:g} N ({how})'

    def begin_path_check(self, points, t: float, q_now: np.ndarray) -> PathCheck:
        """Begin checking a path from the desired point at t (ReferenceRefused: at once)."""
        g = self.guard
        current = self._motion_now(t)
        return PathCheck(g.setup, points, t, (current[0][0], current[1][0]), q_now,
                         (g.limits.joint_position_min, g.limits.joint_position_max),
                         self.config, g.setup.law.gains.max_condition)

    def check_path(self, points, t: float, q_now: np.ndarray) -> np.ndarray:
        """Check a path from the desired point at t at once; return its points (m, 3)."""
        check = self.begin_path_check(points, t, q_now)
        while not check.advance(64):
            pass
        if check.refusal is not None:
            raise check.refusal
        return check.points

    def follow_path(self, points: np.ndarray, t: float) -> str:
        """
        Follow checked ``points`` from the desired point at t.

        The check ran from the desired point of its own time; when that point has moved
        since (a path checked in another thread while the law follows a moving reference),
        the first segment starts from where it is now, unchecked for that distance.
        """
        g = self.guard
        state = self._running_state()
        currents = self._motion_now(t)
        speed = self.config.reference_path_speed
        path = SurfacePath((currents[0][0], currents[1][0]), np.asarray(points)[:, :2], t,
                           speed, blend_time(speed, self.config.reference_path_acceleration))
        law = g.setup.law
        t1, t2 = path_rows(path, currents, t, law.gains.filter_omega)
        g.state = law.retarget(state, t, motion={0: t1, 1: t2})
        self.path = path
        return (f'path taken: {len(path.waypoints) - 1} segments, {path.length:.4g} m at '
                f'{path.speed:g} m/s, done at t = {path.end_time:.4g} s')

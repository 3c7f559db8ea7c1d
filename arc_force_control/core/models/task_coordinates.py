"""
Task coordinates r of Eq. (2) in vector form, for any arm: what the general law consumes.

Eq. (2) splits r into r_f (m = 1 coordinate along the surface's normal) and r_p (the motion
coordinates along the surface). The law needs, at (t, q, qd)::

    rdot = J_r qd + h_t      J_r = dr/dq (n x n, invertible), h_t = dr/dt at fixed q
    dJ_r/dt (along the motion) and dh_t/dt

(:class:`TaskKinematics`). Two implementations:

* :class:`ScaraTask`: Section IV's rotating line, Eqs. (68)-(69), through
  :func:`~arc_force_control.core.models.surface.task_map` (n = 2, h_t from phi(t)).
* :class:`PlaneTask`: a fixed plane for a 6- or 7-joint arm at its tool point p (n the outer
  unit normal, p0 a point of the plane, t1 and t2 = n x t1 its tangents)::

      r_f = n . (p - p0),   r_p = (t1 . (p - p0), t2 . (p - p0), phi [, nu])
      phi = log3(R_0^T R)                      the tool's orientation error, a rotation vector
      phi' = Jlog3(phi) R^T omega              (omega in base axes; Jlog3 the log map's
                                                derivative, pinocchio's convention)

  and, for 7 joints, the null-space velocity coordinate nu' = z^T qd with z the unit kinematic
  null vector of the 6 x 7 rows above (J z = 0). Its sign is kept continuous by taking z as the
  normalized generalized cross product of those rows (z_i = (-1)^i det of the rows without
  column i), a smooth function of q; then dz/dt = -J^+ (dJ/dt) z. nu has no position: the law
  treats that row as a velocity (a quasi-velocity: J_r stays invertible and M_r, C_r keep
  Property 2, but there is no r to integrate).

The plane does not move (h_t = 0); its rest position Phi_e(t) moves along n, which is the
surface's unknown (Eq. (3)), not the frame's.
"""

from __future__ import annotations

from math import atan2, cos, sin, sqrt, tan
from typing import NamedTuple, Sequence

import numpy as np

from .surface import normal_force, SurfaceAngle, task_map
from ..config.params import GeometryConfig
from ..law import small_linalg

__all__ = ['TaskKinematics', 'ScaraTask', 'Plane', 'PlaneTask', 'jlog3', 'jlog3_dot',
           'jlog3_and_rate', 'jlog3_rate', 'rotation_log', 'null_vector']


class TaskKinematics(NamedTuple):
    """
    The task coordinates at one instant and every derivative the law needs.

    Attributes
    ----------
    r, rdot : (n,) [m or rad, m/s or rad/s]
        r[0] = r_f; the velocity-only rows of r (see ``velocity_rows``) hold 0.
    J : (n, n)
        J_r = dr/dq at fixed t.
    Jdot : (n, n)
        dJ_r/dt along the motion.
    h_t, hdot_t : (n,) or None
        dr/dt at fixed q and its time derivative along the motion; None for a surface that
        does not move (both 0).

    """

    r: np.ndarray
    rdot: np.ndarray
    J: np.ndarray
    Jdot: np.ndarray
    h_t: np.ndarray
    hdot_t: np.ndarray


class ScaraTask:
    """Section IV's rotating line, Eq. (69): r = [r_f, r_p], n = 2."""

    n = 2
    #: Rows of r that are velocities only (none here).
    velocity_rows: tuple = ()
    #: Rows of r_p that are tangential positions on the surface (friction acts along them).
    tangential_rows: tuple = (1,)

    def __init__(self, geometry: GeometryConfig) -> None:
        self.geometry = geometry
        self._plane = None   # (t, the plane at t): plane_at's last answer

    def evaluate(self, t: float, q: Sequence[float], qd: Sequence[float]) -> TaskKinematics:
        """Return the kinematics of Eq. (69) at (t, q, qd)."""
        q0, q1 = q.tolist() if isinstance(q, np.ndarray) else (float(q[0]), float(q[1]))
        v0, v1 = qd.tolist() if isinstance(qd, np.ndarray) else (float(qd[0]), float(qd[1]))
        s = task_map(t, (q0, q1), (v0, v1), self.geometry)
        # one array, six views: one allocation instead of six
        a = np.array((*s.r, *s.rdot, *s.h_t, *s.hdot_t, *s.J[0], *s.J[1], *s.Jdot[0],
                      *s.Jdot[1]))
        a.setflags(write=False)   # the views go into the law's internals: read-only
        m = a[8:].reshape(2, 2, 2)
        return TaskKinematics(a[0:2], a[2:4], m[0], m[1], a[4:6], a[6:8])

    def normal_force(self, t: float, force: Sequence[float]) -> float:
        """f_n: the base-frame force's component on the outer normal n(phi(t)) [N]."""
        return normal_force(force, SurfaceAngle.at(t, self.geometry).phi)

    def plane_at(self, t: float) -> 'Plane':
        """
        Return the surface at time t as a plane of the base frame (the line, extruded in z).

        Outer normal n(phi) = (-sin phi, cos phi, 0), through the rotation axis (d, 0, 0),
        t1 = (cos phi, sin phi, 0): its distance and first tangential coordinate of the tool
        point are r_f and r_p of Eq. (69).
        """
        cached = self._plane
        if cached is not None and cached[0] == t:   # the safety layer asks twice a sample
            return cached[1]
        phi = SurfaceAngle.at(t, self.geometry).phi
        c, s = cos(phi), sin(phi)
        # unit already: t2 = n x t1 = (0, 0, -1) for every phi
        plane = Plane(np.array([-s, c, 0.0]), np.array([self.geometry.d, 0.0, 0.0]),
                      np.array([c, s, 0.0]), np.array([0.0, 0.0, -1.0]))
        for v in plane:
            v.setflags(write=False)   # shared by the callers of this sample
        self._plane = (t, plane)
        return plane


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotation_log(rot: np.ndarray) -> np.ndarray:
    """Return phi = log3(R) (3,) [rad], the rotation vector of R (|phi| < pi)."""
    r = rot.tolist()
    c = 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0)
    c = min(1.0, max(-1.0, c))
    wx, wy, wz = r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]
    s = 0.5 * sqrt(wx * wx + wy * wy + wz * wz)
    theta = atan2(s, c)
    f = 0.5 * (1.0 + theta * theta / 6.0) if theta < 1e-6 else theta / (2.0 * s)
    return np.array([f * wx, f * wy, f * wz])


def _coefficients(theta: float) -> tuple[float, float]:
    """
    Return c(theta) of Jlog3 and c'(theta) / theta (no cancellation: series below 0.01 rad).

    c = 1/theta^2 - cot(theta/2) / (2 theta), c' = -2/theta^3 + csc^2(theta/2) / (4 theta)
    + cot(theta/2) / (2 theta^2); c = 1/12 + theta^2/720 + theta^4/30240 + ... near 0.
    """
    if theta < 1e-2:
        t2 = theta * theta
        return (1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0,
                1.0 / 360.0 + t2 / 7560.0 + t2 * t2 / 201600.0)
    half = 0.5 * theta
    cot = 1.0 / tan(half)
    csc2 = 1.0 / sin(half) ** 2
    c = 1.0 / theta ** 2 - cot / (2.0 * theta)
    dc = -2.0 / theta ** 3 + csc2 / (4.0 * theta) + cot / (2.0 * theta ** 2)
    return c, dc / theta


def jlog3(phi: np.ndarray) -> np.ndarray:
    """
    Return Jlog3(phi) (3, 3): d log3(R exp(delta)) / d delta at delta = 0.

    Jlog3 = I + [phi]/2 + c(theta) [phi]^2, theta = |phi|, [phi]^2 = phi phi^T - theta^2 I,
    c = 1/theta^2 - (1 + cos theta) / (2 theta sin theta) = 1/theta^2 - cot(theta/2) / (2 theta).
    """
    return jlog3_and_rate(phi)[0]


def jlog3_dot(phi: np.ndarray, phi_dot: np.ndarray) -> np.ndarray:
    """
    Return d Jlog3(phi(t)) / dt (3, 3) along phi_dot.

    = [phi']/2 + (dc/dt) [phi]^2 + c (phi' phi^T + phi phi'^T - 2 (phi . phi') I),
    dc/dt = (c'(theta) / theta) (phi . phi').
    """
    x, y, z = phi.tolist()
    t2 = x * x + y * y + z * z
    c, dc = _coefficients(sqrt(t2))
    return _jlog3_rate(x, y, z, t2, c, dc, phi_dot)


def _jlog3_rate(x: float, y: float, z: float, t2: float, c: float, dc: float,
                phi_dot: np.ndarray) -> np.ndarray:
    """Return :func:`jlog3_dot` at phi = (x, y, z), |phi|^2 = t2, its c and c'/theta."""
    a, b, e = phi_dot.tolist()
    pd = x * a + y * b + z * e
    g = dc * pd                       # dc/dt
    dd = -g * t2 - 2.0 * c * pd       # d/dt of the diagonal's common term -c theta^2
    return np.array([
        [dd + g * x * x + 2.0 * c * x * a, g * x * y + c * (a * y + x * b) - 0.5 * e,
         g * x * z + c * (a * z + x * e) + 0.5 * b],
        [g * x * y + c * (a * y + x * b) + 0.5 * e, dd + g * y * y + 2.0 * c * y * b,
         g * y * z + c * (b * z + y * e) - 0.5 * a],
        [g * x * z + c * (a * z + x * e) - 0.5 * b, g * y * z + c * (b * z + y * e) + 0.5 * a,
         dd + g * z * z + 2.0 * c * z * e]])


def jlog3_rate(phi: np.ndarray):
    """Return the function phi_dot -> d Jlog3 / dt at phi (:func:`jlog3_and_rate`'s second)."""
    return jlog3_and_rate(phi, matrix=False)[1]


def jlog3_and_rate(phi: np.ndarray, matrix: bool = True):
    """
    Return Jlog3(phi) (3, 3) and a function of phi_dot giving d Jlog3 / dt (see both above).

    The coefficients c and c'/theta are computed once for both; ``matrix=False`` skips
    Jlog3 itself (None in its place).
    """
    x, y, z = phi.tolist()
    t2 = x * x + y * y + z * z
    c, dc = _coefficients(sqrt(t2))
    d = 1.0 - c * t2
    jl = np.array([[d + c * x * x, c * x * y - 0.5 * z, c * x * z + 0.5 * y],
                   [c * x * y + 0.5 * z, d + c * y * y, c * y * z - 0.5 * x],
                   [c * x * z - 0.5 * y, c * y * z + 0.5 * x, d + c * z * z]]) if matrix else None

    def rate(phi_dot: np.ndarray) -> np.ndarray:
        return _jlog3_rate(x, y, z, t2, c, dc, phi_dot)
    return jl, rate


def null_vector(jac: np.ndarray) -> np.ndarray:
    """
    Return the unit null vector z (n,) of a full-rank (n - 1) x n matrix, sign continuous.

    z_i = (-1)^i det(jac without column i), normalized: the generalized cross product of the
    rows, a polynomial in the entries, so its sign never flips along a path of full rank.
    """
    n = jac.shape[1]
    # Cramer: with A the first n - 1 columns and b the last, z = det(A) [-A^-1 b; 1] is the
    # same vector; two factorizations instead of n determinants when A is well conditioned
    a, b = jac[:, :-1], jac[:, -1]
    det_a = small_linalg.det(a)
    if abs(det_a) > 1e-6 * np.abs(a).max() ** (n - 1):
        z = np.empty(n)
        z[:-1] = -small_linalg.solve(a, b)
        z[-1] = 1.0
        z *= (-1.0) ** (n - 1) * det_a
    else:
        minors = np.stack([np.delete(jac, i, axis=1) for i in range(n)])
        z = np.linalg.det(minors) * np.array([(-1.0) ** i for i in range(n)])
    norm = sqrt(z @ z)
    if not norm > 0.0:
        raise ZeroDivisionError('the task rows are rank deficient: no unique null vector')
    return z / norm


class Plane(NamedTuple):
    """
    A plane of the base frame: outer unit normal n, a point p0 and tangents t1, t2 = n x t1.

    ``Plane.make(normal, point, tangent)`` normalizes n and takes t1 as ``tangent`` made
    orthogonal to n (default: the base x axis, or y if x is along n).
    """

    normal: np.ndarray
    point: np.ndarray
    t1: np.ndarray
    t2: np.ndarray

    @classmethod
    def make(cls, normal: Sequence[float], point: Sequence[float],
             tangent: Sequence[float] | None = None) -> 'Plane':
        """Build the plane; ValueError for a zero normal or a tangent along it."""
        n = np.asarray(normal, dtype=float)
        norm = sqrt(n @ n)
        if not norm > 0.0:
            raise ValueError(f'the plane normal {list(normal)} is zero')
        n = n / norm
        if tangent is None:
            tangent = (1.0, 0.0, 0.0) if abs(n[0]) < 0.9 else (0.0, 1.0, 0.0)
        t = np.asarray(tangent, dtype=float)
        t = t - (t @ n) * n
        tn = sqrt(t @ t)
        if not tn > 1e-9:
            raise ValueError(f'the tangent {list(tangent)} is along the normal {list(normal)}')
        t1 = t / tn
        return cls(n, np.asarray(point, dtype=float), t1, np.cross(n, t1))

    def distance(self, p: Sequence[float]) -> float:
        """r_f = n . (p - p0) [m]: positive off the surface."""
        return float(self.normal @ (np.asarray(p) - self.point))

    def tangential(self, p: Sequence[float]) -> np.ndarray:
        """(t1 . (p - p0), t2 . (p - p0)) [m]: the position in the plane."""
        d = np.asarray(p) - self.point
        return np.array([self.t1 @ d, self.t2 @ d])

    def point_at(self, tangential: Sequence[float], distance: float = 0.0) -> np.ndarray:
        """Return the base-frame point at plane coordinates (u, v) and normal distance [m]."""
        return (self.point + tangential[0] * self.t1 + tangential[1] * self.t2
                + distance * self.normal)

    def frame(self) -> np.ndarray:
        """Return E = [n; t1; t2] (3, 3): base-frame vectors to (normal, tangential) ones."""
        return np.stack([self.normal, self.t1, self.t2])


class PlaneTask:
    """
    Task coordinates of a 6- or 7-joint arm's tool point on a fixed :class:`Plane`.

    Parameters
    ----------
    model : ArmModel
        The arm at its tool frame (the contact point is the tool frame's origin).
    plane : Plane
    orientation : (3, 3), optional
        R_0, the tool orientation the orientation coordinates are measured from (default:
        the tool's orientation at the first configuration passed to :meth:`set_reference`).

    """

    def __init__(self, model, plane: Plane, orientation: np.ndarray | None = None) -> None:
        if model.n not in (6, 7):
            raise ValueError(f'the plane task needs a 6- or 7-joint arm, not {model.n} joints')
        self.model = model
        self.plane = plane
        self.n = model.n
        self.R0 = None if orientation is None else np.asarray(orientation, dtype=float)
        self.velocity_rows = (6,) if self.n == 7 else ()
        self.tangential_rows = (1, 2)
        self._E = plane.frame()
        self._T = np.zeros((6, 6))          # blockdiag(E, Jlog3 R^T) of evaluate
        self._T[:3, :3] = self._E
        import pinocchio   # the model is pinocchio's: its log3 is exact and 20 times faster
        self._log3, self._jlog3 = pinocchio.log3, pinocchio.Jlog3

    def plane_at(self, t: float) -> Plane:
        """Return the surface at time t: this task's plane, which does not move."""
        return self.plane

    def set_reference(self, q: Sequence[float]) -> None:
        """Take R_0 as the tool's orientation at q."""
        self.R0 = self.model.forward(q)[1]

    def evaluate(self, t: float, q: Sequence[float], qd: Sequence[float]) -> TaskKinematics:
        """Return r, rdot, J_r, dJ_r/dt (h_t, dh_t/dt None: the plane does not move)."""
        if self.R0 is None:
            raise ValueError('the orientation reference R_0 is not set (set_reference)')
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        p, rot, jac, jdot = self.model.kinematics(q, qd)
        jw = jac[3:]
        rt = rot.T
        err = self.R0.T @ rot
        phi = self._log3(err)
        # Jlog3 from pinocchio (4 us less than ours; it equals jlog3 within 3e-9, the most
        # near 2e-4 rad where its series drops a term), its rate from ours
        jl = self._jlog3(err)
        # rows [E J_v; Jlog3 R^T J_w] at once: blockdiag(E, Jlog3 R^T) J (E set once)
        T = self._T
        T[3:, 3:] = jl @ rt
        omega_b = rt @ (jw @ qd)            # the body-frame angular velocity
        phi_dot = jl @ omega_b
        jl_dot = jlog3_dot(phi, phi_dot)
        # d/dt (Jlog3 R^T J_w) = (Jlog3' - Jlog3 [omega_b]) R^T J_w + Jlog3 R^T J_w'
        j6, j6_dot = T @ jac, T @ jdot
        j6_dot[3:] += ((jl_dot - jl @ _skew(omega_b)) @ rt) @ jw
        n = self.n
        r = np.zeros(n)
        r[:3], r[3:6] = self._E @ (p - self.plane.point), phi
        if n == 6:
            J, Jdot = j6, j6_dot
        else:
            J, Jdot = np.empty((n, n)), np.empty((n, n))
            J[:6], Jdot[:6] = j6, j6_dot
            z = null_vector(j6)
            # dz/dt = -J^+ (dJ/dt) z, J^+ = J^T (J J^T)^-1 for the full-row-rank 6 x 7 rows
            J[6] = z
            Jdot[6] = -j6.T @ small_linalg.solve(j6 @ j6.T, j6_dot @ z)
        return TaskKinematics(r, J @ qd, J, Jdot, None, None)

    def normal_force(self, t: float, force: Sequence[float]) -> float:
        """f_n: the base-frame force the tool exerts on the surface, along the normal [N]."""
        return float(self.plane.normal @ np.asarray(force, dtype=float))

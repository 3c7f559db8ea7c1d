"""
The guarantee of Theorem 1 checked while running: the bound (63) on V, computed online.

Lemma 3 gives, along any solution while the assumptions hold (parameters in their sets,
|f~| within the assumed disturbance bound, the surface's rest position within delta_e),

    dV/dt <= -lambda V + eps                                                     (47)

with V of (38) (the dP_theta term vanishes: theta_hat' = P_theta exactly, (61)), and with
lambda(t), eps(t) evaluated at the state (docs/certificate.md derives each term):

    lambda(t) = min{ lambda_Vf, lambda_Vp, 2 / k_r(q(t)) }
    lambda_Vf = 2 D_2 / theta_max                    (sup K_f over the set Omega_theta)
    lambda_Vp = q_xi_p / lambda_max(P_xi_p)          (33), (36)
    k_r(q)   >= lambda_max(K_z^-1/2 M_r(q, beta) K_z^-1/2) for every beta in Omega_beta
    eps(t)    = w_f (h_f |xi_f| + xi_f u_fs) + (h_z ||z_2||_Lambda + z_2^T u_rs)  (22), (45)
    D(t)      = w_f D_2 xi_f^2 + q_xi_p x^T (I kron S) x / 2 + z_2^T K_z z_2     (53)

(z_2^T M_r z_2 / 2 loses z_2^T K_z z_2 >= (2 / k_r) z_2^T M_r z_2 / 2; Lambda the robust
term's metric and S the motion metric, the identity where the law has none.) This k_r [s]
is normalized by K_z; docs/certificate.md writes the SCARA's unnormalized, k_r [kg] >=
lambda_max(M_r) with the rate 2 lambda_min(K_z) / k_r, and so does :func:`a_priori_bound`.
k_r is the one part that is the robot's (its model's ``inertia_bound``): on the SCARA
:func:`~arc_force_control.core.models.scara.vertex_bound` (lambda_max(M_q) over the box's vertices
over sigma_min(J)^2, normalized by K_z); on a URDF arm the Weyl bound of
:mod:`~arc_force_control.core.law.weyl_bound`. One engine, :class:`Certificate` built by
:func:`law_certificate`, checks both.

The last line is the left side of (22-ii) and (45-ii) with the uncertainty at its bound:
it never exceeds the design constants, eps(t) <= w_f eps_f + eps_z with eps_z = phi_z (the
boundary-layer u_rs: h_z delta_b = h_z phi_z / (h_z + 1) < phi_z). The comparison lemma then
gives V(t) <= B(t), B' = -lambda(t) B + eps(t), B(t_0) = V(t_0) = 0 by (57); with the
constants this is (63).

:class:`Certificate` checks two things on every sample the law computed:

* the dissipation inequality (53), dV/dt <= eps - D, integrated over a sliding window of
  ``certificate_window`` seconds: S_W(t) = int_{t-W}^t (eps - D) ds - (V(t) - V(t-W)) >= 0,
  each sample's part taken at the larger eps and the smaller D of its two ends. It depends
  on the last W seconds only: credit that builds up while things go well cannot hide a
  later violation;
* the bound itself, V <= B, with B integrated exactly over each sample (the smaller lambda
  and the larger eps of its two ends held) from the last (57) start.

Both are judged once the window is whole, W after a start: before that, V computed from
noisy measurements jumps from its 0 at (57) by more than a few samples' eps allow. So the
check is blind for W after every start, and a contact that keeps bouncing (restarting the
law faster than W) is never judged.

A trip means an assumption of the theorem does not hold (or the law's input was not
applied). Saturated samples and samples with adaptation frozen are checked like any other:
they must not reset the check. Samples without the law (the safe command, the stop, a
refused input) leave a gap: the window spans gaps shorter than itself and starts again
after a longer one, and at every (57) start, where V is 0 again.
The check holds no guarantee for the laws
without one (ac, whose estimates leave their sets, and the baselines): there it is NaN.
"""

from __future__ import annotations

from collections import deque
from math import exp, expm1, fsum, inf, isfinite, nan, sqrt
from typing import Callable, NamedTuple, Sequence

import numpy as np

from ..config.params import ControllerConfig

__all__ = ['Certificate', 'CertificateSample', 'rates', 'a_priori_bound', 'law_certificate',
           'lambda_max_2x2']

#: The law's V below this is a (57) start (0 up to rounding): how check_log finds them.
RESTART_V = 1e-20
#: Relative and absolute slack of the check: V is sampled and B integrated per sample.
RELATIVE_SLACK = 1e-3
ABSOLUTE_SLACK = 1e-9


class CertificateSample(NamedTuple):
    """One sample of the check: the bound B(t) (63), the window's slack S_W, whether it tripped."""

    bound: float
    margin: float
    exceeded: bool


def lambda_max_2x2(a: float, b: float, d: float) -> float:
    """Largest eigenvalue of the symmetric [[a, b], [b, d]]."""
    return 0.5 * (a + d) + sqrt(0.25 * (a - d) ** 2 + b * b)


def rates(config) -> tuple[float, float]:
    """(lambda_Vf, lambda_Vp) [1/s] of Lemmas 1 and 2 for ``config`` (or the law's gains)."""
    from .force_loop import lyapunov_p
    p = lyapunov_p(config)
    lam_vf = 2.0 * config.d2 / config.theta_max
    lam_vp = config.q_xi_p / lambda_max_2x2(p[0, 0], p[0, 1], p[1, 1])
    return lam_vf, lam_vp


def a_priori_bound(config: ControllerConfig, k_r_star: float) -> tuple[float, float]:
    """
    (lambda_V, eps) of (47) as constants: (63) reads V <= eps / lambda_V (1 - e^-lambda t).

    ``k_r_star`` [kg]: the largest lambda_max(M_r) along the path (docs/certificate.md's k_r).
    """
    lam_vf, lam_vp = rates(config)
    lam = min(lam_vf, lam_vp, 2.0 * min(config.k_z) / k_r_star)
    return lam, config.w_f * config.eps_f + config.phi_z


def law_certificate(setup, window: float) -> 'Certificate':
    """
    Return the check of Theorem 1 for the law of ``setup`` (window W [s]), for any robot.

    k_r is its model's
    (:meth:`~arc_force_control.core.models.robot_model.RobotModel.inertia_bound`: the SCARA's
    vertex bound, a URDF arm's Weyl bound).
    """
    return Certificate(setup.gains, setup.model.inertia_bound(setup), window)


class Certificate:
    """
    The online bound B(t) >= V(t) for the law on any robot; see the module docstring.

    ``gains``: the law's (:class:`~arc_force_control.core.law.vector_law.VectorGains`); ``bound``:
    the robot's k_r(q); ``window``: the dissipation window W [s].
    """

    def __init__(self, gains, bound: Callable[[Sequence[float]], float],
                 window: float) -> None:
        self.configure(gains, bound, window)

    def configure(self, gains, bound: Callable[[Sequence[float]], float] | None = None,
                  window: float | None = None) -> None:
        """Use new gains (and k_r, W if given); the check starts again at the next sample."""
        self.gains = gains
        self.bound_of = bound if bound is not None else self.bound_of
        self.window = window if window is not None else self.window
        self.applies = gains.mode in ('arc', 'drc') and self.window > 0.0
        self._lam_vf, self._lam_vp = rates(gains)
        kz = np.asarray(gains.k_z, dtype=float)
        self._kz = np.diag(kz) if kz.ndim == 1 else kz
        lam, mm = gains.robust_metric, gains.motion_metric
        self._metric = None if lam is None else np.asarray(lam, dtype=float)
        self._S = None if mm is None else np.asarray(mm, dtype=float)
        self.reset()

    def reset(self) -> None:
        """Forget every sample: the next valid one starts the window and anchors B = V."""
        self.bound = nan
        self.slack = nan
        self._step = None   # (t, lambda, eps, D, V) of the last valid sample
        self._samples: deque = deque()     # (t, V) of the window's samples
        self._increments: deque = deque()  # int (eps - D) between consecutive ones

    def rate(self, q: Sequence[float]) -> float:
        """lambda(t) [1/s] at q: 0 where k_r is infinite or NaN (a singularity: no bound)."""
        k_r = self.bound_of(q)
        if not k_r < inf:   # NaN too: min() would drop it and claim the other rates
            return 0.0
        return min(self._lam_vf, self._lam_vp, 2.0 / k_r)

    def epsilon(self, d) -> float:
        """eps(t) from the law's internals ``d`` (VectorDiagnostics) at this sample."""
        eps_f = d.h_f * abs(d.xi_f) + d.xi_f * d.u_fs
        z = np.asarray(d.z2, dtype=float)
        norm = sqrt(float(z @ z)) if self._metric is None else sqrt(float(z @ self._metric @ z))
        eps_z = d.h_z * norm + float(z @ np.asarray(d.u_rs, dtype=float))
        return self.gains.w_f * max(eps_f, 0.0) + max(eps_z, 0.0)

    def dissipation(self, d) -> float:
        """D(t) of (53): see the module docstring."""
        g = self.gains
        z = np.asarray(d.z2, dtype=float)
        zp, ep = np.atleast_1d(np.asarray(d.z_p, float)), np.atleast_1d(np.asarray(d.e_p, float))
        if self._S is None:
            v_p = float(zp @ zp + ep @ ep)
        else:
            v_p = float(zp @ self._S @ zp + ep @ self._S @ ep)
        return g.w_f * g.d2 * d.xi_f * d.xi_f + 0.5 * g.q_xi_p * v_p + float(z @ self._kz @ z)

    def update(self, t: float, q: Sequence[float], d, V: float, restarted: bool,
               valid: bool) -> CertificateSample:
        """
        Advance the check to this sample at time t [s] and compare V (true or estimated).

        ``restarted``: the law started by (57) at this sample (B = V = 0 here).
        ``valid``: the law computed this sample (its V and internals are in ``d``); any
        other sample is a gap, which neither advances nor resets the check.
        """
        if not self.applies:
            return CertificateSample(nan, nan, False)
        if not valid or not isfinite(V):
            return CertificateSample(nan, nan, False)
        lam, eps, dis = self.rate(q), self.epsilon(d), self.dissipation(d)
        last = self._step
        if restarted or (last is not None and t - last[0] > self.window):
            # a (57) start (V = 0 again: the samples before it must not lend it credit), or
            # a gap longer than the window (nothing to compare across): start afresh
            self.reset()
            last = None
        if last is None:
            self.bound = V
        else:
            # over [t_k-1, t_k] the samples see only the ends: the slower rate, the larger
            # eps and the smaller D of the two (eps grows from 0 right after a (57) start)
            t0, lam0, eps0, dis0, _ = last
            dt = t - t0
            lam_k, eps_k = min(lam0, lam), max(eps0, eps)
            self.bound = (self.bound * exp(-lam_k * dt) - eps_k * expm1(-lam_k * dt) / lam_k
                          if lam_k > 0.0 else self.bound + eps_k * dt)
            self._increments.append(dt * (eps_k - min(dis0, dis)))
        self._samples.append((t, V))
        while len(self._samples) > 1 and t - self._samples[1][0] >= self.window - 1e-9:
            self._samples.popleft()    # the window still starts at or before t - W
            self._increments.popleft()
        self._step = (t, lam, eps, dis, V)
        v_start = self._samples[0][1]
        self.slack = fsum(self._increments) - (V - v_start)
        # judged over whole windows only: in the first W after a start, V computed from noisy
        # measurements jumps from its 0 at (57) by more than a few samples' eps allow
        whole = t - self._samples[0][0] >= self.window - 1e-9
        scale = max(abs(V), abs(v_start))
        exceeded = whole and (self.slack < -RELATIVE_SLACK * scale - ABSOLUTE_SLACK or (
            V > self.bound * (1.0 + RELATIVE_SLACK) + ABSOLUTE_SLACK))
        return CertificateSample(self.bound, self.slack, exceeded)


def true_lyapunov(t: float, q: Sequence[float], qd: Sequence[float], d, geometry,
                  config: ControllerConfig, theta: float, beta: Sequence[float]) -> float:
    """
    V of (38) with the true K_f = ``theta`` and ``beta`` (the law's own V uses estimates).

    ``d`` has the law's xi_f, z_p, e_p (= r_p - r_pr), z2_f, z2_p of the sample.
    """
    from .force_loop import lyapunov_p
    from ..models.surface import task_map
    from ..models.task_space import task_model
    p = lyapunov_p(config)
    v_p = 0.5 * (p[0, 0] * d.z_p ** 2 + 2.0 * p[0, 1] * d.z_p * d.e_p + p[1, 1] * d.e_p ** 2)
    m = task_model(task_map(t, q, qd, geometry), q, qd).M_r(beta)
    z = (d.z2_f, d.z2_p)
    v_z = 0.5 * (z[0] * (m[0][0] * z[0] + m[0][1] * z[1]) + z[1] * (m[1][0] * z[0]
                                                                    + m[1][1] * z[1]))
    return 0.5 * config.w_f * theta * d.xi_f ** 2 + float(v_p) + v_z


class _Row:
    """One sample of a Log's columns as the internals the certificate reads (both views)."""

    def __init__(self, log, k: int) -> None:
        for name in ('h_f', 'xi_f', 'u_fs', 'z2_f', 'z2_p', 'h_z', 'u_rs1', 'u_rs2', 'z_p'):
            setattr(self, name, float(log[name][k]))
        self.e_p = float(log['e_p_r'][k])
        self.z2 = np.array((self.z2_f, self.z2_p))
        self.u_rs = np.array((self.u_rs1, self.u_rs2))


def check_log(log, geometry, config: ControllerConfig, theta: float,
              beta: Sequence[float]) -> dict:
    """
    Run the check again over a finished run, on the TRUE V (offline, the plant is known).

    The samples and (57) anchors are the online check's (the law's V is 0 exactly at a
    (57) start). Returns arrays ``V_true``, ``bound``, ``slack``, ``exceeded``.
    """
    from .scara_setup import scara_setup
    cert = law_certificate(scara_setup(geometry, config), config.certificate_window)
    n = len(log)
    out = {k: np.full(n, np.nan) for k in ('V_true', 'bound', 'slack')}
    out['exceeded'] = np.zeros(n, dtype=bool)
    for k in range(n):
        if not isfinite(log['V_bound'][k]):
            continue
        d = _Row(log, k)
        q, qd = (log['q1'][k], log['q2'][k]), (log['qd1'][k], log['qd2'][k])
        v = true_lyapunov(log['task_time'][k], q, qd, d, geometry, config, theta, beta)
        # the law's V at a (57) start is 0 up to rounding (1e-33 and so on)
        s = cert.update(log['task_time'][k], q, d, v, abs(log['V'][k]) < RESTART_V, True)
        out['V_true'][k], out['bound'][k], out['slack'][k] = v, s.bound, s.margin
        out['exceeded'][k] = s.exceeded
    return out

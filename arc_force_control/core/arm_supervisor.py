"""
The task around the law on an arm: approach the surface, press and track, retract and hold.

The SCARA's supervisor (:mod:`~arc_force_control.core.supervisor`, the same phases
:data:`~arc_force_control.core.supervisor.PHASES`) on a 6- or 7-joint arm:

* ``approach``: the tool starts off the surface; a task-space velocity loop first holds it
  where it is for ``approach_settle`` (its integral takes up what the model lacks, an
  unknown payload's weight, before anything moves in), then moves it along the plane's outer
  normal towards the surface at a bounded speed, holding the tangential position and the
  orientation where they were (the null-space row, on 7 joints, as the law does); a held
  row far off returns at ``max_rate`` at most. First contact is f_n <=
  ``approach_contact_force`` for ``approach_debounce_samples`` samples; the law then starts
  by (57) from the measured state and the task's time (its desired trajectories) begins at
  that sample. The loop's integral torque, which the law's model (its nominal payload) does
  not have yet, is added to the law's command and fades out over ``handoff_fade`` (a
  minimum-jerk fade), so the torque does not jump at the handoff.
* ``contact`` / ``lost``: the law (the safety layer's contact monitor says which).
* ``retract`` (on request, or ``task_duration`` after first contact): out along the normal
  at ``retract_speed`` until the force is released, then on to ``retract_gap`` beyond that
  point; ``hold`` keeps the tool there.

The loop is the law's backstepping with a reference velocity u_1d instead of the law's, and
an integral of the velocity error: u_r = M_r du_1d/dt + C_r u_1d + G_r - K (z + w/4 I_z),
z = rdot - u_1d, dI_z/dt = z, tau = J_r^T u_r, with M_r, C_r, G_r from the law's regressor
at the current estimates (:func:`~arc_force_control.core.arm_law.task_regressors`) and
K = w M_r0, w = ``approach_bandwidth``, M_r0 the nominal task inertia at home (the law's
metric): the error's dynamics s^2 + w s + w^2 / 4, critically damped. The integral takes up
what the model does not know, above all an unknown payload's weight before the law has
estimated it.
u_1d: on the normal row -v while approaching, +retract_speed out, or k (r_f* - r_f) limited
to the retract speed towards the hold point; on the position rows k (r* - r); on a
null-space row the law's posture velocity. The integral starts at zero with each phase.

The approach speed is the SCARA's impact bound, v = min(approach_speed, max_impact_force /
(k_max T_d + sqrt(k_max m))), k_max = 1 / theta_min the stiffest surface the law allows,
T_d the detection delay (debounce + 1 samples, plus the sensing's lag: a force low-pass's
1 / (2 pi f_c)) and m the largest task-space inertia along the normal over the parameters'
box at the current posture.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm_law import task_regressors
from .params import _p, _positive, _Section
from .supervisor import impact_limited_speed, PHASES

__all__ = ['ArmApproachConfig', 'ArmTaskSupervisor', 'PHASES', 'PHASE_CODES']

#: The numbers the phases have on the internals (``phase``).
PHASE_CODES = {p: float(i) for i, p in enumerate(PHASES)}


@dataclass(frozen=True)
class ArmApproachConfig(_Section):
    """The phases around the law on an arm: approach, retract, hold."""

    SECTION = 'arm_approach'
    start_phase: str = _p('contact', 'contact: the tool starts pressing and the law runs from '
                          'the first sample; approach: it starts off the surface and moves in '
                          'first', choices=('contact', 'approach'))
    approach_speed: float = _positive(0.01, 'largest approach speed along the normal '
                                      '(less where max_impact_force needs it)', 'm/s')
    max_impact_force: float = _positive(10.0, 'the first-contact peak force the approach '
                                        'speed is limited for, on the stiffest surface the '
                                        'law allows (1 / theta_min)', 'N')
    approach_contact_force: float = _p(-1.0, 'first contact: f_n at or below this', 'N',
                                       lo=-100.0, hi=0.0, hi_open=True)
    approach_debounce_samples: int = _p(2, 'samples in a row that make first contact', lo=1,
                                        hi=1000)
    approach_gain: float = _positive(10.0, 'k of the loop: the position rows (and the hold) '
                                     'move back at k times their error', '1/s')
    approach_settle: float = _p(0.3, 'the approach first holds the tool where it is this '
                                'long, the integral taking up what the model lacks (an '
                                "unknown payload's weight) before it moves in", 's', lo=0.0,
                                hi=10.0)
    max_rate: float = _positive(0.05, 'largest rate the loop corrects a held row with (m/s '
                                'along the plane, rad/s turning)', 'm/s, rad/s')
    handoff_fade: float = _p(0.5, "at first contact the loop's integral torque fades out "
                             'over this long into the law (0: dropped at once)', 's', lo=0.0,
                             hi=10.0)
    approach_bandwidth: float = _positive(100.0, 'omega_a of the loop: its damping K = '
                                          '(omega_a / omega_z) K_z, its integral gain '
                                          'omega_a / 4 (critically damped)', 'rad/s')
    retract_speed: float = _positive(0.01, 'speed out along the normal', 'm/s')
    retract_gap: float = _p(0.01, 'the retract holds this far beyond where the force was '
                            'released', 'm', lo=0.0, hi=0.5)
    task_duration: float = _p(0.0, 'retract this long after first contact (0: only on '
                              '~/retract)', 's', lo=0.0)


class ArmTaskSupervisor:
    """
    The phase of the task and the commands of the phases without the law.

    Parameters
    ----------
    setup : ArmSetup
        The law and its arm (:func:`~arc_force_control.core.arm_setup.build_arm_law`).
    config : ArmApproachConfig
    theta_min : float
        The law's smallest compliance: k_max = 1 / theta_min.
    sensing_delay : float [s]
        How much later the force reaches the law than the contact happens beyond the
        samples themselves (a low-pass: 1 / (2 pi f_c)); it adds to the detection delay.

    """

    def __init__(self, setup, config: ArmApproachConfig, theta_min: float,
                 sensing_delay: float = 0.0) -> None:
        self.setup = setup
        self.config = config
        self.theta_min = theta_min
        self.sensing_delay = sensing_delay
        self.phase = 'approach' if config.start_phase == 'approach' else 'contact'
        self.contact_since: float | None = None
        self.retract_requested = False
        self._run = 0
        self._target = None   # r (n,) held during the approach and retract
        self._hold_f = None   # the hold's r_f, from where the force was released
        self._iz = np.zeros(setup.model.n)   # the integral of the velocity error
        self._next = None     # what command() proposes: committed once the torque is sent
        self._since = None    # the time this phase's loop started (the settle's clock)
        self.integral_torque = np.zeros(setup.model.n)   # -J^T K (w/4) I_z, the last sample
        n = setup.model.n
        # K = omega_a M_r0, M_r0 the nominal task inertia at home (the law's metric)
        metric = setup.gains.robust_metric
        self._m_r0 = np.eye(n) if metric is None else np.asarray(metric, dtype=float)
        self._k = config.approach_bandwidth * self._m_r0
        self._e1 = np.zeros(n)
        self._e1[0] = 1.0

    def reconfigure(self, config: ArmApproachConfig) -> None:
        """Use new settings from the next sample on; the phase is kept."""
        self.config = config
        self._k = config.approach_bandwidth * self._m_r0

    # ------------------------------------------------------------------ phase changes
    def reset_loop(self) -> None:
        """
        Forget the loop's targets and integral (a new activation, inputs back after a gap).

        The phase is kept; what is held is where the tool is at the next sample.
        """
        self._target = None
        self._iz = np.zeros(self.setup.model.n)
        self._run = 0
        self._next = None
        self._since = None
        if self.phase == 'hold':
            self._hold_f = None   # hold where it is (command() takes r_f then)
        self.integral_torque = np.zeros(self.setup.model.n)

    def start_contact(self, t: float) -> None:
        """Hand over to the law at time t (first contact, or the start in contact)."""
        self.phase = 'contact'
        self.contact_since = t
        self._run = 0

    def propose_contact(self, f_n: float) -> tuple[int, bool]:
        """Approach: the debounce count after f_n [N], and whether first contact is made."""
        run = self._run + 1 if f_n <= self.config.approach_contact_force else 0
        return run, run >= self.config.approach_debounce_samples

    def commit(self, run: int | None = None, integrate: bool = True) -> None:
        """
        Keep what the last :meth:`command` proposed (its torque was sent).

        ``integrate`` False (the torque was clipped): the integral keeps its value
        (anti-windup).
        """
        if run is not None:
            self._run = run
        if self._next is not None:
            iz, self._hold_f, self.integral_torque = self._next
            if integrate:
                self._iz = iz
            self._next = None

    def retract_due(self, t: float) -> bool:
        """Whether the law's phase should end now (requested, or task_duration reached)."""
        d = self.config.task_duration
        return self.retract_requested or (
            d > 0.0 and self.contact_since is not None and t - self.contact_since >= d)

    def start_retract(self, q: np.ndarray) -> None:
        """Leave the surface from where the tool is now."""
        self.phase = 'retract'
        self.retract_requested = False
        self._target = self._r(q)
        self._hold_f = None
        self._iz = np.zeros(len(q))
        self._since = None

    def _r(self, q: np.ndarray) -> np.ndarray:
        return self.setup.task.evaluate(0.0, q, np.zeros(len(q))).r.copy()

    # ------------------------------------------------------------------ commands
    def approach_speed(self, q: np.ndarray, jinv: np.ndarray) -> float:
        """Return the speed of this sample's approach [m/s] (see the module docstring)."""
        s = self.setup
        m1, known = s.dynamics.inertia(q, jinv @ self._e1)
        row = jinv[:, 0] @ m1     # M_r[0, 0] per parameter
        lo, hi = s.params.lower, s.params.upper
        mass = float(jinv[:, 0] @ known) + float(np.sum(np.maximum(row * lo, row * hi)))
        # the detection delay: the debounce's samples, one more, and the sensing's own lag
        period = s.gains.sample_period + self.sensing_delay / (
            self.config.approach_debounce_samples + 1)
        return impact_limited_speed(self.config, 1.0 / self.theta_min, max(mass, 0.0), period)

    def command(self, t: float, q, qd, f_n: float, beta, dt: float) -> tuple[np.ndarray, str]:
        """
        Joint torque [N m] of an approach, retract or hold sample, and the next phase.

        ``beta``: the parameters the loop's model runs on (the law's current estimates);
        ``dt``: the time the integral advances over. Nothing changes until :meth:`commit`.
        """
        s, c = self.setup, self.config
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        k = s.task.evaluate(0.0, q, qd)
        jinv = np.linalg.inv(k.J)
        if self._target is None:
            self._target = k.r.copy()
        if self._since is None:
            self._since = t
        n = len(q)
        gain = c.approach_gain
        pos = [i for i in range(1, n) if i not in s.task.velocity_rows]
        u = np.zeros(n)
        du = np.zeros(n)
        raw = gain * (self._target[pos] - k.r[pos])
        u[pos] = np.clip(raw, -c.max_rate, c.max_rate)   # a row far off returns slowly
        du[pos] = np.where(np.abs(raw) < c.max_rate, -gain * k.rdot[pos], 0.0)
        for i in s.task.velocity_rows:   # the law's null-space posture velocity
            dq = q - s.home
            u[i] = -s.gains.null_gain * (k.J[i] @ dq)
            du[i] = -s.gains.null_gain * (k.Jdot[i] @ dq + k.J[i] @ qd)
        phase = self.phase
        r_f, rd_f = float(k.r[0]), float(k.rdot[0])
        hold_f = self._hold_f
        if phase == 'hold' and hold_f is None:
            hold_f = r_f   # re-activated in the hold: hold here
        if phase == 'approach':
            if t - self._since < c.approach_settle:   # hold still while the integral settles
                err = self._target[0] - r_f
                u[0] = max(-c.max_rate, min(c.max_rate, gain * err))
                du[0] = -gain * rd_f if abs(gain * err) < c.max_rate else 0.0
            else:
                u[0] = -self.approach_speed(q, jinv)
        elif hold_f is None:   # retracting, still pressed: out at the retract speed
            u[0] = c.retract_speed
            if f_n > c.approach_contact_force:   # released: the gap counts from here
                hold_f = r_f + c.retract_gap
        else:
            err = hold_f - r_f
            v = max(-c.retract_speed, min(c.retract_speed, gain * err))
            u[0] = v
            if abs(v) < c.retract_speed:
                du[0] = -gain * rd_f
            if phase == 'retract' and abs(err) < 5e-4 and abs(rd_f) < 0.1 * c.retract_speed:
                phase = 'hold'
        yb, fb = task_regressors(s.dynamics, jinv, k, q, qd, u, du)
        z2 = k.rdot - u
        integral = 0.25 * c.approach_bandwidth * (self._k @ self._iz)
        u_r = yb @ np.asarray(beta, dtype=float) + fb - self._k @ z2 - integral
        tau = k.J.T @ u_r
        if not np.all(np.isfinite(tau)):
            raise ValueError(f'the {self.phase} loop gave a non-finite torque')
        self._next = (self._iz + dt * z2, hold_f, -(k.J.T @ integral))
        return tau, phase

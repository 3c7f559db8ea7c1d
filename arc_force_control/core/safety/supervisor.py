"""
The task around the law, for every robot: approach the surface, press and track, retract, hold.

The same for every robot (the SCARA's two joints, an arm's six or seven); its phases
:data:`PHASES`:

* ``approach``: the tool starts off the surface. A task-space velocity loop first holds it
  where it is (the settle), then moves it along the plane's outer normal towards the
  surface, holding the tangential position and the orientation where they were (the
  null-space row, on 7 joints, as the law does); a held row far off returns at ``max_rate``
  at most. First contact is decided on the force's change from a tare taken while the tool
  is held still (below); the law then starts by (57) from the measured state and the
  task's time (its desired trajectories) begins at that sample. What the loop applies
  beyond the law's model (its integral, and its model's heavier payload, below) is added
  to the law's command and fades out over ``handoff_fade`` (a minimum-jerk fade), so the
  torque does not jump at the handoff.
* ``contact`` / ``lost``: the law (the safety layer's contact monitor says which).
* ``retract`` (on request, or ``task_duration`` after first contact): out along the normal
  at ``retract_speed`` until the force is released, then on to ``retract_gap`` beyond that
  point; ``hold`` keeps it there.

First contact with a wrist F/T sensor. A flange sensor's contact force F is what the sensor
reads less the tool side's weight as the controller knows it, quasi-statically
(:mod:`~arc_force_control.core.sensing.tool_wrench`): in free air it reads what that knowledge
misses, which an absolute threshold on f_n takes for contact. (a) The weight: a tare's
error, or an unknown payload's if the sensor is not tared (up to 39 N with 4 kg; a payload
heavier than the law's estimate reads as a pull, which the safety layer's wrench check
stops first: an approach wants the sensor tared in free air, ``ft_tare``), and the sensor's
bias, all constant while the orientation is held. (b) The tool side's m a: F = R f + m g -
m a, so a tool side accelerating towards the surface reads as a push (a 2 kg payload that
the law's nominal model does not hold falls at about 4 m/s^2 as the first command goes
out: -8.3 N on the second sample). (c) The noise. Hence:

1. **The hold errs away from the surface.** Before first contact the law has estimated
   nothing, so the loop's model takes, for each unknown parameter the normal row's gravity
   depends on, the end of its box Omega_beta that lifts most: beta_i = upper_i where
   d G_r1 / d beta_i > 0, else lower_i (G_r1 = e_1^T J_r^-T g(q), the force that holds the
   tool along the outer normal; on a table, the heaviest payload). Whatever the payload in
   the box, the first command then holds at least its weight along the normal: the tool
   may rise while the integral takes up the difference, and what the hold's model does not
   know of the payload's centre and inertia (which do not load the normal row) lowers it
   by a fraction of a millimetre at most (docs/arm.md), where the law's nominal payload
   would let the heaviest one sag it by millimetres. Its damping is K = w M_r at these
   parameters: along the normal (M_r[0, 0] depends on the payload's mass alone) at least
   any payload's of the box, so the loop is critically damped or more there.
2. **The tare.** The settle lasts at least ``approach_settle`` and until the tool has moved
   less than ``approach_still_travel`` along the normal over the last
   ``approach_tare_samples`` samples; their mean f_n is the tare f_0 (the constant part of
   (a) whatever it is) and the spread of their ``approach_average_samples``-sample means
   around it, sigma, the noise (c) as the detector sees it (a low-pass's correlation
   included). No first contact is taken before the tare: the tool is held where it started,
   off the surface (one that starts touching is taken for free air, and first contact comes
   once it presses |F_c| more).
3. **The detector.** The mean of the last ``approach_average_samples`` values of f_n - f_0
   at or below F_c = min(``approach_contact_force``, -``approach_noise_factor`` sigma) for
   ``approach_debounce_samples`` samples in a row: contact. The mean takes the noise down
   by about the square root of its length for a delay of half of it.
4. **The start of the motion.** The speed rises from 0 to v along a minimum-jerk ramp over
   ``approach_ramp`` (peak acceleration 1.875 v / ``approach_ramp``); while it does, and
   for the detector's window and the loop's lag (4 / omega_a) after, F_c is widened by
   m_max times that peak, m_max the largest task-space inertia along the normal over the
   box (at least the tool side's mass): (b) cannot fool it.

The loop is the law's backstepping with a reference velocity u_1d instead of the law's, and
an integral of the velocity error: u_r = M_r du_1d/dt + C_r u_1d + G_r - K (z + w/4 I_z),
z = rdot - u_1d, dI_z/dt = z, tau = J_r^T u_r, with M_r, C_r, G_r from the law's regressor
(:func:`~arc_force_control.core.law.vector_law.task_regressors`) at the law's current estimates,
before first contact at the lifting end of the box (1.), and K = w M, w =
``approach_bandwidth``, M the nominal task inertia at home (the law's metric; before first
contact the task inertia at the lifting end where the loop starts): the error's dynamics
s^2 + w s + w^2 / 4, critically damped when M is the true inertia, overdamped when it is
more. The integral takes up what the model does not know.
u_1d: on the normal row -v s(tau) while approaching (the ramp), +retract_speed out, or
k (r_f* - r_f) limited to the retract speed towards the hold point; on the position rows
k (r* - r); on a null-space row the law's posture velocity. The integral starts at zero with
each phase.

The approach speed is the SCARA's impact bound with the detector's threshold and delay:
a mass m reaching a spring k at speed v rebounds with a peak force v sqrt(k m); until the
contact is detected the loop pushes on, the force passing |F_c| and then k v T_d more, so
F_peak <= |F_c| + v (k T_d + sqrt(k m)) and

    v = min(approach_speed, (max_impact_force - |F_c|) / (k_max T_d + sqrt(k_max m)))

with k_max = 1 / theta_min the stiffest surface the law allows, m the largest task-space
inertia along the normal over the parameters' box at the current posture, and T_d =
(debounce + 1 + (W - 1) / 2) T plus the sensing's lag (a force low-pass's 1 / (2 pi f_c)),
W = ``approach_average_samples``: the mean lags a rising force by (W - 1) / 2 samples. A
noise that leaves no speed (|F_c| >= max_impact_force) fails the loop's sample with the
reason: the safety layer latches its stop, which holds the tool where it is.
"""

from __future__ import annotations

from math import sqrt
from typing import NamedTuple

import numpy as np

from ..config.params import ApproachConfig
from ..law.vector_law import nominal_task_inertia, task_regressors

__all__ = ['ArmTaskSupervisor', 'ApproachTare', 'PHASES', 'PHASE_CODES',
           'lifting_parameters']

#: The task's phases, in the order of their numbers on the internals (``phase``).
PHASES = ('approach', 'contact', 'lost', 'retract', 'hold')
#: The numbers the phases have on the internals (``phase``).
PHASE_CODES = {p: float(i) for i, p in enumerate(PHASES)}

#: The minimum-jerk ramp's peak rate: max ds/dtau of 10 tau^3 - 15 tau^4 + 6 tau^5.
RAMP_PEAK = 1.875


class ApproachTare(NamedTuple):
    """
    The free-air reading an approach judges first contact against (module docstring, 2.-4.).

    ``force`` [N]: f_0, the mean f_n of the still samples; ``noise`` [N]: the spread of the
    detector's means around it; ``threshold`` [N]: F_c; ``since`` [s]: when the motion
    started; ``widening`` [N]: m_max times the ramp's peak acceleration, taken off F_c until
    ``widened_until`` [s].
    """

    force: float
    noise: float
    threshold: float
    since: float
    widening: float
    widened_until: float


class _Detection(NamedTuple):
    """What :meth:`ArmTaskSupervisor.propose_contact` proposes: its window and run."""

    window: tuple
    run: int


def lifting_parameters(coefficients, beta, lower, upper, tolerance: float = 1e-6
                       ) -> np.ndarray:
    """
    Return beta with each parameter the normal row's gravity depends on at its lifting end.

    ``coefficients`` (p,): d G_r1 / d beta (G_r1 the force along the outer normal that holds
    the tool); where one is positive the parameter goes to ``upper``, negative to ``lower``;
    where it is below ``tolerance`` times the largest it keeps its value (point 1. of the
    module docstring).
    """
    c = np.asarray(coefficients, dtype=float)
    out = np.array(beta, dtype=float)
    big = np.abs(c) > tolerance * max(float(np.max(np.abs(c))), 1e-300)
    out[big & (c > 0.0)] = np.asarray(upper, dtype=float)[big & (c > 0.0)]
    out[big & (c < 0.0)] = np.asarray(lower, dtype=float)[big & (c < 0.0)]
    return out


def _ramp(tau: float) -> tuple[float, float]:
    """Return the minimum-jerk ramp s(tau) and ds/dtau: 0 to 1 over tau in [0, 1]."""
    if tau >= 1.0:
        return 1.0, 0.0
    tau = max(tau, 0.0)
    return (tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau),
            30.0 * tau * tau * (1.0 - tau) * (1.0 - tau))


class ArmTaskSupervisor:
    """
    The phase of the task and the commands of the phases without the law.

    Parameters
    ----------
    setup : Setup
        The law and its arm (:func:`~arc_force_control.core.law.urdf_setup.build_arm_law`).
    config : ApproachConfig
    theta_min : float
        The law's smallest compliance: k_max = 1 / theta_min.
    sensing_delay : float [s]
        How much later the force reaches the law than the contact happens beyond the
        samples themselves (a low-pass: 1 / (2 pi f_c)); it adds to the detection delay.

    """

    def __init__(self, setup, config: ApproachConfig, theta_min: float,
                 sensing_delay: float = 0.0) -> None:
        self.setup = setup
        self.config = config
        self.theta_min = theta_min
        self.sensing_delay = sensing_delay
        self.phase = 'approach' if config.start_phase == 'approach' else 'contact'
        self.contact_since: float | None = None
        self.retract_requested = False
        self._pressed = False      # the retract started from the law, pressing
        n = setup.model.n
        self._run = 0
        self._window: tuple = ()   # the detector's last values of f_n - f_0
        self.tare: ApproachTare | None = None   # None until the settle has taken it
        self._held: tuple = ()     # the settle's last (f_n, r_f)
        self._lifting = None       # the loop's parameters before first contact (1.)
        self._m_lift = None        # M_r with them at the loop's start
        self._target = None   # r (n,) held during the approach and retract
        self._hold_f = None   # the hold's r_f, from where the force was released
        self._iz = np.zeros(n)   # the integral of the velocity error
        self._next = None     # what command() proposes: committed once the torque is sent
        self._since = None    # the time this phase's loop started (the settle's clock)
        # what the loop applied beyond the law's model at the last sample: carried into
        # the law at first contact
        self.handoff_torque = np.zeros(n)
        # K = omega_a M_r0, M_r0 the nominal task inertia at home (the law's metric)
        metric = setup.gains.robust_metric
        self._m_r0 = np.eye(n) if metric is None else np.asarray(metric, dtype=float)
        self._e1 = np.zeros(n)
        self._e1[0] = 1.0

    def reconfigure(self, config: ApproachConfig) -> None:
        """Use new settings from the next sample on; the phase and the tare are kept."""
        self.config = config

    # ------------------------------------------------------------------ phase changes
    def reset_loop(self) -> None:
        """
        Forget the loop's targets, integral and tare (a new activation, inputs back after a gap).

        The phase is kept; what is held is where the tool is at the next sample, and an
        approach settles and tares again there.
        """
        n = self.setup.model.n
        self._target = None
        self._iz = np.zeros(n)
        self._run = 0
        self._window = ()
        self.tare = None
        self._held = ()
        self._lifting = None
        self._m_lift = None
        self._next = None
        self._since = None
        if self.phase == 'hold':
            self._hold_f = None   # hold where it is (command() takes r_f then)
        self.handoff_torque = np.zeros(n)

    def start_contact(self, t: float) -> None:
        """Hand over to the law at time t (first contact, or the start in contact)."""
        self.phase = 'contact'
        self.contact_since = t
        self._run = 0
        self._window = ()

    def propose_contact(self, t: float, f_n: float) -> tuple[_Detection | None, bool]:
        """
        Approach: the detector's next state after f_n [N] at t [s], and whether it is contact.

        None (and no contact) until the tare is taken (module docstring, 2.-4.); nothing
        changes until :meth:`commit`.
        """
        tare, c = self.tare, self.config
        if tare is None:
            return None, False
        width = c.approach_average_samples
        window = (self._window + (f_n - tare.force,))[-width:]
        if len(window) < width:
            return _Detection(window, 0), False
        threshold = tare.threshold - (tare.widening if t < tare.widened_until else 0.0)
        run = self._run + 1 if sum(window) / width <= threshold else 0
        return _Detection(window, run), run >= c.approach_debounce_samples

    def commit(self, detection: _Detection | None = None, integrate: bool = True) -> None:
        """
        Keep what the last :meth:`command` (and :meth:`propose_contact`) proposed.

        Called once the torque was sent. ``integrate`` False (the torque was clipped): the
        integral keeps its value (anti-windup).
        """
        if detection is not None:
            self._window, self._run = detection
        if self._next is not None:
            iz, self._hold_f, self.handoff_torque, self._held, tare = self._next
            if tare is not None:
                self.tare = tare
            if integrate:
                self._iz = iz
            self._next = None

    def retract_due(self, t: float) -> bool:
        """Whether the law's phase should end now (requested, or task_duration reached)."""
        d = self.config.task_duration
        return self.retract_requested or (
            d > 0.0 and self.contact_since is not None and t - self.contact_since >= d)

    def start_retract(self, q: np.ndarray, t: float = 0.0) -> None:
        """Leave the surface from where the tool is now (at time t [s]: the surface then)."""
        self._pressed = self.phase in ('contact', 'lost')   # from the law, pressing
        self.phase = 'retract'
        self.retract_requested = False
        self._target = self._r(q, t)
        self._hold_f = None
        self._iz = np.zeros(len(q))
        self._since = None

    def _r(self, q: np.ndarray, t: float) -> np.ndarray:
        return self.setup.task.evaluate(t, q, np.zeros(len(q))).r.copy()

    # ------------------------------------------------------------------ the approach
    def threshold(self) -> float:
        """Return F_c [N]: the tare's, or ``approach_contact_force`` before it is taken."""
        return self.config.approach_contact_force if self.tare is None else self.tare.threshold

    def normal_mass(self, q: np.ndarray, jinv: np.ndarray) -> float:
        """Return m [kg]: the largest M_r[0, 0] over the parameters' box at q."""
        s = self.setup
        m1, known = s.dynamics.inertia(q, jinv @ self._e1)
        row = jinv[:, 0] @ m1     # M_r[0, 0] per parameter
        lo, hi = s.params.lower, s.params.upper
        mass = float(jinv[:, 0] @ known) + float(np.sum(np.maximum(row * lo, row * hi)))
        return max(mass, 0.0)

    def detection_delay(self) -> float:
        """Return T_d [s]: (debounce + 1 + (W - 1) / 2) samples and the sensing's lag."""
        c = self.config
        samples = c.approach_debounce_samples + 1 + 0.5 * (c.approach_average_samples - 1)
        return samples * self.setup.gains.sample_period + self.sensing_delay

    def approach_speed(self, q: np.ndarray, jinv: np.ndarray,
                       threshold: float | None = None) -> float:
        """
        Return the speed of this sample's approach [m/s] (see the module docstring).

        ``threshold``: F_c [N] (default: :meth:`threshold`). ValueError if |F_c| leaves no
        speed under ``max_impact_force``.
        """
        c = self.config
        f_c = abs(self.threshold() if threshold is None else threshold)
        if f_c >= c.max_impact_force:
            raise ValueError(f'the first-contact threshold {f_c:.3g} N (approach_noise_factor '
                             "times the force's spread over the tare) leaves no approach "
                             f'speed under max_impact_force = {c.max_impact_force:g} N')
        k_max = 1.0 / self.theta_min
        return min(c.approach_speed, (c.max_impact_force - f_c) / (
            k_max * self.detection_delay() + sqrt(k_max * self.normal_mass(q, jinv))))

    def _taken(self, t: float, held: tuple, q: np.ndarray, jinv: np.ndarray
               ) -> ApproachTare | None:
        """Return the tare once the settle's samples allow it (module docstring, 2.)."""
        c = self.config
        if t - self._since < c.approach_settle or len(held) < c.approach_tare_samples:
            return None
        f, r = np.array(held).T
        if float(np.max(r) - np.min(r)) > c.approach_still_travel:
            return None
        force = float(np.mean(f))
        width = c.approach_average_samples
        means = np.convolve(f, np.full(width, 1.0 / width), mode='valid')
        noise = float(np.sqrt(np.mean((means - force) ** 2)))
        threshold = min(c.approach_contact_force, -c.approach_noise_factor * noise)
        v = self.approach_speed(q, jinv, threshold)
        ramp = c.approach_ramp
        widening = (self.normal_mass(q, jinv) * RAMP_PEAK * v / ramp) if ramp > 0.0 else 0.0
        until = t + ramp + width * self.setup.gains.sample_period + 4.0 / c.approach_bandwidth
        return ApproachTare(force, noise, threshold, t, widening, until)

    def _loop_parameters(self, q: np.ndarray, jinv: np.ndarray, beta: np.ndarray
                         ) -> np.ndarray:
        """Return the loop model's parameters: before first contact the lifting end (1.)."""
        if self.phase != 'approach':
            return beta
        if self._lifting is None:
            s = self.setup
            zero = np.zeros(len(q))
            y, _ = s.dynamics.regressor(q, zero, zero, zero)
            self._lifting = lifting_parameters(jinv[:, 0] @ y, beta, s.params.lower,
                                               s.params.upper)
            self._m_lift = nominal_task_inertia(s.task, s.dynamics, q, self._lifting)
        return self._lifting

    def _damping(self) -> np.ndarray:
        """Return K: omega_a M_r0, before first contact omega_a M_r at the lifting end."""
        m = self._m_lift if self.phase == 'approach' and self._m_lift is not None else self._m_r0
        return self.config.approach_bandwidth * m

    # ------------------------------------------------------------------ commands
    def command(self, t: float, q, qd, f_n: float, beta, dt: float) -> tuple[np.ndarray, str]:
        """
        Joint torque [N m] of an approach, retract or hold sample, and the next phase.

        ``beta``: the law's current estimates; ``dt``: the time the integral advances over.
        Nothing changes until :meth:`commit`.
        """
        s, c = self.setup, self.config
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        beta = np.asarray(beta, dtype=float)
        k = s.task.evaluate(t, q, qd)   # the surface at t: a moving one, the SCARA's
        jinv = np.linalg.inv(k.J)
        if self._target is None:
            self._target = k.r.copy()
        if self._since is None:
            self._since = t
        model = self._loop_parameters(q, jinv, beta)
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
        held, tare = self._held, None
        if phase == 'hold' and hold_f is None:
            hold_f = r_f   # re-activated in the hold: hold here
        if phase == 'approach' and self.tare is None:   # the settle: held still, tared
            held = (held + ((f_n, r_f),))[-c.approach_tare_samples:]
            tare = self._taken(t, held, q, jinv)
            err = self._target[0] - r_f
            u[0] = max(-c.max_rate, min(c.max_rate, gain * err))
            du[0] = -gain * rd_f if abs(gain * err) < c.max_rate else 0.0
        elif phase == 'approach':   # in along the normal, the speed ramped up
            v = self.approach_speed(q, jinv)
            ramp = c.approach_ramp
            if ramp > 0.0:
                ramped, rate = _ramp((t - self.tare.since) / ramp)
                u[0], du[0] = -v * ramped, -v * rate / ramp
            else:
                u[0] = -v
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
        damping = self._damping()
        integral = 0.25 * c.approach_bandwidth * (damping @ self._iz)
        u_r = yb @ model + fb - damping @ z2 - integral
        if phase == 'retract' and hold_f is None and self._pressed:
            # still pressed: the loop takes over the measured normal force the law held
            # (less the free-air tare, what a wrist sensor misreads there), so the surface's
            # spring does not throw the tool out and the loop's integral back in
            u_r[0] += f_n - (self.tare.force if self.tare is not None else 0.0)
        tau = k.J.T @ u_r
        if not np.all(np.isfinite(tau)):
            raise ValueError(f'the {self.phase} loop gave a non-finite torque')
        beyond = k.J.T @ (yb @ (model - beta) - integral)   # what the law's model lacks
        self._next = (self._iz + dt * z2, hold_f, beyond, held, tare)
        return tau, phase

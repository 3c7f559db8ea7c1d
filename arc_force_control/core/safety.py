"""
The safety layer between the law and the robot: guards, limits, watchdog, contact.

Pure logic (no ROS). :class:`GuardedController` is what both the controller node and the
offline :func:`~arc_force_control.core.simulate.simulate` run, so a lock-step ROS run equals
the offline one also when a limit binds, a sample is refused or contact is lost.

What each part does (parameters in :class:`~arc_force_control.core.params.SafetyConfig`):

* :class:`~arc_force_control.core.input_guard.InputGuard`, plausibility of each measurement
  (its own module: what cannot be true is refused, what must not go on stops the arm). A
  refused sample advances no state at all.
* :class:`SafetyLayer`, the command: each joint torque saturated to its limit; a non-finite
  torque, or one beyond ``torque_fault_factor`` times its limit, is a fault and the safe
  command goes out instead. The watchdog counts samples without new inputs.
* :class:`ContactMonitor`, contact with hysteresis and debounce: contact is lost after
  ``contact_debounce_samples`` samples with f_n >= ``contact_lost_force`` and regained after
  as many with f_n <= ``contact_force``, so sensor noise near zero does not restart the law
  every sample.
* Windup: adaptation and the integrators I_f, z_p are frozen on every sample without contact
  (the contact model (3) the estimates rest on does not hold) and on every saturated sample
  (the torque the law asked for was not applied). The law restarts by (57) when contact
  returns and after a gap in the inputs.
* Any exception inside the law (ZeroDivisionError, OverflowError, ...) gives the safe command
  and leaves the law's state as it was.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import NamedTuple, Sequence

from .certificate import CertificateSample, scara_certificate
from .controller import ArcController, ArcDiagnostics
from .ft_sensor import ForceFrontEnd
from .input_guard import InputGuard, Measurement, RejectedInput
from .params import ControllerConfig, ForceSensorConfig, GeometryConfig, SafetyConfig, TaskConfig
from .references import (check_force_target, check_motion_target, ReferenceRefused,
                         setpoint_move)
from .stop import StopReaction
from .supervisor import PHASE_CODES, TaskSupervisor
from .surface import normal_coordinate
from .trajectories import SetpointMove
from .wrench_check import WrenchCheck

__all__ = ['SafetyLayer', 'SafetyCounters', 'ContactMonitor', 'GuardedController', 'Command',
           'INTERNAL_NAMES', 'SAFETY_FIELDS', 'internals_values', 'ReferenceRefused',
           'largest_desired_force', 'CEILING_FACTOR']

#: The force ceiling's default: this many times the largest |f_nd| the task asks for.
CEILING_FACTOR = 2.0

#: What the safety layer adds to the law's internals: the command sent [N m], the debounced
#: contact flag, whether the command was saturated, whether adaptation was frozen, the
#: task's phase (:data:`~arc_force_control.core.supervisor.PHASE_CODES`), and the task time
#: [s] (the law's time: from the task's start, whatever the stamps' epoch).
#: Then the online check of Theorem 1 (:mod:`~arc_force_control.core.certificate`): the bound
#: B(t) on V, the margin B - V, and 1 while V <= B, 0 when exceeded (NaN: no guarantee).
#: Last, 1 while the stop of :mod:`~arc_force_control.core.stop` is latched.
SAFETY_FIELDS = ('cmd1', 'cmd2', 'contact', 'saturated', 'frozen', 'phase', 'task_time',
                 'V_bound', 'V_margin', 'certificate', 'stop')
#: Every internal of a sample, in the order of :func:`internals_values` (t is the stamp).
INTERNAL_NAMES = tuple(n for n in ArcDiagnostics._fields if n != 't') + SAFETY_FIELDS
_NO_DIAG = (math.nan,) * (len(ArcDiagnostics._fields) - 1)


@dataclass
class SafetyCounters:
    """What the safety layer has done so far in a run."""

    samples: int = 0
    rejected_inputs: int = 0
    saturated: int = 0
    output_faults: int = 0
    watchdog_trips: int = 0
    stale_samples: int = 0
    contact_lost_samples: int = 0
    contact_losses: int = 0
    restarts: int = 0
    certificate_exceeded: int = 0
    stops: int = 0
    stop_samples: int = 0


class ContactMonitor:
    """
    Contact state with hysteresis in force and a debounce in samples.

    Starts in contact (Section IV starts pressing). :meth:`propose` computes the state after
    one more sample without changing anything; :meth:`accept` makes it current and counts.
    """

    def __init__(self, config: SafetyConfig, counters: SafetyCounters,
                 in_contact: bool = True) -> None:
        self.config = config
        self.counters = counters
        self.in_contact = in_contact
        self.run = 0

    def propose(self, f_n: float) -> tuple[bool, int, str]:
        """Return (in_contact, run, event) after a sample of f_n [N]; event: lost, regained, ''."""
        c = self.config
        if self.in_contact:
            run = self.run + 1 if f_n >= c.contact_lost_force else 0
        else:
            run = self.run + 1 if f_n <= c.contact_force else 0
        if run >= c.contact_debounce_samples:
            return (not self.in_contact, 0, 'lost' if self.in_contact else 'regained')
        return (self.in_contact, run, '')

    def accept(self, proposal: tuple[bool, int, str]) -> None:
        """Make a proposal of :meth:`propose` the current state."""
        self.in_contact, self.run, event = proposal
        if event == 'lost':
            self.counters.contact_losses += 1
        if not self.in_contact:
            self.counters.contact_lost_samples += 1

    def update(self, f_n: float) -> str:
        """Propose and accept in one call; returns the event."""
        proposal = self.propose(f_n)
        self.accept(proposal)
        return proposal[2]


@dataclass
class SafetyLayer:
    """
    Saturation, fault detection and watchdog of one controller.

    Parameters
    ----------
    torque_limits : (n,) [N m]
        Largest |torque| per joint (the SCARA's two, an arm's six or seven).
    timeout_samples : int
        Samples without a new input after which the watchdog trips.
    safe_command : str
        'zero' (zero torque) or 'hold' (the last command sent).
    fault_factor : float
        A torque beyond this many times its limit is a fault, like a non-finite one.

    """

    torque_limits: Sequence[float]
    timeout_samples: int = 5
    safe_command: str = 'zero'
    fault_factor: float = 3.0
    counters: SafetyCounters = field(default_factory=SafetyCounters)
    tripped: bool = False
    last_command: tuple = ()
    _since_input: int = 0

    def __post_init__(self) -> None:
        if not self.last_command:
            self.last_command = tuple(0.0 for _ in self.torque_limits)

    @classmethod
    def from_config(cls, config: SafetyConfig, counters: SafetyCounters | None = None
                    ) -> 'SafetyLayer':
        """Build from a :class:`SafetyConfig`."""
        return cls(config.torque_limits, config.input_timeout_samples, config.safe_command,
                   config.torque_fault_factor, counters or SafetyCounters())

    def fault(self, tau: Sequence[float]) -> str:
        """Return why ``tau`` must not be sent ('' if it may be, after saturation)."""
        for i, (v, lim) in enumerate(zip(tau, self.torque_limits)):
            if not math.isfinite(v):
                return f'non-finite torque tau{i + 1} = {v!r}'
            if abs(v) > self.fault_factor * lim:
                return (f'torque tau{i + 1} = {v:.6g} N m is beyond {self.fault_factor:g} x '
                        f'its limit {lim:g}')
        return ''

    def saturate(self, tau: Sequence[float], checked: bool = False
                 ) -> tuple[tuple[float, float], bool]:
        """
        Clip each joint torque to its limit; returns (torque, whether any was clipped).

        A fault (see :meth:`fault`) gives the safe command instead, counted as an output
        fault, and is reported as clipped; ``checked``: the caller already ruled one out.
        """
        if not checked and self.fault(tau):
            self.counters.output_faults += 1
            return self.safe(), True
        out, clipped = [], False
        for v, lim in zip(tau, self.torque_limits):
            if v > lim:
                v, clipped = lim, True
            elif v < -lim:
                v, clipped = -lim, True
            out.append(float(v))
        if clipped:
            self.counters.saturated += 1
        self.last_command = tuple(out)
        return self.last_command, clipped

    def safe(self) -> tuple:
        """Return the command to send while inputs are stale or the law's output unusable."""
        if self.safe_command == 'hold':
            return self.last_command
        return tuple(0.0 for _ in self.torque_limits)

    def expire(self) -> str:
        """
        Trip, or stay tripped: the inputs are older than the timeout (a watchdog on age).

        Returns 'trip' the first time, 'stale' while it stays tripped; counts both.
        """
        self.counters.stale_samples += 1
        if not self.tripped:
            self.tripped = True
            self.counters.watchdog_trips += 1
            return 'trip'
        return 'stale'

    def input_tick(self, fresh: bool) -> str:
        """
        Advance the watchdog by one sample; ``fresh`` says whether a new input came.

        Returns 'ok', 'trip' (just tripped), 'stale' (still tripped) or 'recover' (fresh
        inputs after a trip: restart the law by (57)).
        """
        if fresh:
            self._since_input = 0
            if self.tripped:
                self.tripped = False
                return 'recover'
            return 'ok'
        self._since_input += 1
        if self._since_input >= self.timeout_samples:
            self.counters.stale_samples += 1
            if not self.tripped:
                self.tripped = True
                self.counters.watchdog_trips += 1
                return 'trip'
            return 'stale'
        return 'ok'


class Command(NamedTuple):
    """
    What the safety layer decided for one sample.

    Attributes
    ----------
    tau : (2,) [N m]
        The joint torque to send.
    status : str
        'ok', 'saturated' (clipped to the limits), 'safe' (the safe command: see reason) or
        'stop' (the latched stop of :mod:`~arc_force_control.core.stop`: see reason).
    reason : str
        Why the safe command was sent; '' otherwise.
    event : str
        'contact lost', 'contact regained', 'restart after a gap' or ''.
    diag : ArcDiagnostics or None
        The law's internals (None when the law did not compute).
    contact, frozen : bool
        The debounced contact flag; whether adaptation and integrators were held.

    """

    tau: tuple
    status: str
    reason: str
    event: str
    diag: ArcDiagnostics | None
    contact: bool
    frozen: bool
    phase: str = 'contact'
    t: float = math.nan
    restarted: bool = False
    certificate: CertificateSample = CertificateSample(math.nan, math.nan, False)


def internals_values(cmd: Command) -> tuple:
    """Return the values of :data:`INTERNAL_NAMES` of a sample (NaN where the law did not run)."""
    diag = _NO_DIAG if cmd.diag is None else cmd.diag[1:]
    c = cmd.certificate
    held = math.nan if math.isnan(c.bound) else float(not c.exceeded)
    return diag + (cmd.tau[0], cmd.tau[1], float(cmd.contact),
                   float(cmd.status == 'saturated'), float(cmd.frozen), PHASE_CODES[cmd.phase],
                   cmd.t, c.bound, c.margin, held, float(cmd.status == 'stop'))


class GuardedController:
    """
    The ARC law behind the safety layer: measurements in, the command to send out.

    Parameters
    ----------
    geometry : GeometryConfig
    config : ControllerConfig
    safety : SafetyConfig

    """

    def __init__(self, geometry: GeometryConfig, config: ControllerConfig,
                 safety: SafetyConfig | None = None, sensor: ForceSensorConfig | None = None,
                 task: TaskConfig | None = None) -> None:
        safety = safety or SafetyConfig()
        self.geometry = geometry
        self.controller = ArcController(geometry, config)
        self.certificate = scara_certificate(geometry, config, self.controller.law.gains)
        self.counters = SafetyCounters()
        self.wrench = WrenchCheck(safety, config)
        self.configure_safety(safety)
        self.front = ForceFrontEnd(sensor or ForceSensorConfig(), config.sample_period)
        self.supervisor = TaskSupervisor(geometry, task or TaskConfig(), config)
        self.last: Measurement | None = None
        self._yielding = False   # the stop gives way: the force is above its ceiling
        self._suspect: Measurement | None = None  # a refused first sample in danger
        self._largest = None     # (what it depends on, largest |f_nd|, valid until t)
        self._t = math.nan
        self._pending = {}     # references waiting for the law to run
        self._vector = None    # the law's VectorDiagnostics of the sample being computed

    def set_reference(self, kind: str, target: float, t: float) -> str:
        """
        Take a new desired normal force f_nd [N] ('force') or r_pd [m] ('motion') at time t.

        Raises ReferenceRefused (the last valid reference stays). Before the law runs (an
        approach) the target waits for it. Returns what was done.
        """
        if kind == 'force':
            check_force_target(target, self.controller.config)
        else:
            check_motion_target(target, t, self.geometry, self.safety)
        ctl = self.controller
        if ctl.state is None or self.supervisor.phase not in ('contact', 'lost'):
            self._pending[kind] = target
            return f'{kind} reference {target:g} kept until the law runs'
        if not self._apply_reference(kind, target, t):
            return f'{kind} reference {target:g} already followed'
        return f'{kind} reference {target:g} taken'

    def _apply_reference(self, kind: str, target: float, t: float) -> bool:
        """Start the move to ``target``; False if the reference already goes there."""
        ctl = self.controller
        pending = ctl.pending_desired(kind)
        desired = pending or ctl.desired(kind)
        if isinstance(desired, SetpointMove) and desired.target == target:
            return False  # a reference published again (a latched or periodic publisher)
        move = setpoint_move(kind, desired.evaluate(t), target, t, self.supervisor.task,
                             ctl.config)
        ctl.set_desired(**{kind: move})
        return True

    def max_contact_force(self, t: float = math.inf) -> float:
        """
        Return the force ceiling [N] at task time t: ``max_contact_force``, or its default.

        The default is CEILING_FACTOR times the largest |f_nd| the task asks for now (the
        configured trajectory, a live reference's move from its start to its target until it
        is done, then its target, and a reference waiting for the law), at least that plus
        twice ``max_impact_force`` (room for the impact of a first or regained contact on a
        light task), and never above the sensor's range ``max_force``.
        """
        c = self.safety.max_contact_force
        if c > 0.0:
            return c
        largest = self.largest_force(t)
        return min(max(CEILING_FACTOR * largest,
                       largest + 2.0 * self.supervisor.task.max_impact_force),
                   self.safety.max_force)

    def largest_force(self, t: float) -> float:
        """Return the largest |f_nd| [N] the task asks for at task time t (see the ceiling)."""
        ctl = self.controller
        state = ctl.state
        key = (self._pending.get('force'), ctl.pending_desired('force'),
               state.force_filter.desired if state is not None else None, ctl.config)
        cached = self._largest
        if cached is not None and cached[0] == key and t < cached[2]:
            return cached[1]
        values = [abs(key[0])] if key[0] is not None else []
        until = math.inf  # the value holds until a move in it is done
        for d in key[1:3]:
            if isinstance(d, SetpointMove):
                end = d.t0 + max(d.duration, d.fade)
                values += [abs(d.target)] if t >= end else [abs(d.start), abs(d.target)]
                if t < end:
                    until = min(until, end)
            elif d is not None:
                values.append(largest_desired_force(ctl.config))
        value = max(values) if values else largest_desired_force(ctl.config)
        self._largest = (key, value, until)
        return value

    def reset_faults(self) -> None:
        """Release the latched stop and forget the wrench evidence (a new activation)."""
        self.stop.reset()
        self.wrench.reset()
        self._yielding = False
        self._suspect = None

    def configure_safety(self, safety: SafetyConfig) -> None:
        """Use new safety parameters from the next sample on (counters and states kept)."""
        old = getattr(self, 'layer', None)
        self.safety = safety
        self.guard = InputGuard(self.geometry, safety)
        self.layer = SafetyLayer.from_config(safety, self.counters)
        self.wrench.configure(safety, self.controller.config)
        stop = getattr(self, 'stop', None)
        self.stop = StopReaction(safety, self.controller.config.sample_period)
        contact = getattr(self, 'contact', None)
        self.contact = ContactMonitor(safety, self.counters,
                                      True if contact is None else contact.in_contact)
        if old is not None:
            self.layer.tripped, self.layer.last_command = old.tripped, old.last_command
            self.layer._since_input = old._since_input
            self.contact.run = contact.run
            self.stop.reason = stop.reason
            if stop.config.safe_reaction == safety.safe_reaction:
                self.stop.anchor, self.stop.last_t = stop.anchor, stop.last_t

    def reconfigure(self, config: ControllerConfig) -> None:
        """Use new law parameters from the next sample on (see ArcController.reconfigure)."""
        self.controller.reconfigure(config)
        self.supervisor.reconfigure(self.supervisor.task, config)
        self.certificate = scara_certificate(self.geometry, config,
                                             self.controller.law.gains)
        self.wrench.configure(self.safety, config)

    def configure_task(self, task: TaskConfig | None = None,
                       sensor: ForceSensorConfig | None = None) -> None:
        """Use new task or sensor settings from the next sample on."""
        if task is not None:
            self.supervisor.reconfigure(task, self.controller.config)
        if sensor is not None:
            self.front.reconfigure(sensor)

    @property
    def config(self) -> ControllerConfig:
        """Return the law's configuration."""
        return self.controller.config

    def request_restart(self) -> None:
        """Re-initialize the law by (57) at the next sample."""
        self.controller.request_restart()

    def check(self, m: Measurement) -> None:
        """Raise RejectedInput if ``m`` must not reach the law (no state changes)."""
        self.guard.check(m, self.last)

    def safe_command(self, reason: str) -> Command:
        """Return the safe command, for a sample the law cannot compute (nothing advances)."""
        return Command(self.layer.safe(), 'safe', reason, '', None, self.contact.in_contact,
                       True, self.supervisor.phase, self._t)

    def integration_step(self, t: float) -> float:
        """
        Return the time [s] the law integrates this sample over: since the last accepted one.

        Stamps have nanosecond resolution: a step within 1 ns of the sample period T is T
        exactly (so a lock-step run integrates as the offline one, bit for bit). At most
        ``max_integration_samples`` T: after a longer gap the rates of one sample would be
        held too long (past ``input_timeout_samples`` the law restarts by (57) anyway).
        """
        T = self.controller.config.sample_period
        if self.last is None:
            return T
        dt = t - self.last.t
        if abs(dt - T) <= 1e-9:
            return T
        return min(dt, self.safety.max_integration_samples * T)

    def step(self, t: float, q: Sequence[float], qd: Sequence[float],
             force: Sequence[float], contents_checked: bool = False) -> Command:
        """
        Return the command for the sample at task time t [s] (q [rad], qd [rad/s]).

        See :meth:`_step`; the command also carries the online check of Theorem 1 on the
        law's own V (with the estimates): every sample the law computed is checked, saturated
        or frozen ones included (the theorem assumes neither); a sample without the law is a
        gap in the check.
        """
        self._vector = None
        cmd = self._step(t, q, qd, force, contents_checked)
        d = self._vector   # the law's own internals of this sample, if it ran
        valid = d is not None and cmd.diag is not None and cmd.status in ('ok', 'saturated')
        sample = self.certificate.update(cmd.t, q, d, d.V if valid else math.nan,
                                         cmd.restarted, valid)
        if sample.exceeded:
            self.counters.certificate_exceeded += 1
        return cmd._replace(certificate=sample)

    def _step(self, t: float, q: Sequence[float], qd: Sequence[float],
              force: Sequence[float], contents_checked: bool = False) -> Command:
        """
        Return the command for the sample at task time t [s] (q [rad], qd [rad/s]).

        ``force`` [N] is the wrench's force as measured (the front end turns it into the
        base-frame force on the surface). A measurement that cannot be true gives the safe
        command with the reason and changes no state; a state that must not go on (see
        :meth:`InputGuard.danger`, the force ceiling, :class:`WrenchCheck`) latches the stop.
        Otherwise the law (or the supervisor's approach / retract loop) advances, with
        adaptation and integrators held while contact is lost or the torque saturates.
        ``contents_checked``: the caller ran the guard's per-message checks already (see
        :meth:`InputGuard.check`).
        """
        m = Measurement(float(t), tuple(float(v) for v in q), tuple(float(v) for v in qd),
                        (float(force[0]), float(force[1])))
        self._t = m.t
        try:
            self.guard.check(m, self.last, contents_checked)
        except RejectedInput as exc:
            self.counters.rejected_inputs += 1
            if self.stop.active:  # the stop goes on with its last torque
                return Command(self.layer.last_command, 'stop', self.stop.reason,
                               f'input refused: {exc}', None, self.contact.in_contact, True,
                               self.supervisor.phase, m.t)
            return self.safe_command(f'input refused: {exc}')
        if self.stop.active:
            return self._stopping(m)
        r_f = normal_coordinate(m.t, m.q, self.geometry)
        danger = self.guard.danger(m, r_f)
        if danger and self.last is None:
            # Nothing before it tells a glitch from a state: refuse it, and keep it to
            # compare the next sample with. A next sample that follows it plausibly (an arm
            # activated where it must not run) latches the stop there.
            suspect, self._suspect = self._suspect, m
            if not self.guard.follows(m, suspect):
                self.counters.rejected_inputs += 1
                return self.safe_command(f'input refused: {danger}')
        self._suspect = None
        if danger:
            return self._start_stop(m, danger)
        ctl, sup = self.controller, self.supervisor
        try:
            raw = self.front.surface_force(m.force_xy, m.q)
            surface, front_state = self.front.filtered(raw)
            f_n = ctl.normal_force(m.t, surface)
            f_n_raw = f_n if surface == raw else ctl.normal_force(m.t, raw)
        except Exception as exc:  # noqa: BLE001
            self.counters.output_faults += 1
            return self.safe_command(f'the force front end failed: {exc}')
        magnitude = math.hypot(raw[0], raw[1])
        ceiling = self.max_contact_force(m.t)
        if magnitude > ceiling:
            return self._start_stop(m, f'|F| = {magnitude:.4g} N exceeds the force ceiling '
                                       f'{ceiling:.4g} N (max_contact_force)')
        # a property of the measurements: counted whatever the law does
        wrong = self.wrench.update(f_n_raw, raw, r_f, m.t)
        if wrong:
            return self._start_stop(m, f'{wrong}: the wrench has the wrong sign or frame '
                                       '(check force_sensor.wrench_sign / wrench_frame)')
        if sup.phase in ('approach', 'retract', 'hold'):
            return self._supervised(m, f_n, front_state)
        if sup.retract_due(m.t):
            sup.start_retract(m.t, m.q, m.qd)
            return self._supervised(m, f_n, front_state, event='retract')
        if self._pending and ctl.state is not None:
            for kind, target in self._pending.items():
                self._apply_reference(kind, target, m.t)
            self._pending = {}
        # inputs missing for longer than the watchdog allows: restart by (57)
        gap = self.last is not None and m.t - self.last.t > \
            (self.layer.timeout_samples + 0.5) * ctl.config.sample_period
        try:
            contact = self.contact.propose(f_n)
        except Exception as exc:  # noqa: BLE001 - any failure here: the safe command
            self.counters.output_faults += 1
            return self.safe_command(f'the law failed: {type(exc).__name__}: {exc}')
        freeze = not contact[0] or f_n >= self.safety.contact_lost_force
        done = self._law_sample(m, surface, freeze, gap or contact[2] == 'regained')
        if isinstance(done, Command):
            return done
        step, tau, clipped = done
        self.contact.accept(contact)
        self._accept(m, front_state)
        if sup.contact_since is None:
            sup.contact_since = m.t
        sup.phase = 'contact' if contact[0] else 'lost'
        event = f'contact {contact[2]}' if contact[2] else ''
        if step.restarted and self.counters.samples > 1:
            self.counters.restarts += 1
            if gap:
                event = event or 'restart after a gap'
        return Command(tau, 'saturated' if clipped else 'ok', '', event, step.diag,
                       contact[0], freeze or clipped, sup.phase, m.t, step.restarted)

    def _start_stop(self, m: Measurement, reason: str) -> Command:
        """Latch the stop for ``reason`` and command its first sample."""
        self.stop.start(reason)
        self.counters.stops += 1
        return self._stopping(m, event=f'stop ({self.safety.safe_reaction}): {reason}')

    def _stopping(self, m: Measurement, event: str = '') -> Command:
        """
        Command a sample of the latched stop, from this (plausible) measurement.

        The stop yields while the measured |F| (whatever its frame) is above the force
        ceiling, and holds again below 0.9 times it (:meth:`StopReaction.command`).
        """
        ceiling = self.max_contact_force(m.t)
        force = math.hypot(*self.front.surface_force(m.force_xy, m.q))  # frame-free
        self._yielding = force > (0.9 if self._yielding else 1.0) * ceiling
        tau = self.stop.command(m.t, m.q, m.qd, self._yielding)
        self.layer.last_command = tau
        self.last = m
        self.counters.samples += 1
        self.counters.stop_samples += 1
        return Command(tau, 'stop', self.stop.reason, event, None, self.contact.in_contact,
                       True, self.supervisor.phase, m.t)

    def _accept(self, m: Measurement, front_state) -> None:
        self.front.commit(front_state)
        if self.front.taring:
            self.front.tare_sample(m.force_xy)
        self.last = m
        self.counters.samples += 1

    def _supervised(self, m: Measurement, f_n: float, front_state, event: str = '') -> Command:
        """Run an approach, retract or hold sample: the supervisor's loop, no law."""
        sup, ctl = self.supervisor, self.controller
        if sup.phase == 'approach':
            run, touched = sup.propose_contact(f_n)
            if touched:  # first contact: the law starts here by (57), the task's time too
                ctl.origin = m.t
                sup.start_contact(m.t)
                self.contact.in_contact, self.contact.run = True, 0
                return self.step_law_after_contact(m, front_state)
        try:
            tau, phase = sup.command(m.t, m.q, m.qd, f_n)
        except Exception as exc:  # noqa: BLE001
            self.counters.output_faults += 1
            return self.safe_command(f'the {sup.phase} loop failed: {exc}')
        fault = self.layer.fault(tau)
        if fault:
            self.counters.output_faults += 1
            return self.safe_command(fault)
        tau, clipped = self.layer.saturate(tau, checked=True)
        if sup.phase == 'approach':
            sup._run = run
        if phase == 'hold' and sup.phase == 'retract':
            event = 'holding off the surface'
        sup.phase = phase
        self._accept(m, front_state)
        return Command(tau, 'saturated' if clipped else 'ok', '', event, None,
                       f_n < self.safety.contact_lost_force, True, sup.phase, m.t)

    def _law_sample(self, m: Measurement, surface: Sequence[float], freeze: bool,
                    restart: bool):
        """
        Compute the law's sample, guard its torque and commit its state.

        Returns (step, tau, clipped), or the safe Command (nothing committed) when the law
        fails or its torque is a fault. A clipped torque was not applied: the estimates and
        integrators keep their values (anti-windup) unless they are frozen already.
        """
        ctl = self.controller
        try:
            step = ctl.compute(m.t, m.q, m.qd, surface, freeze, restart=restart,
                               dt=self.integration_step(m.t))
        except Exception as exc:  # noqa: BLE001 - any failure of the law: the safe command
            self.counters.output_faults += 1
            return self.safe_command(f'the law failed: {type(exc).__name__}: {exc}')
        fault = self.layer.fault(step.tau)
        if fault:
            self.counters.output_faults += 1
            return self.safe_command(fault)
        tau, clipped = self.layer.saturate(step.tau, checked=True)
        ctl.commit(ctl.law.hold(step.start, step.state) if clipped and not freeze
                   else step.state)
        self._vector = step.vector
        return step, tau, clipped

    def step_law_after_contact(self, m: Measurement, front_state) -> Command:
        """Run the first law sample after an approach (its state starts by (57) here)."""
        surface = self.front.filtered(self.front.surface_force(m.force_xy, m.q))[0]
        done = self._law_sample(m, surface, False, self.controller.state is not None)
        if isinstance(done, Command):
            return done
        step, tau, clipped = done
        self._accept(m, front_state)
        return Command(tau, 'saturated' if clipped else 'ok', '', 'contact made: the law '
                       'starts by (57)', step.diag, True, clipped, 'contact', m.t, True)


def largest_desired_force(config: ControllerConfig) -> float:
    """Return the largest |f_nd| [N] of the configured f_nd = offset + amplitude cos(...)."""
    return abs(config.f_nd_offset) + abs(config.f_nd_amplitude)

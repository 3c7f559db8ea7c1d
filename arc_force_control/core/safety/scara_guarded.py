"""
The SCARA on the one safety layer: its sensor interface, live references and live tuning.

Pure logic (no ROS). :class:`GuardedController` is what both the SCARA's controller node and the
offline :func:`~arc_force_control.core.plant.scara_simulate.simulate` run, so a lock-step ROS run
equals the offline one also when a limit binds, a sample is refused or contact is lost.

Every decision of safety is the one layer's, the one the arms run
(:class:`~arc_force_control.core.safety.guard.ArmGuard`: plausibility, the latched stop that
holds, contact, the law's faults, the output stage, the approach and retract), on the SCARA
of :func:`~arc_force_control.core.law.scara_setup.scara_setup` (its closed-form model and the
joint limits of :class:`~arc_force_control.core.config.params.ScaraLimitsConfig`). What is the
SCARA's here is what its sensor and its node give:

* the force front end (:class:`~arc_force_control.core.sensing.ft_sensor.ForceFrontEnd`: the bias
  of a tare, the sensor's frame and sign, the low-pass) turns the measured planar wrench
  into the force on the surface in the base frame; its filter and a running tare advance on
  accepted samples only;
* live references (:meth:`set_reference`): a new f_nd or r_pd, checked
  (:mod:`~arc_force_control.core.law.references`) and taken bumplessly, with the force ceiling
  following the largest |f_nd| the task asks for;
* live tuning (:meth:`reconfigure`): new gains, mode or desired trajectories from the next
  sample, the estimates kept; new safety, task and sensor settings likewise.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from .guard import ArmGuard
from .supervisor import PHASE_CODES
from ..config.params import (ApproachConfig, ControllerConfig, ForceSensorConfig, GeometryConfig,
                             SafetyConfig, ScaraLimitsConfig, TaskConfig)
from ..law.certificate import CertificateSample
from ..law.references import (check_force_target, check_motion_target, ReferenceRefused,
                              setpoint_move)
from ..law.scara_setup import ArcDiagnostics, BASELINE_MODES, flat_diagnostics, scara_setup
from ..law.trajectories import SetpointMove
from ..sensing.ft_sensor import ForceFrontEnd

__all__ = ['GuardedController', 'Command', 'INTERNAL_NAMES', 'SAFETY_FIELDS',
           'internals_values', 'ReferenceRefused', 'largest_desired_force']

#: What the safety layer adds to the law's internals: the command sent [N m], the debounced
#: contact flag, whether the command was saturated, whether adaptation was frozen, the
#: task's phase (:data:`~arc_force_control.core.safety.supervisor.PHASE_CODES`), and the task
#: time [s] (the law's time: from the task's start, whatever the stamps' epoch).
#: Then the online check of Theorem 1 (:mod:`~arc_force_control.core.law.certificate`): the bound
#: B(t) on V, the margin B - V, and 1 while V <= B, 0 when exceeded (NaN: no guarantee).
#: Last, 1 while the stop of :mod:`~arc_force_control.core.safety.stop` is latched.
SAFETY_FIELDS = ('cmd1', 'cmd2', 'contact', 'saturated', 'frozen', 'phase', 'task_time',
                 'V_bound', 'V_margin', 'certificate', 'stop')
#: Every internal of a sample, in the order of :func:`internals_values` (t is the stamp).
INTERNAL_NAMES = tuple(n for n in ArcDiagnostics._fields if n != 't') + SAFETY_FIELDS
_NO_DIAG = (math.nan,) * (len(ArcDiagnostics._fields) - 1)
#: Parameters of the configured desired trajectories: a change retargets the filters.
FORCE_FIELDS = ('f_nd_offset', 'f_nd_amplitude', 'f_nd_frequency')
MOTION_FIELDS = ('r_pd_amplitude', 'r_pd_frequency')


class Command(NamedTuple):
    """
    What the safety layer decided for one sample.

    ``tau`` (2,) [N m]: the torque to send. ``status``: 'ok', 'saturated' (clipped), 'safe'
    (the safe command: ``reason`` says why) or 'stop' (the latched stop: ``reason``).
    ``event``: 'contact lost', 'contact regained', the stop's start, or ''. ``diag``: the
    law's internals, flat (None when the law did not compute). ``contact``, ``frozen``: the
    debounced contact flag; whether adaptation and integrators were held. ``phase``: the
    task's; ``t`` [s]: the sample's task time; ``certificate``: the online check of Theorem 1.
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


def largest_desired_force(config: ControllerConfig) -> float:
    """Return the largest |f_nd| [N] of the configured f_nd = offset + amplitude cos(...)."""
    return abs(config.f_nd_offset) + abs(config.f_nd_amplitude)


def sensing_delay(sensor: ForceSensorConfig) -> float:
    """Return the force front end's lag [s]: its low-pass's 1 / (2 pi f_c) per stage."""
    stages = {'off': 0, 'first_order': 1}.get(sensor.force_filter, 2)
    return stages / (2.0 * math.pi * sensor.force_filter_cutoff) if stages else 0.0


class GuardedController:
    """
    The SCARA's law behind the one safety layer: its measurements in, the torque out.

    ``geometry``, ``config``: the robot and its law; ``safety``: the safety layer's
    parameters; ``sensor``: the force front end; ``task``: the live references' moves;
    ``approach``: the phases around the law; ``limits``: the SCARA's joint limits.
    """

    def __init__(self, geometry: GeometryConfig, config: ControllerConfig,
                 safety: SafetyConfig | None = None, sensor: ForceSensorConfig | None = None,
                 task: TaskConfig | None = None, approach: ApproachConfig | None = None,
                 limits: ScaraLimitsConfig | None = None) -> None:
        self.geometry = geometry
        self.limits_config = limits or ScaraLimitsConfig()
        self.task = task or TaskConfig()
        self._config = config
        sensor = sensor or ForceSensorConfig()
        self.front = ForceFrontEnd(sensor, config.sample_period)
        setup = scara_setup(geometry, config, self.limits_config)
        self.layer_guard = ArmGuard(setup, safety or SafetyConfig(), config.sample_period,
                                    largest_desired_force(config), delta_e=config.delta_e,
                                    approach=approach or ApproachConfig(),
                                    sensing_delay=sensing_delay(sensor),
                                    certificate_window=config.certificate_window,
                                    wrench_parameters='force_sensor.wrench_sign, wrench_frame')
        self._pending = {}       # references waiting for the law to run: kind -> target
        self._retarget = None    # (force, motion) desired trajectories from the next sample
        self._largest = None     # (what it depends on, largest |f_nd|, valid until t)

    # ------------------------------------------------------------------ the layer's parts
    @property
    def config(self) -> ControllerConfig:
        """Return the law's configuration."""
        return self._config

    @property
    def safety(self) -> SafetyConfig:
        """Return the safety layer's parameters."""
        return self.layer_guard.safety

    @property
    def guard(self):
        """Return the plausibility checks; the node runs the per-message ones itself."""
        return self.layer_guard.guard

    @property
    def counters(self):
        """Return what the safety layer has done so far."""
        return self.layer_guard.counters

    @property
    def layer(self):
        """Return the output stage and watchdog."""
        return self.layer_guard.layer

    @property
    def stop(self):
        """Return the latched stop."""
        return self.layer_guard.stop

    @property
    def contact(self):
        """Return the contact monitor."""
        return self.layer_guard.contact

    @property
    def supervisor(self):
        """Return the approach / contact / retract supervisor."""
        return self.layer_guard.supervisor

    @property
    def certificate(self):
        """Return the online check of Theorem 1."""
        return self.layer_guard.certificate

    @property
    def state(self):
        """Return the law's state, None before its first sample."""
        return self.layer_guard.state

    @property
    def last(self):
        """Return the last accepted measurement (None before the first)."""
        return self.layer_guard.last

    @property
    def law(self):
        """Return the law: a :class:`~arc_force_control.core.law.vector_law.VectorLaw`."""
        return self.layer_guard.setup.law

    # ------------------------------------------------------------------ references
    def set_reference(self, kind: str, target: float, t: float) -> str:
        """
        Take a new desired normal force f_nd [N] ('force') or r_pd [m] ('motion') at time t.

        Raises ReferenceRefused (the last valid reference stays). Before the law runs (an
        approach) the target waits for it. Returns what was done.
        """
        g = self.layer_guard
        if kind == 'force':
            check_force_target(target, self._config)
        else:
            check_motion_target(target, t, self.geometry, g.limits,
                                g.setup.gains.max_condition,
                                self.limits_config.singularity_margin)
        if not self._law_runs():
            self._pending[kind] = target
            return f'{kind} reference {target:g} kept until the law runs'
        if not self._apply_reference(kind, target, t):
            return f'{kind} reference {target:g} already followed'
        return f'{kind} reference {target:g} taken'

    def _law_runs(self) -> bool:
        """Whether the law runs on, its state to be kept: not before it, nor at a restart."""
        g = self.layer_guard
        return (g.state is not None and g.supervisor.phase in ('contact', 'lost')
                and not g._restart and g.restart_desired is None)

    def _flush_retarget(self, t: float) -> None:
        """Take the trajectories of a reconfigure (:meth:`reconfigure`) at time t."""
        if self._retarget is not None and self._law_runs():
            g = self.layer_guard
            force, motion = self._retarget
            g.state = g.setup.law.retarget(g.state, t, force,
                                           None if motion is None else {0: motion})
            self._retarget = None

    def _desired(self, kind: str):
        state = self.layer_guard.state
        return (state.force_filter if kind == 'force' else state.motion_filters[0]).desired

    def _apply_reference(self, kind: str, target: float, t: float) -> bool:
        """Start the move to ``target``; False if the reference already goes there."""
        g = self.layer_guard
        self._flush_retarget(t)   # a reconfigure's trajectories first: the move starts there
        desired = self._desired(kind)
        if isinstance(desired, SetpointMove) and desired.target == target:
            return False  # a reference published again (a latched or periodic publisher)
        move = setpoint_move(kind, desired.evaluate(t), target, t, self.task, self._config)
        g.state = (g.setup.law.retarget(g.state, t, force=move) if kind == 'force'
                   else g.setup.law.retarget(g.state, t, motion={0: move}))
        return True

    def max_contact_force(self, t: float = math.inf) -> float:
        """
        Return the force ceiling [N] at task time t, by the layer's rule.

        :meth:`~arc_force_control.core.safety.guard.ArmGuard.ceiling_for` of the largest
        |f_nd| the task asks for now: the configured trajectory, a live
        reference's move from its start to its target until it is done, then its target, and
        a reference waiting for the law.
        """
        return self.layer_guard.ceiling_for(self.largest_force(t))

    def largest_force(self, t: float) -> float:
        """Return the largest |f_nd| [N] the task asks for at task time t (see the ceiling)."""
        state = self.layer_guard.state
        key = (self._pending.get('force'),
               state.force_filter.desired if state is not None else None, self._config)
        cached = self._largest
        # the same objects (a trajectory, the config) as last time: compared by identity,
        # each sample (a config's equality walks all of its fields)
        if cached is not None and t < cached[2] and cached[0][0] == key[0] and all(
                a is b for a, b in zip(cached[0][1:], key[1:])):
            return cached[1]
        values = [abs(key[0])] if key[0] is not None else []
        until = math.inf  # the value holds until a move in it is done
        d = key[1]
        if isinstance(d, SetpointMove):
            end = d.t0 + max(d.duration, d.fade)
            values += [abs(d.target)] if t >= end else [abs(d.start), abs(d.target)]
            if t < end:
                until = min(until, end)
        elif d is not None:
            values.append(largest_desired_force(self._config))
        value = max(values) if values else largest_desired_force(self._config)
        self._largest = (key, value, until)
        return value

    # ------------------------------------------------------------------ live changes
    def reset_faults(self) -> None:
        """Release the latched stop and forget the wrench evidence (a new activation)."""
        self.layer_guard.reset_faults()

    def request_restart(self) -> None:
        """Restart the law by (57) at the next accepted sample (a new activation)."""
        self.layer_guard.request_restart()

    def configure_safety(self, safety: SafetyConfig) -> None:
        """Use new safety parameters from the next sample on (counters and states kept)."""
        self.layer_guard.configure_safety(safety)

    def reconfigure(self, config: ControllerConfig) -> None:
        """
        Use ``config`` from the next sample on, keeping the estimates and the law's state.

        A change of the desired trajectories retargets the filtered trajectories (no jump).
        A change of the filter corner re-initializes them, I_f and z_p by (57) at the next
        sample. A change of ``mode`` keeps the estimates: DRC freezes them where they are, AC
        continues from them unprojected, ARC projects them back into their sets at its next
        adaptation step. A change to or from a baseline law, or between the two, restarts by
        (57).
        """
        old = self._config
        if config.sample_period != old.sample_period:
            raise ValueError('sample_period cannot change while the controller runs')
        g = self.layer_guard
        setup = scara_setup(self.geometry, config, self.limits_config, g.setup.home)
        g.replace_law(setup, config.delta_e)
        self._config = config
        if g.state is None:
            return
        switched = (config.mode in BASELINE_MODES) != (old.mode in BASELINE_MODES) or (
            config.mode != old.mode and config.mode in BASELINE_MODES)
        if switched:  # another law's state: start it by (57), the desired trajectories kept
            g._restart = True
        if config.filter_omega != old.filter_omega:  # new filter dynamics: restart by (57)
            g._restart = True
            g.restart_desired = setup.law.desired(g.origin)
            self._retarget = None   # the restart takes the newest trajectories
        else:   # new desired trajectories: only those whose parameters changed (a live
            # reference in the other is kept), merged with any still waiting
            force, motion = setup.law.desired(g.origin)
            new_force = any(getattr(old, f) != getattr(config, f) for f in FORCE_FIELDS)
            new_motion = any(getattr(old, f) != getattr(config, f) for f in MOTION_FIELDS)
            if new_force or new_motion:
                waiting = self._retarget or (None, None)
                self._retarget = (force if new_force else waiting[0],
                                  motion[0] if new_motion else waiting[1])

    def configure_task(self, task: TaskConfig | None = None,
                       sensor: ForceSensorConfig | None = None,
                       approach: ApproachConfig | None = None) -> None:
        """Use new reference, sensor or approach settings from the next sample on."""
        if task is not None:
            self.task = task
        if sensor is not None:
            self.front.reconfigure(sensor)
        if approach is not None:
            self.supervisor.reconfigure(approach)

    # ------------------------------------------------------------------ one sample
    def safe_command(self, reason: str) -> Command:
        """Return the safe command, for a sample the law cannot compute (nothing advances)."""
        return self._command(self.layer_guard.safe_command(reason), math.nan)

    def refuse(self, reason: str, t: float, q=None, qd=None) -> Command:
        """
        Answer a sample its caller refused (a message that did not pass), as the layer does.

        Counted: ``refusal_stop_samples`` in a row latch the stop, which goes on from ``q``,
        ``qd`` (the sample's valid joint state, if it had one).
        """
        return self._command(self.layer_guard.refuse(reason, t, q, qd), t)

    def step_joints(self, t: float, q: Sequence[float], qd: Sequence[float],
                    reason: str) -> Command:
        """Return the command of a sample with joint states but no wrench: the stop, on them."""
        return self._command(self.layer_guard.step_joints(t, q, qd, reason), t)

    def blind(self, t: float, reason: str) -> Command:
        """Return the command of a period without inputs: the stop latches, no feedback."""
        return self._command(self.layer_guard.blind(t, reason), t)

    def step(self, t: float, q: Sequence[float], qd: Sequence[float],
             force: Sequence[float], contents_checked: bool = False) -> Command:
        """
        Return the command for the sample at task time t [s] (q [rad], qd [rad/s]).

        ``force`` [N]: the wrench's planar force as measured; the front end turns it into
        the base-frame force on the surface. ``contents_checked``: the caller ran the guard's
        per-message checks already (the layer runs them again: they change no state).
        """
        g = self.layer_guard
        reading = (float(force[0]), float(force[1]), 0.0)
        try:
            raw = self.front.surface_force(force, q)
            surface, front_state = self.front.filtered(raw)
        except Exception as exc:  # noqa: BLE001 - the sample cannot be computed
            g.counters.output_faults += 1
            return self._command(g.refuse(f'the force front end failed: {exc}', t, q, qd), t)
        g.set_largest_force(self.largest_force(t))   # the ceiling and relief follow the task
        if self._law_runs():   # a restart first: what waits is taken at the sample after it
            self._flush_retarget(t)
            if self._pending:
                for kind, target in self._pending.items():
                    self._apply_reference(kind, target, t)
                self._pending = {}
        refused = g.counters.rejected_inputs
        cmd = g.certify(g.step(t, q, qd, (surface[0], surface[1], 0.0), reading,
                               None if surface == raw else (raw[0], raw[1], 0.0)))
        if g.counters.rejected_inputs == refused:   # an accepted sample
            self.front.commit(front_state)
            if self.front.taring:
                self.front.tare_sample(force)
        return self._command(cmd, t)

    def _command(self, cmd, t: float) -> Command:
        """Return the layer's command ``cmd`` as the SCARA's (its internals flat)."""
        tau = cmd.tau.tolist()
        diag = flat_diagnostics(cmd.diag) if cmd.diag is not None else None
        return Command((tau[0], tau[1]), cmd.status, cmd.reason, cmd.event, diag, cmd.contact,
                       cmd.frozen, cmd.phase, t, cmd.restarted, cmd.certificate)

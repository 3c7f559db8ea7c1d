"""
The controller: the law a mode names, driven sample by sample from the robot's sensors.

:func:`make_law` picks the law of ``config.mode`` (:class:`~.arc.ArcLaw` for ARC, DRC and
AC; :class:`~.baselines.BaselineLaw` for the hybrid and admittance baselines), and
:class:`ArcController` holds its state: it starts the law by (57) at the first sample,
switches law on a change of mode, and takes new desired trajectories bumplessly. Both laws'
modules stand below this one, so neither imports the other's factory.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from .arc import ArcDiagnostics, ArcLaw, ArcState
from .baselines import BASELINE_MODES, BaselineLaw
from .params import ControllerConfig, GeometryConfig
from .surface import normal_force, SurfaceAngle

__all__ = ['make_law', 'ArcController', 'LawStep']


def make_law(geometry: GeometryConfig, config: ControllerConfig) -> ArcLaw:
    """Return the law of ``config.mode``: ArcLaw for arc / drc / ac, else a BaselineLaw."""
    return (BaselineLaw if config.mode in BASELINE_MODES else ArcLaw)(geometry, config)


class ArcController:
    """
    Stateful wrapper of :class:`ArcLaw` around the sensor interface of the robot.

    Takes what a robot's sensors give: joint positions and velocities, and the base-frame
    force the end effector exerts on the surface. Initializes itself by (57) at the first
    sample. The ROS controller node and the offline simulation both drive this class.
    """

    #: Parameters whose change re-initializes the filtered trajectories by (57).
    RESTART_FIELDS = ('r_pd_amplitude', 'r_pd_frequency', 'f_nd_offset', 'f_nd_amplitude',
                      'f_nd_frequency', 'filter_omega')

    def __init__(self, geometry: GeometryConfig, config: ControllerConfig) -> None:
        self.law = make_law(geometry, config)
        self.state: ArcState | None = None
        self._restart = False
        self.origin = 0.0          # when the task began: the desired trajectories start there
        self._desired = None       # desired trajectories (force, motion) for the next restart
        self._retarget = None      # desired trajectories to follow from the next sample

    def reconfigure(self, config: ControllerConfig) -> None:
        """
        Use ``config`` from the next sample on, keeping the estimates and the law's state.

        A change of the desired trajectories retargets the filtered trajectories
        (:meth:`set_desired`): no jump. A change of the filter corner re-initializes
        them, I_f and z_p by (57) at the next sample. A change of ``mode`` keeps the
        estimates: DRC freezes them where they are, AC continues from them unprojected, ARC
        projects them back into their sets at its next adaptation step. A change to or from
        a baseline law (:mod:`~arc_force_control.core.baselines`) restarts by (57).
        """
        old = self.law.config
        if config.sample_period != old.sample_period:
            raise ValueError('sample_period cannot change while the controller runs')
        self.law = make_law(self.law.geometry, config)
        if self.state is None:
            return
        switched = (config.mode in BASELINE_MODES) != (old.mode in BASELINE_MODES) or (
            config.mode != old.mode and config.mode in BASELINE_MODES)
        if switched:  # another law's state: start it by (57), the desired trajectories kept
            self._restart = True
        if config.filter_omega != old.filter_omega:  # new filter dynamics: restart by (57)
            self._restart = True
            self._desired = self.law.desired(self.origin)
        elif any(getattr(old, f) != getattr(config, f) for f in self.RESTART_FIELDS):
            force, motion = self.law.desired(self.origin)
            self.set_desired(force, motion)

    def set_desired(self, force=None, motion=None) -> None:
        """
        Follow new desired trajectories from the next sample on (a live reference).

        The filtered trajectories take them with x_r and its rate kept, and I_f, z_p kept
        (:meth:`ArcLaw.retarget`), so the change makes no jump.
        """
        if self.state is None:
            return
        pending = self._retarget or (None, None)
        self._retarget = (force or pending[0], motion or pending[1])

    def pending_desired(self, kind: str):
        """Return the desired trajectory ('force' or 'motion') set for the next sample, or None."""
        if self._retarget is None:
            return None
        return self._retarget[0 if kind == 'force' else 1]

    @property
    def config(self) -> ControllerConfig:
        """Return the law's configuration."""
        return self.law.config

    def normal_force(self, t: float, force_xy: Sequence[float]) -> float:
        """f_n from the measured base-frame force: its component on the outer normal n(phi(t))."""
        return normal_force(force_xy, SurfaceAngle.at(t, self.law.geometry).phi)

    def request_restart(self) -> None:
        """Re-initialize by (57) at the next sample (after stale inputs or regained contact)."""
        self._restart = self.state is not None

    def compute(self, t: float, q: Sequence[float], qd: Sequence[float],
                force_xy: Sequence[float], freeze: bool = False, restart: bool = False,
                dt: float | None = None) -> 'LawStep':
        """
        One sample of the law without changing this object: see :class:`LawStep`.

        The law starts from its first state by (57) at the first sample, and restarts by (57)
        (keeping the estimates) when ``restart`` is set or a restart was requested.
        ``freeze`` holds the estimates and integrators this sample. ``dt`` [s]: the time
        since the previous sample, which the states integrate over (see
        :meth:`ArcLaw.step`); a sample that starts or restarts the law integrates over T.
        """
        f_n = self.normal_force(t, force_xy)
        start = self.state
        restarted = start is None or restart or self._restart
        if start is None:
            start = self.law.initial_state(t, q, qd, f_n, self.origin)
        elif restarted:
            start = self.law.restart(start, t, q, qd, f_n, self._desired)
        if self._retarget is not None and not (restarted and self._desired is not None):
            start = self.law.retarget(start, t, *self._retarget)
        tau, state, diag = self.law.step(start, t, q, qd, f_n, freeze,
                                         None if restarted else dt)
        return LawStep(tau, start, state, diag, restarted)

    def commit(self, state: ArcState) -> None:
        """Make ``state`` (from :meth:`compute`) the law's state; a pending restart is done."""
        self.state = state
        self._restart = False
        self._desired = None
        self._retarget = None

    def step(self, t: float, q: Sequence[float], qd: Sequence[float],
             force_xy: Sequence[float], freeze: bool = False
             ) -> tuple[tuple[float, float], ArcDiagnostics]:
        """
        Joint torque [N m] for the sample at t, advancing the law.

        The law's state advances only if the torque is finite; otherwise ValueError is raised
        and the state is as before the call. ``freeze`` holds the estimates and integrators.
        The safety layer (:class:`~arc_force_control.core.safety.GuardedController`) uses
        :meth:`compute` and :meth:`commit` instead.
        """
        step = self.compute(t, q, qd, force_xy, freeze)
        if not (math.isfinite(step.tau[0]) and math.isfinite(step.tau[1])):
            raise ValueError(f'the law gave a non-finite torque {step.tau} at t = {t!r}')
        self.commit(step.state)
        return step.tau, step.diag


class LawStep(NamedTuple):
    """
    One computed sample of the law.

    The torque [N m], the state it started from (after a (57) restart, if any), the state it
    leads to, the internals, and whether it restarted.
    """

    tau: tuple
    start: ArcState
    state: ArcState
    diag: ArcDiagnostics
    restarted: bool

"""
The task around the law: approach the surface, press and track, retract and hold.

Phases (:data:`PHASES`):

* ``approach``: the tool starts off the surface; a task-space velocity loop moves it along
  the outer normal towards the surface at a bounded speed, holding r_p. First contact is
  f_n <= ``approach_contact_force`` for ``approach_debounce_samples`` samples; then the ARC
  law starts by (57) from the measured state, and the task's time (its desired trajectories)
  begins at that sample.
* ``contact``: the ARC law; ``lost`` while the safety layer's debounced contact flag says
  contact is lost (the law keeps running, adaptation frozen).
* ``retract`` (on request, or ``task_duration`` after first contact): a velocity loop moves
  the tool out along the normal at ``retract_speed`` until the force is released (f_n above
  ``approach_contact_force``: the pressed tool sits inside the compliant surface by
  |f_n| / k_e), then on to ``retract_gap`` beyond that point; ``hold`` keeps it there with a
  task-space spring and damper.

The approach speed is limited by the first-contact force it would cause on the stiffest
surface the law allows, k_max = 1 / theta_min. A mass m (the task-space inertia along the
normal) reaching a spring of stiffness k at speed v rebounds with a peak force v sqrt(k m);
until the contact is detected (debounce + 1 samples, T_d) the velocity loop keeps pushing,
adding k v T_d at most. So F_peak <= v (k T_d + sqrt(k m)), and the speed used is

    v = min(approach_speed, max_impact_force / (k_max T_d + sqrt(k_max m)))

with m from the largest parameters (beta_max) at the current pose.
"""

from __future__ import annotations

from math import sqrt
from typing import Sequence

from .params import ControllerConfig, GeometryConfig, TaskConfig
from .surface import task_map
from .task_space import task_model

__all__ = ['PHASES', 'PHASE_CODES', 'TaskSupervisor', 'impact_limited_speed']

PHASES = ('approach', 'contact', 'lost', 'retract', 'hold')
#: The numbers the phases have on /arc_controller/internals (``phase``).
PHASE_CODES = {p: float(i) for i, p in enumerate(PHASES)}


def impact_limited_speed(task: TaskConfig, k_max: float, mass: float,
                         sample_period: float) -> float:
    """Return the approach speed [m/s]: the configured one, or less for max_impact_force."""
    t_detect = (task.approach_debounce_samples + 1) * sample_period
    return min(task.approach_speed,
               task.max_impact_force / (k_max * t_detect + sqrt(k_max * mass)))


class TaskSupervisor:
    """
    The phase of the task and the commands of the phases without the law.

    Parameters
    ----------
    geometry : GeometryConfig
    task : TaskConfig
    law : ControllerConfig
        For theta_min (the stiffest surface) and beta_max (the largest inertia).

    """

    def __init__(self, geometry: GeometryConfig, task: TaskConfig,
                 law: ControllerConfig) -> None:
        self.geometry = geometry
        self.task = task
        self.law = law
        self.phase = 'approach' if task.start_phase == 'approach' else 'contact'
        self.contact_since: float | None = None
        self.retract_requested = False
        self._run = 0
        self._hold = None        # (r_f, r_p) to reach and hold
        self._r_p_hold = None    # r_p held during the approach

    def reconfigure(self, task: TaskConfig, law: ControllerConfig) -> None:
        """Use new settings from the next sample on; the phase is kept."""
        self.task, self.law = task, law

    # ------------------------------------------------------------------ phase changes
    def start_contact(self, t: float) -> None:
        """Hand over to the law at time t (first contact, or the start in contact)."""
        self.phase = 'contact'
        self.contact_since = t
        self._run = 0

    def propose_contact(self, f_n: float) -> tuple[int, bool]:
        """Approach: the debounce count after f_n [N], and whether first contact is made."""
        run = self._run + 1 if f_n <= self.task.approach_contact_force else 0
        return run, run >= self.task.approach_debounce_samples

    def retract_due(self, t: float) -> bool:
        """Whether the law's phase should end now (requested, or task_duration reached)."""
        d = self.task.task_duration
        return self.retract_requested or (
            d > 0.0 and self.contact_since is not None and t - self.contact_since >= d)

    def start_retract(self, t: float, q: Sequence[float], qd: Sequence[float]) -> None:
        """Leave the surface from where the tool is now (the target once it is released)."""
        self.phase = 'retract'
        self._hold = None
        self._r_p_hold = task_map(t, q, qd, self.geometry, full=False).r[1]

    # ------------------------------------------------------------------ commands
    def approach_speed(self, t: float, q: Sequence[float], qd: Sequence[float]) -> float:
        """Return the speed of this sample's approach [m/s] (see the module docstring)."""
        task = task_map(t, q, qd, self.geometry)
        mass = task_model(task, q, qd).M_r(self.law.beta_max)[0][0]
        return impact_limited_speed(self.task, 1.0 / self.law.theta_min, mass,
                                    self.law.sample_period)

    def command(self, t: float, q: Sequence[float], qd: Sequence[float], f_n: float = 0.0
                ) -> tuple[tuple[float, float], str]:
        """
        Joint torque [N m] of an approach, retract or hold sample, and the next phase.

        u_r = [-d1 (rdot_f - v_f) (- k (r_f - r_f*) when holding), -k (r_p - r_p*) -
        d2 rdot_p], tau = J^T u_r; v_f is -approach speed (towards the surface: f_n =
        k_e (r_f - Phi_e) < 0 needs a smaller r_f), or the retract speed limited towards the
        target.
        """
        tk = self.task
        task = task_map(t, q, qd, self.geometry, full=False)
        (r_f, r_p), (rd_f, rd_p) = task.r, task.rdot
        d1, d2 = tk.approach_damping
        k = tk.approach_stiffness
        phase = self.phase
        if phase == 'approach':
            if self._r_p_hold is None:
                self._r_p_hold = r_p
            u1 = -d1 * (rd_f + self.approach_speed(t, q, qd))
            target_p = self._r_p_hold
        elif self._hold is None:  # retracting, still pressed: out at the retract speed
            u1 = -d1 * (rd_f - tk.retract_speed)
            target_p = self._r_p_hold
            if f_n > tk.approach_contact_force:  # released: the gap counts from here
                self._hold = (r_f + tk.retract_gap, target_p)
        else:
            target_f, target_p = self._hold
            err = target_f - r_f
            if phase == 'retract':
                v = max(-tk.retract_speed, min(tk.retract_speed, k / d1 * err))
                u1 = -d1 * (rd_f - v)
                if abs(err) < 5e-4 and abs(rd_f) < 0.1 * tk.retract_speed:
                    phase = 'hold'
            else:
                u1 = k * err - d1 * rd_f
        u2 = -k * (r_p - target_p) - d2 * rd_p
        (j11, j12), (j21, j22) = task.J
        return (j11 * u1 + j21 * u2, j12 * u1 + j22 * u2), phase

"""
Configuration as data: frozen dataclasses, one per section, with one schema.

Every field carries a :class:`Spec` in its metadata (description, unit, allowed range, array
length, choices). The same schema validates values loaded from YAML, will drive the ROS
parameter descriptors of the nodes, and documents the files in ``config/``.

Sections
--------
GeometryConfig
    Known geometry shared by the controller and the plant: link lengths, surface axis, and the
    surface rotation phi(t) of Eq. (68). Loaded from ``robot.yaml``, one section per node.
PlantConfig
    The true plant of Section IV (robot parameters, stiffness, friction, surface motion,
    disturbance) and the integration settings. Node ``arc_sim``.
ControllerConfig
    Every gain, bound, rate and initial estimate of the ARC law of Section III, with Section IV's
    values as defaults. Node ``arc_controller``.

The YAML files use the ROS 2 parameter file format, each node's section keyed by its name in
any namespace (:func:`node_key`), so that a user's file read after them wins whatever its
keys (:func:`read_params_files` has rcl's rule)::

    /**/arc_controller:      # applies to the node named arc_controller, in any namespace
      ros__parameters: {...}

"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
import functools
import math
from pathlib import Path
import re
from typing import Any, Iterable, Mapping

import yaml

__all__ = [
    'ConfigError', 'Spec', 'GeometryConfig', 'PlantConfig', 'ControllerConfig',
    'ControllerNodeConfig', 'SafetyConfig', 'ScaraLimitsConfig', 'ApproachConfig',
    'ScaraSimConfig', 'SimNodeConfig', 'TIMINGS',
    'SAFE_COMMANDS',
    'SAFE_REACTIONS', 'MODES',
    'PAPER_MODES',
    'ForceSensorConfig', 'TaskConfig', 'SensorConfig', 'WRENCH_FRAMES', 'WRENCH_SIGNS',
    'FORCE_FILTERS', 'START_PHASES',
    'CONTROLLER_NODE', 'SIM_NODE', 'TRUTH_TOPIC',
    'config_dir', 'read_params_files', 'ParamRule', 'node_key', 'load_node_config',
    'NODE_SECTIONS',
    'load_controller_config', 'load_plant_config', 'specs', 'to_params',
]

CONTROLLER_NODE = 'arc_controller'
SIM_NODE = 'arc_sim'
#: The sim's truth (the plant's exact joints, contact force, tool tip and surface), by name.
TRUTH_TOPIC = f'/{SIM_NODE}/truth'
#: The laws of Section IV (the paper's study) and the classic baselines beside them.
PAPER_MODES = ('arc', 'drc', 'ac')
MODES = PAPER_MODES + ('hybrid', 'admittance')
VELOCITY_SOURCES = ('measured', 'differentiated')


class ConfigError(ValueError):
    """A configuration value is missing, malformed, out of range or inconsistent."""


@dataclass(frozen=True)
class Spec:
    """
    Schema of one parameter.

    Attributes
    ----------
    description : str
        What the parameter is, with the paper's symbol and equation where it has one.
    unit : str
        SI unit, empty when dimensionless.
    lo, hi : float or None
        Allowed closed range of every element; ``lo_open`` / ``hi_open`` make it open.
    length : int or None
        For arrays, the required number of elements.
    choices : tuple of str or None
        For strings, the allowed values.

    """

    description: str
    unit: str = ''
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    length: int | None = None
    choices: tuple[str, ...] | None = None

    def range_text(self) -> str:
        """Human-readable allowed range, e.g. ``(0, inf)``."""
        if self.choices is not None:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        lo = '-inf' if self.lo is None else repr(self.lo)
        hi = 'inf' if self.hi is None else repr(self.hi)
        left = '(' if (self.lo is None or self.lo_open) else '['
        right = ')' if (self.hi is None or self.hi_open) else ']'
        return f'{left}{lo}, {hi}{right}'


def _p(default: Any, description: str, unit: str = '', *, lo: float | None = None,
       hi: float | None = None, lo_open: bool = False, hi_open: bool = False,
       length: int | None = None, choices: tuple[str, ...] | None = None) -> Any:
    spec = Spec(description, unit, lo, hi, lo_open, hi_open, length, choices)
    return field(default=default, metadata={'spec': spec})


def _positive(default: Any, description: str, unit: str = '', **kw: Any) -> Any:
    return _p(default, description, unit, lo=0.0, lo_open=True, **kw)


def specs(cls: type) -> dict[str, Spec]:
    """Return the schema of a config dataclass: field name -> :class:`Spec`."""
    return {f.name: f.metadata['spec'] for f in dataclasses.fields(cls)}


def _coerce(section: str, name: str, spec: Spec, default: Any, value: Any) -> Any:
    """Convert a YAML / ROS value to the field's type, or raise ConfigError with the reason."""
    where = f'{section}.{name}'
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f'{where} = {value!r}: must be true or false')
        return value
    if isinstance(default, int) and not isinstance(default, bool):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f'{where} = {value!r}: must be an integer')
        return int(_number(where, spec, value))
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f'{where} = {value!r}: must be a string')
        if spec.choices is not None and value not in spec.choices:
            raise ConfigError(f'{where} = {value!r}: must be {spec.range_text()}')
        return value
    if isinstance(default, tuple):
        if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
            raise ConfigError(f'{where} = {value!r}: must be an array of {spec.length} numbers')
        items = list(value)
        if spec.length is not None and len(items) != spec.length:
            raise ConfigError(
                f'{where} = {items!r}: must have {spec.length} elements, not {len(items)}')
        if default and isinstance(default[0], str):
            if not all(isinstance(v, str) and v for v in items) or len(set(items)) != len(items):
                raise ConfigError(f'{where} = {items!r}: must be distinct non-empty strings')
            return tuple(items)
        return tuple(_number(where + f'[{i}]', spec, v) for i, v in enumerate(items))
    return _number(where, spec, value)


def _number(where: str, spec: Spec, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{where} = {value!r}: must be a number')
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f'{where} = {value!r}: must be finite')
    if spec.lo is not None and (x < spec.lo or (spec.lo_open and x == spec.lo)):
        raise ConfigError(f'{where} = {value!r}: out of range {spec.range_text()}')
    if spec.hi is not None and (x > spec.hi or (spec.hi_open and x == spec.hi)):
        raise ConfigError(f'{where} = {value!r}: out of range {spec.range_text()}')
    return x


def coerce_param(cls: type, name: str, value: Any) -> Any:
    """
    Return ``value`` as the section ``cls`` takes its field ``name`` (ROS-friendly: lists).

    The field's type and range, as the section's own validation; ConfigError with the reason.
    A ROS parameter keeps the type it was declared with, so 2500 for a double becomes 2500.0.
    """
    f = next(f for f in dataclasses.fields(cls) if f.name == name)
    value = _coerce(cls.SECTION, name, f.metadata['spec'], f.default, value)
    return list(value) if isinstance(value, tuple) else value


class _Section:
    """Mixin: construction from a parameter mapping, validation, and export."""

    SECTION = ''

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            value = _coerce(self.SECTION, f.name, f.metadata['spec'], f.default,
                            getattr(self, f.name))
            object.__setattr__(self, f.name, value)
        self._check()

    def _check(self) -> None:
        """Cross-field checks; overridden by sections that have them."""

    def _require(self, ok: bool, message: str) -> None:
        if not ok:
            raise ConfigError(f'{self.SECTION}: {message}')

    @classmethod
    def from_params(cls, params: Mapping[str, Any], *, ignore: Iterable[str] = ()):
        """Build from a flat mapping; a key that is not a field (nor in ``ignore``) is an error."""
        names = {f.name for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(set(params) - names - set(ignore))
        if unknown:
            raise ConfigError(f'{cls.SECTION}: unknown parameter(s) {", ".join(unknown)}')
        return cls(**{k: v for k, v in params.items() if k in names})

    def replace(self, **changes: Any):
        """Return a validated copy with ``changes`` applied; raises ConfigError, self unchanged."""
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]


@dataclass(frozen=True)
class GeometryConfig(_Section):
    """
    Known geometry: SCARA links, surface rotation axis, and phi(t) of Eq. (68).

    phi(t) = phi_mean - phi_amplitude cos(phi_rate t)  (Section IV: 3 pi/8, pi/8, pi/2).
    """

    SECTION = 'geometry'
    l1: float = _positive(0.36, 'length of link 1, l1 (Section IV)', 'm')
    l2: float = _positive(0.24, 'length of link 2, l2 (Section IV)', 'm')
    d: float = _p(0.35, 'x of the surface rotation axis (Z-axis of Fig. 1) in the base frame',
                  'm', lo=-2.0, hi=2.0)
    phi_mean: float = _p(3 * math.pi / 8, 'mean surface angle of Eq. (68)', 'rad',
                         lo=-math.pi, hi=math.pi)
    phi_amplitude: float = _p(math.pi / 8, 'amplitude of the surface angle of Eq. (68)', 'rad',
                              lo=0.0, hi=math.pi)
    phi_rate: float = _p(math.pi / 2, 'angular frequency of the surface angle of Eq. (68)',
                         'rad/s', lo=0.0, hi=100.0)


@dataclass(frozen=True)
class PlantConfig(_Section):
    """The true SCARA-plus-surface plant of Section IV and its integration."""

    SECTION = 'plant'
    scenario: str = _p('s1', 'name of the scenario these values describe')
    beta: tuple = _p((5.1023, 0.7502, 1.03685),
                     'true robot parameters beta = [p1, p2, p3] (10 kg payload)', 'kg m^2',
                     lo=0.0, lo_open=True, length=3)
    k_e: float = _positive(4000.0, 'true surface stiffness K_e of Eq. (3)', 'N/m')
    mu: float = _p(0.3, 'true surface friction coefficient mu of Eq. (70)', lo=0.0, hi=2.0)
    phi_e_amplitude: float = _p(0.0025, 'amplitude of the surface rest position Phi_e(t)', 'm',
                                lo=0.0, hi=0.1)
    w_e: float = _p(0.0, 'angular frequency w_e of Phi_e(t) = a cos(w_e t) (S1: 0, S2: 6 pi)',
                    'rad/s', lo=0.0, hi=1000.0)
    disturbance_amplitude: float = _p(
        0.0, 'amplitude of the task-space disturbance (-1)^round(t) [a, a] in Eq. (4)', 'N',
        lo=0.0, hi=1000.0)
    disturbance_start: float = _p(0.0, 'the disturbance acts from this time on (a burst)', 's',
                                  lo=0.0, hi=1e6)
    initial_r_p: float = _p(0.0, 'initial position along the surface r_p(0)', 'm',
                            lo=-0.5, hi=0.5)
    initial_f_n: float = _p(-5.0, 'initial (preload) normal force f_n(0), negative = pushing',
                            'N', lo=-1000.0, hi=0.0, hi_open=True)
    initial_gap: float = _p(0.0, 'start this far off the surface, not pressing (0: start '
                            'with the preload initial_f_n)', 'm', lo=0.0, hi=0.2)
    sample_period: float = _p(0.002, 'control sample period; torque held over it', 's',
                              lo=1e-5, hi=0.1)
    plant_step: float = _p(0.002, 'RK4 step of the plant integration (divides sample_period)',
                           's', lo=1e-6, hi=0.1)

    def _check(self) -> None:
        n = self.sample_period / self.plant_step
        self._require(abs(n - round(n)) < 1e-9 * max(1.0, n),
                      f'sample_period = {self.sample_period!r} must be an integer multiple of '
                      f'plant_step = {self.plant_step!r}')

    @property
    def substeps(self) -> int:
        """Plant steps per control sample."""
        return int(round(self.sample_period / self.plant_step))


@dataclass(frozen=True)
class ControllerConfig(_Section):
    """Gains, bounds, rates and initial estimates of the ARC law (Sections III and IV)."""

    SECTION = 'controller'
    mode: str = _p('arc', 'control law: arc (adaptive robust), drc (estimates frozen), '
                   'ac (adaptive, no robust terms, no projection); baselines: hybrid '
                   '(PI force / PD motion), admittance (mass-damper force loop)',
                   choices=MODES)
    sample_period: float = _p(0.002, 'sample period Delta T of the law', 's', lo=1e-5, hi=0.1)
    # Desired trajectories (Section IV) and their filters.
    r_pd_amplitude: float = _p(0.14, 'r_pd(t) = a (1 - cos(2 pi f t)): amplitude a', 'm',
                               lo=0.0, hi=1.0)
    r_pd_frequency: float = _p(1.0, 'r_pd(t) frequency f', 'Hz', lo=0.0, hi=20.0)
    f_nd_offset: float = _p(-40.0, 'f_nd(t) = f0 + a cos(2 pi f t): offset f0', 'N',
                            lo=-1000.0, hi=0.0, hi_open=True)
    f_nd_amplitude: float = _p(20.0, 'f_nd(t) amplitude a', 'N', lo=0.0, hi=1000.0)
    f_nd_frequency: float = _p(1.0, 'f_nd(t) frequency f', 'Hz', lo=0.0, hi=20.0)
    filter_omega: float = _positive(10.0, 'corner frequency of the critically damped filters '
                                    'creating r_pr and f_nr', 'rad/s')
    # Force loop, Eqs. (15)-(22).
    d1: float = _positive(10.0, 'integral weight D_1 in xi_f = e_f + D_1 I_f (16)', '1/s')
    d2: float = _positive(0.01, 'force feedback gain D_2 of u_fa (21)', 'm/(N s)')
    w_f: float = _positive(0.5, 'weight w_f of V_f (19)')
    eps_f: float = _positive(16.7, 'force robust term accuracy epsilon_f (22)', 'N/s')
    h_f_eps0: float = _positive(1.0, 'eps0 in h_f = theta_tilde_max sqrt(eps^2 + eps0^2) + '
                                'delta_e (56)', 'N/s')
    delta_e: float = _p(0.05, 'bound delta_e >= |dPhi_e/dt| (9)', 'm/s', lo=0.0)
    # Motion loop, Eqs. (28)-(36).
    a_p: float = _p(0.0, 'compensator A_p (29)', '1/s', lo=-1e4, hi=1e4)
    b_p: float = _p(1.0, 'compensator B_p (29)', '', lo=-1e4, hi=1e4)
    c_p: float = _p(100.0, 'compensator C_p (29)', '1/s^2', lo=-1e6, hi=1e6)
    d_p: float = _p(20.0, 'compensator D_p (29)', '1/s', lo=-1e6, hi=1e6)
    q_xi_p: float = _positive(5000.0, 'Q_xi_p = q I of the Lyapunov equation (33)')
    # Backstepping, Eqs. (44)-(45) and Remark 2.
    k_z: tuple = _positive((200.0, 400.0), 'K_z = diag(k_z) of (44)', 'N s/m', length=2)
    k_rs: tuple = _p((600.0, 600.0), 'K_rs = diag(k_rs) of u_rs inside its boundary layer',
                     'N s/m', lo=0.0, length=2)
    phi_z: float = _positive(1500.0, 'phi_z: boundary layer thickness is phi_z / (h_z + 1)')
    disturbance_bound: float = _p(45.0, 'assumed bound of the disturbance |f~| in h_z (55)',
                                  'N', lo=0.0)
    certificate_window: float = _positive(0.1, 'the online check of Theorem 1: the window '
                                          'over which the dissipation inequality (53) is '
                                          'integrated', 's', hi=10.0)
    max_condition: float = _p(500.0, 'largest 1-norm condition number of J_r the law runs '
                              'at: beyond, the posture is refused as near a singularity and '
                              'the safety layer stops the arm (about q2 = 0.014 rad; '
                              'Section IV stays below 13)',
                              lo=1.0, hi=1e12)
    # Adaptation rates (58), (61).
    gamma_theta: float = _p(1e-5, 'adaptation rate Gamma_theta = sigma_theta of (61)',
                            lo=0.0)
    gamma_beta: tuple = _p((4.0, 0.2, 0.2), 'Gamma_beta = diag(gamma_beta) of (58)',
                           lo=0.0, length=3)
    gamma_mu: float = _p(0.8, 'adaptation rate Gamma_mu of (58)', lo=0.0)
    gamma_vartheta: tuple = _p((2e7, 2e6, 2e6), 'Gamma_vartheta = diag(gamma_vartheta) (58)',
                               lo=0.0, length=3)
    # Parameter sets Omega (Section IV) and the continuous projection (60).
    theta_min: float = _positive(0.0002, 'lower bound of theta = K_f = 1/K_e', 'm/N')
    theta_max: float = _positive(0.004, 'upper bound of theta = K_f', 'm/N')
    theta_n: float = _positive(0.0021, 'centre theta_n of the continuous projection (60)', 'm/N')
    w_theta: float = _positive(1 / 0.0019, 'weight W_theta of the continuous projection (60)',
                               'N/m')
    eps_theta: float = _positive(0.05, "epsilon_theta' of the continuous projection (60)")
    beta_min: tuple = _positive((1.0, 0.05, 0.05), 'lower bounds of beta', 'kg m^2', length=3)
    beta_max: tuple = _positive((6.0, 0.8, 1.2), 'upper bounds of beta', 'kg m^2', length=3)
    mu_min: float = _p(0.0, 'lower bound of mu', lo=0.0)
    mu_max: float = _p(0.4, 'upper bound of mu', lo=0.0)
    vartheta_min: tuple = _positive((250.0, 12.5, 12.5), 'lower bounds of vartheta = K_e beta',
                                    length=3)
    vartheta_max: tuple = _positive((30000.0, 4000.0, 6000.0),
                                    'upper bounds of vartheta = K_e beta', length=3)
    # Initial estimates (Section IV).
    theta_hat0: float = _positive(1 / 500.0, 'initial estimate of K_f (1 / k_e_hat(0) = 1/500)',
                                  'm/N')
    beta_hat0: tuple = _positive((1.8, 0.1, 0.1), 'initial estimate of beta', 'kg m^2',
                                 length=3)
    mu_hat0: float = _p(0.0, 'initial estimate of mu', lo=0.0)
    vartheta_hat0: tuple = _positive((900.0, 50.0, 50.0), 'initial estimate of vartheta',
                                     length=3)
    # Classic baselines (the law's hybrid and admittance modes, core/law/vector_law.py), on the
    # nominal model (the initial estimates); tuned by `arc-force-control tune`, docs/tuning.md.
    motion_kp: float = _positive(2046.66, 'hybrid: PD motion loop, position gain', '1/s^2')
    motion_kd: float = _positive(90.48, 'hybrid: PD motion loop, velocity gain', '1/s')
    hybrid_force_kp: float = _p(10.38, 'hybrid: proportional gain on the force error', lo=0.0)
    hybrid_force_ki: float = _p(442.0, 'hybrid: integral gain on the force error', '1/s',
                                lo=0.0)
    hybrid_normal_damping: float = _p(525.5, 'hybrid: damping of the normal velocity', '1/s',
                                      lo=0.0)
    admittance_kp: float = _positive(132714.0, 'admittance: PD loop tracking its reference and '
                                     'r_pr, position gain', '1/s^2')
    admittance_kd: float = _positive(728.6, 'admittance: PD loop, velocity gain', '1/s')
    admittance_mass: float = _positive(1.665, 'admittance: virtual mass', 'kg')
    admittance_damping: float = _positive(127.7, 'admittance: virtual damping', 'N s/m')
    admittance_stiffness: float = _p(0.0, 'admittance: virtual stiffness about the start '
                                     '(0: the force error is integrated away)', 'N/m', lo=0.0)

    def _check(self) -> None:
        r = self._require
        r(self.theta_min < self.theta_max,
          f'theta_min = {self.theta_min!r} must be < theta_max = {self.theta_max!r}')
        r(self.mu_min < self.mu_max,
          f'mu_min = {self.mu_min!r} must be < mu_max = {self.mu_max!r}')
        for name in ('beta', 'vartheta'):
            lo, hi = getattr(self, name + '_min'), getattr(self, name + '_max')
            for i, (a, b) in enumerate(zip(lo, hi)):
                r(a < b, f'{name}_min[{i}] = {a!r} must be < {name}_max[{i}] = {b!r}')
        # Omega_theta must lie inside Omega_theta' = {|W (theta - theta_n)| <= 1} (Remark 3).
        for bound in (self.theta_min, self.theta_max):
            r(self.w_theta * abs(bound - self.theta_n) <= 1.0 + 1e-9,
              f'[theta_min, theta_max] = [{self.theta_min!r}, {self.theta_max!r}] must lie in '
              f"Omega_theta' = theta_n +- 1/w_theta = {self.theta_n!r} +- "
              f'{1.0 / self.w_theta!r}')
        r(self.theta_n - (1 + self.eps_theta) / self.w_theta > 0.0,
          "Omega_theta'' must contain only positive compliances: theta_n - (1 + eps_theta) / "
          f'w_theta = {self.theta_n - (1 + self.eps_theta) / self.w_theta!r} <= 0')
        # Initial estimates inside their sets (61): theta_hat(0) in Omega_theta.
        r(self.theta_min <= self.theta_hat0 <= self.theta_max,
          f'theta_hat0 = {self.theta_hat0!r} must lie in [theta_min, theta_max] = '
          f'[{self.theta_min!r}, {self.theta_max!r}]')
        r(self.mu_min <= self.mu_hat0 <= self.mu_max,
          f'mu_hat0 = {self.mu_hat0!r} must lie in [mu_min, mu_max] = '
          f'[{self.mu_min!r}, {self.mu_max!r}]')
        for name in ('beta', 'vartheta'):
            lo, hi = getattr(self, name + '_min'), getattr(self, name + '_max')
            for i, x in enumerate(getattr(self, name + '_hat0')):
                r(lo[i] <= x <= hi[i], f'{name}_hat0[{i}] = {x!r} must lie in '
                  f'[{name}_min[{i}], {name}_max[{i}]] = [{lo[i]!r}, {hi[i]!r}]')
        # The compensator (29) must make A_xi_p of (32) Hurwitz for (33) to have a solution.
        tr = self.a_p - self.d_p
        det = -self.a_p * self.d_p + self.b_p * self.c_p
        r(tr < 0.0 and det > 0.0,
          f'A_xi_p = [[a_p, b_p], [-c_p, -d_p]] must be Hurwitz (trace {tr!r} < 0, '
          f'det {det!r} > 0)')

    @property
    def theta_tilde_max(self) -> float:
        """Largest |theta_hat - theta|, theta_hat in Omega_theta'' (62-i), theta in Omega_theta."""
        outer = (1.0 + self.eps_theta) / self.w_theta
        return max(self.theta_n + outer - self.theta_min, self.theta_max - (self.theta_n - outer))


TIMINGS = ('lock_step', 'realtime')


#: ~/internals on every N-th sample by default: a monitor's 50 Hz at the 500 Hz sample.
#: Each message costs the lock-step loop measurably: bench_ros.py prints by how much.
INTERNALS_EVERY = 10
INTERNALS_EVERY_HELP = ('publish ~/internals on every N-th sample (the first included; 1: '
                        'every sample, which an exact analysis of a recording needs, and '
                        'reproduce sets); the command never waits for it')


@dataclass(frozen=True)
class ControllerNodeConfig(_Section):
    """ROS side of the controller node ``arc_controller``: wiring and timing."""

    SECTION = 'controller_node'
    joints: tuple = _p(('joint1', 'joint2'), 'joint names; the effort command is in this order',
                       length=2)
    timing: str = _p('lock_step', 'lock_step: compute when a joint state and a wrench with '
                     'the same stamp arrive; realtime: a timer at sample_period on the latest '
                     'inputs', choices=TIMINGS)
    autostart: bool = _p(True, 'configure and activate the managed node at start-up (set '
                         'false on a real arm and drive the lifecycle services instead)')
    realtime_priority: int = _p(50, 'real time: SCHED_FIFO priority of the process (0: '
                                'ordinary scheduling); refused without the right, with a '
                                'warning', lo=0, hi=99)
    cpu_affinity: int = _p(-1, 'the CPU the whole process (its middleware threads too) runs '
                           "on, as ros2_control's cpu_affinity; -1: wherever the scheduler "
                           'puts it. A CPU this machine lacks gets a warning, no pinning',
                           lo=-1, hi=4095)
    input_qos: str = _p('reliable', 'reliability of the joint state and wrench subscriptions: '
                        'reliable (matches reliable publishers only) or best_effort (matches '
                        'both, e.g. a sensor-data publisher)', choices=('reliable',
                                                                        'best_effort'))
    pair_tolerance: float = _p(1e-4, 'a joint state and a wrench whose stamps differ by at '
                               'most this make one sample (clocks a few microseconds apart)',
                               's', lo=0.0, hi=0.1)
    hardware_id: str = _p('scara', 'hardware_id of the /diagnostics status')
    internals_every: int = _p(INTERNALS_EVERY, INTERNALS_EVERY_HELP, lo=1, hi=1_000_000)
    max_stamp_lead: float = _positive(1.0, 'a stamp further than this ahead of the last '
                                      'sample computed is a clock jump; in real time also one '
                                      'further ahead than the wall time since that sample '
                                      'arrived plus input_timeout_samples periods', 's')
    clock_jump_samples: int = _p(5, 'a clock jump is taken as a new timeline once this many '
                                 'consecutive samples are on it (the first jumped one '
                                 'counted); the ones before are refused and the old timeline '
                                 'is still answered', lo=1, hi=10000)


@dataclass(frozen=True)
class ScaraLimitsConfig(_Section):
    """
    The SCARA's joint limits: what an arm's URDF gives in its ``<limit>`` tags.

    The safety layer (:class:`SafetyConfig`) reads them as it reads an arm's; the defaults
    leave Section IV untouched (its largest values: |q_dot| 5.3 rad/s, torques 182 / 36 N m,
    q2 >= 0.50 rad).
    """

    SECTION = 'scara_limits'
    torque_limits: tuple = _positive((300.0, 100.0), 'largest |joint torque| sent; larger '
                                     'commands are saturated and counted', 'N m', length=2)
    joint_position_min: tuple = _p((-2.8, -2.8), 'smallest joint positions', 'rad',
                                   lo=-10.0, hi=10.0, length=2)
    joint_position_max: tuple = _p((2.8, 2.8), 'largest joint positions', 'rad', lo=-10.0,
                                   hi=10.0, length=2)
    max_joint_velocity: tuple = _positive((10.0, 10.0), 'joint velocity limits: a joint '
                                          'faster than this (times velocity_limit_scale) '
                                          'latches the stop', 'rad/s', length=2)
    singularity_margin: float = _p(0.05, 'the elbow singularity: q2 within this of 0 or +-pi '
                                   '(det J = l1 l2 sin q2) latches the stop in every phase, '
                                   'and a motion reference there is refused', 'rad', lo=0.0,
                                   hi=1.5)

    def _check(self) -> None:
        for i, (lo, hi) in enumerate(zip(self.joint_position_min, self.joint_position_max)):
            self._require(lo < hi, f'joint_position_min[{i}] = {lo!r} must be < '
                                   f'joint_position_max[{i}] = {hi!r}')


SAFE_COMMANDS = ('zero', 'hold')
#: What a latched stop commands (:mod:`arc_force_control.core.safety.stop`).
SAFE_REACTIONS = ('hold', 'brake', 'zero')


@dataclass(frozen=True)
class SafetyConfig(_Section):
    """
    The safety layer of every robot, with its limits from the robot's description.

    The limits (positions, velocities, efforts) are the URDF's on an arm and
    :class:`ScaraLimitsConfig` on the SCARA. Its parts
    (:mod:`~arc_force_control.core.safety.guard`): the output stage (torque limits = the
    robot's effort limits times ``torque_limit_scale``; a torque beyond
    ``torque_fault_factor`` times its limit, or a non-finite one, is a fault that latches
    the stop); the plausibility guards (a jump the dynamics cannot make is refused for that
    sample, ``safe_command`` goes out, a run of them latches the stop); the latched stop on
    a state that must not go on (a joint at or heading to its limit, faster than its
    velocity limit times ``velocity_limit_scale``, |F| above the force ceiling, the
    tool too far from the plane, a posture the law refuses as singular, a wrench of the
    wrong sign or frame, a frozen sensor), its servo and its relief; the blind fallback
    without joint states; the end of an activation; contact with the SCARA's hysteresis
    and debounce.
    """

    SECTION = 'safety'
    torque_limit_scale: float = _p(1.0, "torque limits = this times the robot's effort limits",
                                   lo=0.01, hi=1.0)
    torque_fault_factor: float = _p(3.0, 'a torque beyond this many times its limit is a fault',
                                    lo=1.0, hi=100.0)
    safe_command: str = _p('hold', 'command of a refused sample (a glitch, at most '
                           'refusal_stop_samples in a row before the stop latches): hold (the '
                           'last one sent; an arm in contact must not drop) or zero',
                           choices=('hold', 'zero'))
    contact_lost_force: float = _p(0.0, 'f_n at or above this means no contact', 'N',
                                   lo=-1000.0, hi=1000.0)
    contact_force: float = _p(-0.5, 'f_n at or below this means contact', 'N', lo=-1000.0,
                              hi=1000.0)
    contact_debounce_samples: int = _p(3, 'consecutive samples that change the contact state',
                                       lo=1, hi=10000)
    safe_reaction: str = _p('hold', 'the latched stop: hold (a joint servo, with the gravity '
                            'torque of the current estimates, on a reference that decelerates '
                            'to rest at stop_deceleration and stays there, whatever pushes), '
                            'brake (joint damping and the gravity torque) or zero (no torque: '
                            'the arm falls unless its brakes engage)',
                            choices=('hold', 'brake', 'zero'))
    stop_relief_force: float = _p(0.0, 'the stop relieves a clamp: while the tool presses on '
                                  'the surface harder than this, its reference moves out '
                                  'along the normal (0: the largest |f_nd| of the task)', 'N',
                                  lo=0.0, hi=1e5)
    stop_relief_speed: float = _positive(0.01, "the relief's speed out along the normal", 'm/s')
    stop_yields: bool = _p(False, 'the stop gives way (joint damping alone) while |F| is above '
                           'the force ceiling, and holds again below 0.9 times it: for a '
                           "surface that moves into the stopped robot (Section IV's rotating "
                           'line, true in its file); off on an arm, whose wrist sensor reads a '
                           'push on the tool as contact force: yielding would hand the arm to '
                           'whoever pushes')
    stop_relief_travel: float = _p(0.01, "the relief's travel at most, in all", 'm', lo=0.0,
                                   hi=0.5)
    blind_hold: float = _p(0.05, 'without joint states (none for input_timeout_samples, or '
                           'refused once the stop latched) no feedback is possible: the '
                           'gravity torque of the last accepted posture is sent this long, '
                           'then zero torque, for the drive to hold the arm (its brakes, or its '
                           'own gravity compensation)', 's', lo=0.0, hi=10.0)
    end_reaction: str = _p('stop_then_zero', 'what deactivation, a lifecycle error and exit '
                           'send: stop_then_zero (the stop for end_hold on the joint states '
                           'that still come, then zero torque: for a drive whose brakes or '
                           'own gravity compensation take over, or a next controller that '
                           'holds), stop_then_gravity (the stop, then the gravity torque of '
                           'the posture reached as the last command: a forward command '
                           'controller keeps it, open loop, until another controller takes '
                           'over) or zero (zero torque at once, the ros2_control convention: '
                           'only where the drive holds the arm itself)',
                           choices=('stop_then_zero', 'stop_then_gravity', 'zero'))
    end_hold: float = _p(0.3, 'how long the stop runs at deactivation, error and exit before '
                         'the end command of end_reaction', 's', lo=0.0, hi=10.0)
    frozen_wrench_samples: int = _p(25, 'a frozen F/T sensor: this many samples in a row '
                                    'whose force reading (as the sensor reports it, before '
                                    'the tare and the rotation) did not change by more than '
                                    'frozen_force_tolerance, while the tool moved farther than '
                                    'frozen_travel, latch the stop (core/safety/frozen.py); '
                                    '0: off',
                                    lo=0, hi=100000)
    frozen_force_tolerance: float = _p(0.0, 'a force reading that changed by at most this on '
                                       'every axis counts as unchanged (0: only an identical '
                                       "one; a live sensor's noise changes every reading)", 'N',
                                       lo=0.0, hi=100.0)
    frozen_zero_exempt: bool = _p(False, 'a force reading of exactly zero on every axis is '
                                  'not counted as frozen: only for a simulated exact sensor '
                                  'at the tool tip, which reads that in free air (a real '
                                  "sensor's noise never does; a dead one often does)")
    frozen_travel: float = _p(0.0005, 'a frozen force reading counts once the tool has moved '
                              'this far since it stopped changing (in contact the force must '
                              'then change)', 'm', lo=0.0, hi=1.0)
    frozen_joint_samples: int = _p(25, 'a frozen joint state: this many samples in a row with '
                                   'every position and velocity identical, while a velocity '
                                   'reads nonzero or the task moves the tool, latch the stop; '
                                   '0: off', lo=0, hi=100000)
    stop_bandwidth: float = _positive(100.0, "hold: the stop's joint servo, K = w^2 M-, "
                                      "D = 2 w M- with M- the lightest arm's inertia "
                                      'matrix at the posture it stops at, critically damped '
                                      'there; w lowered where the sampled servo with '
                                      'stop_delay_samples of delay needs it '
                                      '(core/safety/guard.py)', 'rad/s')
    stop_delay_samples: int = _p(2, "the stop's servo is made stable with this many samples "
                                 'of delay between a joint state and the torque it commands '
                                 "(a driver's cycle, a topic's; core/safety/guard.py)", lo=0,
                                 hi=10)
    stop_deceleration: float = _positive(40.0, "deceleration of the stop's reference (pi "
                                         'rad/s to rest in 79 ms), less on a joint whose '
                                         'torque cannot give it with half its margin over '
                                         'gravity and the heaviest payload '
                                         '(core/safety/guard.py); a joint whose stopping point '
                                         'lies past its limit is stopped now', 'rad/s^2')
    refusal_stop_samples: int = _p(25, 'this many consecutive refused samples latch the stop '
                                   "(50 ms at 500 Hz: the SCARA watchdog's timeout); the "
                                   'safe command holds until then', lo=1, hi=100000)
    stop_margin: float = _p(0.05, 'the stop aims to end this far inside each joint '
                            'limit, and starts when a joint would otherwise stop closer', 'rad',
                            lo=0.0, hi=1.0)
    velocity_limit_scale: float = _p(1.0, 'a joint faster than this times its velocity '
                                     'limit latches the stop', lo=0.01, hi=10.0)
    acceleration_factor: float = _positive(2.0, 'a velocity jump between consecutive samples '
                                           'is refused beyond this times the acceleration '
                                           'the effort limits and max_force at the tool '
                                           "give the joint through the lightest arm's M^-1 "
                                           '(the start posture)')
    jump_tolerance_position: float = _p(0.01, 'allowance added to each position jump bound '
                                        '(encoder noise)', 'rad', lo=0.0, hi=10.0)
    jump_tolerance_velocity: float = _p(0.5, 'allowance added to each velocity jump bound',
                                        'rad/s', lo=0.0, hi=1000.0)
    max_force: float = _positive(1000.0, "the sensor's range: a larger |F| that did not jump "
                                 'there latches the stop', 'N')
    max_force_rate: float = _positive(1e5, 'largest |dF/dt| between consecutive samples',
                                      'N/s')
    jump_tolerance_force: float = _p(10.0, 'allowance added to the force jump bound (sensor '
                                     'noise)', 'N', lo=0.0, hi=1e5)
    max_contact_force: float = _p(0.0, '|F| above this latches the stop. 0: 2 x the largest '
                                  '|f_nd| of the task (on the SCARA the task as it is now, '
                                  'its live references included), at least that plus 2 x '
                                  'max_impact_force, at most max_force', 'N', lo=0.0, hi=1e6)
    max_surface_distance: float = _positive(0.1, "the tool farther than this from the law's "
                                            'plane (|r_f|) latches the stop', 'm')
    wrong_sign_force: float = _positive(4.0, 'allowance of the wrong-sign / wrong-frame tests '
                                        '(core/safety/wrench_check.py): evidence per sample '
                                        'beyond it accumulates', 'N')
    wrong_sign_evidence: float = _positive(50.0, 'accumulated evidence that latches the stop: '
                                           'a pull, a force outside the friction cone, or a '
                                           'force that falls as the tool moves into the '
                                           'surface', 'N')
    friction_cone_ratio: float = _positive(1.0, 'largest |f_t| / |f_n| the surface can exert '
                                           '(above any friction coefficient the law allows)')
    input_timeout_samples: int = _p(25, 'real time: sample periods without a new joint state '
                                    'and wrench after which the watchdog latches the stop '
                                    "(without joint states: blind_hold's fallback); joint "
                                    'states without a wrench that pairs for as long latch '
                                    'it too', lo=1, hi=100000)
    max_integration_samples: float = _p(5.0, 'the law integrates I_f, z_p, its estimates and '
                                        'the admittance over the time since the last '
                                        'accepted sample, at most this many sample periods',
                                        lo=1.0, hi=1000.0)
    max_stamp_skew: float = _positive(0.0025, 'real time: a joint state and a wrench whose '
                                      'stamps differ by at most this make one sample', 's')

    def _check(self) -> None:
        self._require(self.contact_force < self.contact_lost_force,
                      f'contact_force = {self.contact_force!r} must be below '
                      f'contact_lost_force = {self.contact_lost_force!r} (the hysteresis)')
        self._require(self.refusal_stop_samples <= self.input_timeout_samples,
                      f'refusal_stop_samples = {self.refusal_stop_samples!r} must be at most '
                      f'input_timeout_samples = {self.input_timeout_samples!r}: a torque held '
                      'for refused samples must not outlive the input timeout')


@dataclass(frozen=True)
class SimNodeConfig(_Section):
    """
    The sim node of every robot: its clock, duration, the waits and the plant's truth.

    What the robot's plant adds is its own section (:class:`ScaraSimConfig`, the arm's
    :class:`~arc_force_control.core.config.urdf_params.ArmSimConfig`).
    """

    SECTION = 'sim_node'
    timing: str = _p('lock_step', "lock_step: wait for the controller's reply to each sample; "
                     'realtime: advance with the wall clock', choices=TIMINGS)
    realtime_priority: int = _p(50, 'real time: SCHED_FIFO priority of the process (0: '
                                'ordinary scheduling); refused without the right, with a '
                                'warning', lo=0, hi=99)
    cpu_affinity: int = _p(-1, 'the CPU the whole process (its middleware threads too) runs '
                           'on; -1: wherever the scheduler puts it. A CPU this machine lacks '
                           'gets a warning, no pinning', lo=-1, hi=4095)
    duration: float = _p(10.0, 'simulated time of the run; the node exits at its end', 's',
                         lo=0.0, hi=1e6)
    reply_timeout: float = _positive(2.0, 'lock-step: longest wait for a command before the '
                                     'run ends with an error', 's')
    start_timeout: float = _positive(30.0, 'lock-step: longest wait for the controller to '
                                     'answer the first sample', 's')
    stamp_epoch: float = _p(0.0, 'added to every stamp: 1.7e9 stamps like wall time, as a '
                            "real driver's are (the controller's law counts from its first "
                            'sample)', 's', lo=0.0, hi=4e9)
    retransmit_after: float = _positive(0.2, 'lock-step: publish a sample again when its '
                                        'reply has not come after this long', 's')
    command_timeout: float = _positive(0.05, 'real time: a command older than this is no '
                                       'longer applied (zero torque instead)', 's')
    min_subscribers: int = _p(1, 'subscribers /joint_states and /ft_sensor/wrench must have '
                              'before the run starts (2 with a recorder)', lo=1, hi=100)
    clock_subscribers: int = _p(0, 'subscribers /clock must have before the run starts',
                                lo=0, hi=100)
    publish_truth: bool = _p(True, "publish the plant's truth on ~/truth each sample (joints, "
                             'contact force, tool tip, surface rest position), to score a run '
                             'by it; a real arm has none')
    truth_subscribers: int = _p(0, 'subscribers ~/truth must have before the run starts (the '
                                'recorder of arc-force-control reproduce: a sample published '
                                'before its reader is matched never reaches it)', lo=0, hi=100)


@dataclass(frozen=True)
class ScaraSimConfig(_Section):
    """The SCARA sim's ports: the joint names it publishes and its wrench's frame."""

    SECTION = 'scara_sim'
    joints: tuple = _p(('joint1', 'joint2'), 'joint names published in /joint_states',
                       length=2)
    frame_id: str = _p('base_link', 'frame of the wrench: the robot base frame')


WRENCH_FRAMES = ('base', 'sensor')
WRENCH_SIGNS = ('on_surface', 'on_sensor')
FORCE_FILTERS = ('off', 'first_order', 'second_order')


@dataclass(frozen=True)
class ForceSensorConfig(_Section):
    """
    How the controller reads its force/torque sensor (:mod:`~.sensing.ft_sensor`).

    The wrench comes in the base frame (this package's sim) or in the sensor's own frame, as
    ros2_control's force_torque_sensor_broadcaster publishes it. The sensor is fixed on link
    2 (the last link of the planar arm), its axes turned by ``sensor_angle`` from the link's
    (x along the link): its orientation in the base frame is q1 + q2 + sensor_angle. Its
    offset along the link does not enter: forces map between frames by the rotation alone
    (the offset would matter for the torque about z, which the law does not use).
    """

    SECTION = 'force_sensor'
    wrench_frame: str = _p('base', 'frame of the measured wrench: base (the robot base) or '
                           'sensor (the sensor on link 2)', choices=WRENCH_FRAMES)
    wrench_frame_id: str = _p('base_link', 'the frame_id a wrench must carry; another is '
                              'refused')
    sensor_angle: float = _p(0.0, 'sensor frame: angle of its x axis from link 2', 'rad',
                             lo=-math.pi, hi=math.pi)
    wrench_sign: str = _p('on_surface', 'what the wrench is: on_surface (the force the tool '
                          'exerts on the surface) or on_sensor (the force on the sensor, '
                          "force_torque_sensor_broadcaster's convention: its negative)",
                          choices=WRENCH_SIGNS)
    tare_samples: int = _p(100, 'samples averaged by the tare service to zero the bias',
                           lo=1, hi=100000)
    force_filter: str = _p('off', 'low-pass on the measured force: off, first_order, or '
                           'second_order (two first-order stages, critically damped)',
                           choices=FORCE_FILTERS)
    force_filter_cutoff: float = _positive(30.0, 'corner frequency of the force low-pass',
                                           'Hz')


START_PHASES = ('contact', 'approach')


@dataclass(frozen=True)
class ApproachConfig(_Section):
    """
    The phases around the law on every robot: approach, retract, hold.

    See :mod:`arc_force_control.core.safety.supervisor`.
    """

    SECTION = 'approach'
    start_phase: str = _p('contact', 'contact: the tool starts pressing and the law runs from '
                          'the first sample; approach: it starts off the surface and moves in '
                          'first', choices=START_PHASES)
    approach_speed: float = _positive(0.01, 'largest approach speed along the normal '
                                      '(less where max_impact_force needs it)', 'm/s')
    max_impact_force: float = _positive(10.0, 'the first-contact peak force the approach '
                                        'speed is limited for, on the stiffest surface the '
                                        'law allows (1 / theta_min), the threshold included',
                                        'N')
    approach_contact_force: float = _p(-1.0, 'first contact: the mean of f_n less its tare '
                                       'over approach_average_samples at or below this (or '
                                       "below the noise's threshold, if that is lower)", 'N',
                                       lo=-100.0, hi=0.0, hi_open=True)
    approach_debounce_samples: int = _p(2, 'samples in a row that make first contact', lo=1,
                                        hi=1000)
    approach_average_samples: int = _p(8, 'first contact judges the mean of this many '
                                       'samples of f_n less its tare', lo=1, hi=1000)
    approach_tare_samples: int = _p(100, 'the tare: the mean f_n of this many samples with '
                                    'the tool held still, their spread the noise', lo=2,
                                    hi=100000)
    approach_noise_factor: float = _p(5.0, 'the threshold is at least this many times the '
                                      "spread of the detector's mean over the tare", lo=0.0,
                                      hi=100.0)
    approach_still_travel: float = _positive(1e-4, 'the tool is still for the tare when it '
                                             'moved less than this along the normal over '
                                             'the tare samples', 'm', hi=0.1)
    approach_max_travel: float = _p(0.02, 'the approach moving the tool this far in along '
                                    'the normal from where it started, without contact, '
                                    'latches the stop: a dead sensor, or no surface where it '
                                    'should be (start it a few mm above the surface)', 'm',
                                    lo=0.0, hi=0.5)
    approach_ramp: float = _p(0.2, 'the approach speed rises from 0 over this long (a '
                              'minimum-jerk ramp; the threshold is widened by the m a it '
                              'allows meanwhile)', 's', lo=0.0, hi=10.0)
    approach_gain: float = _positive(10.0, 'k of the loop: the position rows (and the hold) '
                                     'move back at k times their error', '1/s')
    approach_settle: float = _p(0.3, 'the approach first holds the tool at least this long '
                                '(and until it is still), the integral taking up what the '
                                'model lacks, before it moves in', 's', lo=0.0, hi=10.0)
    max_rate: float = _positive(0.05, 'largest rate the loop corrects a held row with (m/s '
                                'along the plane, rad/s turning)', 'm/s, rad/s')
    handoff_fade: float = _p(0.5, "at first contact what the loop applies beyond the law's "
                             'model fades out over this long into the law (0: dropped at '
                             'once)', 's', lo=0.0, hi=10.0)
    approach_bandwidth: float = _positive(100.0, 'omega_a of the loop: its damping K = '
                                          '(omega_a / omega_z) K_z, its integral gain '
                                          'omega_a / 4 (critically damped)', 'rad/s')
    retract_speed: float = _positive(0.01, 'speed out along the normal', 'm/s')
    retract_gap: float = _p(0.01, 'the retract holds this far beyond where the force was '
                            'released', 'm', lo=0.0, hi=0.5)
    task_duration: float = _p(0.0, 'retract this long after first contact (0: only on '
                              '~/retract)', 's', lo=0.0)

    def _check(self) -> None:
        self._require(self.approach_tare_samples > self.approach_average_samples,
                      f'approach_tare_samples = {self.approach_tare_samples} must exceed '
                      f'approach_average_samples = {self.approach_average_samples}: the '
                      "noise is the spread of the detector's means over the tare")


@dataclass(frozen=True)
class TaskConfig(_Section):
    """
    The SCARA's live references from topics (:mod:`arc_force_control.core.law.references`).

    The approach, contact and retract around the law are :class:`ApproachConfig`'s.
    """

    SECTION = 'task'
    reference_force_step: float = _p(5.0, 'a force reference change up to this goes straight '
                                     'to the filter; larger ones are ramped', 'N', lo=0.0)
    reference_force_rate: float = _positive(40.0, 'rate of a ramped force reference change',
                                            'N/s')
    reference_motion_step: float = _p(0.005, 'a motion reference change up to this goes '
                                      'straight to the filter; larger ones are ramped', 'm',
                                      lo=0.0)
    reference_motion_speed: float = _positive(0.05, 'speed of a ramped motion reference '
                                              'change', 'm/s')


@dataclass(frozen=True)
class SensorConfig(_Section):
    """
    What the sim's sensors report and when its command acts.

    The force sensor (:class:`~arc_force_control.core.sensing.ft_sensor.SensorModel`), the joint
    encoders (:class:`~arc_force_control.core.sensing.encoders.EncoderModel`) and a command delay.
    Defaults: exact, undelayed measurements, the base-frame force on the surface of Section IV.
    """

    SECTION = 'sensor'
    sensor_frame: str = _p('base', 'frame the wrench is published in: base or sensor (on '
                           'link 2, turned by sensor_angle)', choices=WRENCH_FRAMES)
    sensor_angle: float = _p(0.0, 'sensor frame: angle of its x axis from link 2', 'rad',
                             lo=-math.pi, hi=math.pi)
    sensor_sign: str = _p('on_surface', 'on_surface: the force the tool exerts on the '
                          'surface; on_sensor: the force on the sensor (its negative)',
                          choices=WRENCH_SIGNS)
    force_bias: tuple = _p((0.0, 0.0), 'bias added to the force, in the published frame', 'N',
                           lo=-1000.0, hi=1000.0, length=2)
    force_noise: float = _p(0.0, 'standard deviation of white noise on each force component',
                            'N', lo=0.0, hi=1000.0)
    seed: int = _p(0, 'seed of the sensor noise: a noisy run is reproducible', lo=0,
                   hi=2**31 - 1)
    force_bandwidth: float = _p(0.0, 'first-order bandwidth of the force sensor (0: ideal)',
                                'Hz', lo=0.0, hi=1e5)
    force_quantization: float = _p(0.0, 'resolution of each published force component (0: '
                                   'none)', 'N', lo=0.0, hi=100.0)
    force_delay_samples: int = _p(0, 'the wrench reports the force of this many whole '
                                  'samples ago', lo=0, hi=100)
    joint_quantization: float = _p(0.0, 'encoder resolution of the published positions (0: '
                                   'none)', 'rad', lo=0.0, hi=0.1)
    velocity_source: str = _p('measured', 'measured: the true joint velocity; '
                              'differentiated: the backward difference of the published '
                              'positions, low-passed (as many drivers do)',
                              choices=VELOCITY_SOURCES)
    velocity_cutoff: float = _positive(200.0, 'first-order low-pass of the differentiated '
                                       'velocity', 'Hz', hi=1e5)
    command_delay_samples: int = _p(0, 'lock-step: the plant applies the command of this many '
                                    'samples before (0 or 1)', lo=0, hi=1)


def config_dir() -> Path:
    """Folder of the package's YAML files: the source tree's, else the installed share/."""
    here = Path(__file__).resolve().parents[3] / 'config'
    if (here / 'controller.yaml').is_file():
        return here
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory('arc_force_control')) / 'config'
    except Exception:  # noqa: BLE001 - ament index absent or package not indexed
        import sys
        return Path(sys.prefix) / 'share' / 'arc_force_control' / 'config'


def node_key(node_name: str) -> str:
    """
    Return the key the package's parameter files give ``node_name``'s section: ``/**/<name>``.

    The node's name in any namespace. Each package file keys a node's values under this one
    key and no other, so a user's section given after the package's files, whatever its key,
    either is this key (its values update the package's in place) or first appears after it
    (and is applied after it): either way its values win (:func:`read_params_files`).
    """
    return '/**/' + node_name


@dataclass(frozen=True)
class ParamRule:
    """
    ``-p name:=value`` on the command line, as rcl takes it: a section keyed ``/**``.

    ``-p node:name:=value`` is a section keyed ``node``. It stands among the
    ``--params-file`` entries of :func:`read_params_files` where it stands on the command line.
    """

    values: Mapping[str, Any]
    node: str = '/**'


def read_params_files(entries: Iterable[str | Path | ParamRule | Mapping[str, Any]],
                      node_name: str, namespace: str = '/') -> dict[str, Any]:
    """
    Return the parameters a node gets from parameter files and ``-p`` rules, as rclpy gives them.

    rcl's rule (measured with rclpy 7, Jazzy's, against live nodes: test/test_user_setup.py):

    1. rcl keeps one table of sections across the whole command line, by key: the node name
       a section is keyed by (``/**``, ``arc_controller``, ``/**/arc_controller``, ...; a
       nested ``ns: {name: ...}`` is ``ns/name``; ``arc_controller`` and ``/arc_controller``
       are two keys). A key takes its place in the table where it first appears, in any
       ``--params-file`` or ``-p`` rule (:class:`ParamRule`); a later section with the same
       key updates that key's values in place, and the key keeps its place.
    2. The node takes, in the table's order, every section whose key matches its fully
       qualified name (a leading ``/`` added, ``/**`` standing for any number of namespace
       tokens, ``/*`` for one): a later section's values win. ``arc_controller`` matches
       ``/arc_controller`` only, not ``/arm1/arc_controller``; ``/**/arc_controller`` both.

    So ``[a.yaml: /** x=1, b.yaml: arc_controller x=2]`` gives 2 and ``[b, a]`` 1. ``entries``
    are files (``--params-file``), :class:`ParamRule` (``-p``) and dicts: a dict is a section
    of its own where it stands (values a caller lays over everything before it). Nested
    parameters come back flattened to dotted names, as rcl names them, and values typed as
    rcl types them (``1e3`` a double, ``1_000`` a string: :func:`_rcl_scalar`). What rcl refuses is
    refused, with the reason (a YAML alias, a malformed node name, ``ros__parameters`` beside
    other keys, a parameter without a value); so is a section without ``ros__parameters``,
    which rcl would ignore.
    """
    table: dict[Any, dict[str, Any]] = {}
    for entry in entries:
        if isinstance(entry, ParamRule):
            _check_node_name('-p', entry.node)
            table.setdefault(entry.node, {}).update(_flat('-p', entry.values))
        elif isinstance(entry, Mapping):
            table[object()] = _flat('a dict', entry)   # a key of its own: matches, comes last
        else:
            path = Path(entry)
            try:
                sections = _file_sections(path, path.stat().st_mtime_ns)
            except OSError as exc:
                raise ConfigError(f'{path}: cannot read parameter file: {exc}') from exc
            for key, params in sections:
                table.setdefault(key, {}).update(params)
    fqn = namespace.rstrip('/') + '/' + node_name
    merged: dict[str, Any] = {}
    for key, params in table.items():
        if not isinstance(key, str) or _key_pattern(key).fullmatch(fqn):
            merged.update(params)
    return copy.deepcopy(merged)


def _flat(where: str, values: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Flatten nested parameters to dotted names (``a: {b: 1}`` is ``a.b``), as rcl does."""
    out: dict[str, Any] = {}
    for name, value in values.items():
        if isinstance(value, Mapping):
            out.update(_flat(where, value, f'{prefix}{name}.'))
        elif value is None:
            raise ConfigError(f'{where}: parameter {prefix}{name} has no value')
        else:
            out[f'{prefix}{name}'] = value
    return out


@functools.lru_cache(maxsize=256)
def _key_pattern(key: str):
    """Return rclpy's pattern of a key: each ``/*`` one token, so ``/**`` any number of them."""
    name = key if key.startswith('/') else '/' + key
    return re.compile(name.replace('/*', r'(/\w+)'), re.ASCII)


def _check_node_name(where: str, key: str) -> None:
    """Refuse a section's key that rcl refuses, with rcl's reason."""
    if '//' in key:
        raise ConfigError(f'{where}: node name {key!r} contains a repeated forward slash')
    for token in (key[1:] if key.startswith('/') else key).split('/'):
        if token in ('*', '**'):
            continue
        if not token:
            reason = 'must not be empty'
        elif token[0].isdigit():
            reason = 'must not start with a number'
        elif not re.fullmatch('[A-Za-z0-9_]+', token):
            reason = "must not contain characters other than alphanumerics or '_'"
        else:
            continue
        raise ConfigError(f'{where}: node name {key!r}: {token!r} {reason} (rcl refuses it)')


@functools.lru_cache(maxsize=64)
def _file_sections(path: Path, mtime_ns: int) -> tuple[tuple[str, dict[str, Any]], ...]:
    """
    Return a file's sections in document order as (key, flat parameters), read once a version.

    Parsed as rcl parses it: a key repeated in the file is two sections (their values
    merged by :func:`read_params_files`), not the last one alone as a YAML mapping would
    have it. Sweeps load the files for every case: cached per file version.
    """
    try:
        text = path.read_text()
        if any(isinstance(event, yaml.AliasEvent) for event in yaml.parse(text, yaml.SafeLoader)):
            raise ConfigError(f'{path}: a YAML alias (*name): rcl refuses them ("Will not '
                              'support aliasing"); write the values out')
        root = yaml.compose(text, yaml.SafeLoader)
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'{path}: cannot read parameter file: {exc}') from exc
    if root is None:
        return ()
    if not isinstance(root, yaml.MappingNode):
        raise ConfigError(f'{path}: a parameter file must map node names to sections')
    sections: list[tuple[str, dict[str, Any]]] = []

    def walk(node, key: str) -> None:
        if not isinstance(node, yaml.MappingNode) or (key and not node.value):
            raise ConfigError(f'{path}: section {key!r} has no ros__parameters mapping')
        names = [str(k.value) for k, _ in node.value]
        if 'ros__parameters' not in names:
            for (_, value), name in zip(node.value, names):
                walk(value, f'{key}/{name}' if key else name)
            return
        if len(names) > 1:
            raise ConfigError(f'{path}: section {key!r} has ros__parameters beside other keys '
                              f'({", ".join(n for n in names if n != "ros__parameters")}): '
                              'rcl refuses that')
        params = node.value[0][1]
        if not key:
            raise ConfigError(f'{path}: ros__parameters with no node name before it')
        if not isinstance(params, yaml.MappingNode):
            raise ConfigError(f'{path}: section {key!r} has no ros__parameters mapping')
        _check_node_name(str(path), key)
        sections.append((key, _flat_node(f'{path}: section {key!r}', params)))

    walk(root, '')
    return tuple(sections)


def _flat_node(where: str, node, prefix: str = '',
               out: dict[str, Any] | None = None) -> dict[str, Any]:
    """Return a parameters mapping's values by dotted name; a name given twice: its last."""
    out = {} if out is None else out
    for name, value in node.value:
        dotted = f'{prefix}{name.value}'
        if isinstance(value, yaml.MappingNode):
            _flat_node(where, value, dotted + '.', out)
        elif isinstance(value, yaml.SequenceNode):
            items = [_rcl_scalar(f'{where}: parameter {dotted}', item) for item in value.value]
            if len({type(v) for v in items}) > 1:
                raise ConfigError(f'{where}: parameter {dotted}: a sequence of mixed types '
                                  f'{items!r} (rcl refuses it)')
            out[dotted] = items
        else:
            out[dotted] = _rcl_scalar(f'{where}: parameter {dotted}', value)
    return out


_TRUE = frozenset('Y y yes Yes YES true True TRUE on On ON'.split())
_FALSE = frozenset('N n no No NO false False FALSE off Off OFF'.split())
_SPECIAL = {'.nan': math.nan, '.NaN': math.nan, '.NAN': math.nan, '.inf': math.inf,
            '.Inf': math.inf, '.INF': math.inf, '-.inf': -math.inf, '-.Inf': -math.inf,
            '-.INF': -math.inf}
_INTEGER = re.compile(r'([-+]?)(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)')


def _rcl_scalar(where: str, node) -> Any:
    """
    Return a scalar typed as rcl types it, not as YAML 1.1 does.

    Quoted: a string. Plain: a bool (``yes``, ``on``, ``Y``, ``true`` ... and their negations),
    an integer as C's strtol reads it (``0x10``, ``012`` octal), a double as strtod reads it
    (``1e3``, ``.5``, ``inf``, ``.nan``), else a string (``1_000``, ``1:30``, ``~``, a date,
    which YAML 1.1 would make 1000, 90, null and a date). Nothing at all: refused, as rcl does.
    """
    if not isinstance(node, yaml.ScalarNode):
        raise ConfigError(f'{where}: a nested sequence or a mapping in a sequence (rcl refuses '
                          'it)')
    text = node.value
    if node.style in ("'", '"'):
        return text
    if text == '':
        raise ConfigError(f'{where} has no value')
    if text in _TRUE or text in _FALSE:
        return text in _TRUE
    match = _INTEGER.fullmatch(text)
    if match:
        sign, digits = match.groups()
        base = 16 if digits[:2] in ('0x', '0X') else 8 if len(digits) > 1 and digits[0] == '0' \
            else 10
        value = int(sign + digits[2:] if base == 16 else sign + digits, base)
        if -2**63 <= value < 2**63:
            return value
    if text in _SPECIAL:
        return _SPECIAL[text]
    if '_' not in text:
        try:
            return float(text)
        except ValueError:
            pass
    return text


def _default_files(*names: str) -> list[Path]:
    return [config_dir() / n for n in names]


def load_plant_config(scenario: str | None = None, files: Iterable[str | Path] | None = None,
                      overrides: Mapping[str, Any] | None = None
                      ) -> tuple[GeometryConfig, PlantConfig]:
    """Load the geometry and the plant from robot.yaml, sim.yaml and scenarios/<scenario>.yaml."""
    paths = list(files) if files is not None else _default_files('robot.yaml', 'sim.yaml')
    if scenario is not None:
        path = config_dir() / 'scenarios' / f'{scenario}.yaml'
        if not path.is_file():
            known = sorted(p.stem for p in (config_dir() / 'scenarios').glob('*.yaml'))
            raise ConfigError(f'scenario {scenario!r}: no {path}; known: {", ".join(known)}')
        paths.append(path)
    params = read_params_files(paths, SIM_NODE)
    params.update(overrides or {})
    geo_names = set(specs(GeometryConfig))
    geometry = GeometryConfig.from_params({k: v for k, v in params.items() if k in geo_names})
    plant = PlantConfig.from_params({k: v for k, v in params.items() if k not in geo_names},
                                    ignore=(*specs(SimNodeConfig), *specs(ScaraSimConfig),
                                            *specs(SensorConfig)))
    return geometry, plant


def load_controller_config(files: Iterable[str | Path] | None = None,
                           overrides: Mapping[str, Any] | None = None
                           ) -> tuple[GeometryConfig, ControllerConfig]:
    """Load the geometry and the controller from robot.yaml and controller.yaml."""
    paths = list(files) if files is not None else _default_files('robot.yaml', 'controller.yaml')
    params = read_params_files(paths, CONTROLLER_NODE)
    params.update(overrides or {})
    geo_names = set(specs(GeometryConfig))
    geometry = GeometryConfig.from_params({k: v for k, v in params.items() if k in geo_names})
    controller = ControllerConfig.from_params(
        {k: v for k, v in params.items() if k not in geo_names},
        ignore=(*specs(ControllerNodeConfig), *specs(SafetyConfig), *specs(ScaraLimitsConfig),
                *specs(ForceSensorConfig), *specs(TaskConfig), *specs(ApproachConfig)))
    return geometry, controller


#: The config sections of each node, in the order their parameters are declared.
NODE_SECTIONS = {
    CONTROLLER_NODE: (GeometryConfig, ControllerConfig, ControllerNodeConfig, SafetyConfig,
                      ScaraLimitsConfig, ForceSensorConfig, TaskConfig, ApproachConfig),
    SIM_NODE: (GeometryConfig, PlantConfig, SimNodeConfig, ScaraSimConfig, SensorConfig),
}


def load_node_config(node_name: str, files: Iterable[str | Path],
                     overrides: Mapping[str, Any] | None = None) -> tuple:
    """
    Load every config section of a node from ROS parameter files.

    Returns one instance per class of ``NODE_SECTIONS[node_name]``; a key that belongs to none
    of them is an error.
    """
    params = read_params_files(files, node_name)
    params.update(overrides or {})
    sections = NODE_SECTIONS[node_name]
    known = set().union(*(specs(cls) for cls in sections))
    unknown = sorted(set(params) - known)
    if unknown:
        raise ConfigError(f'{node_name}: unknown parameter(s) {", ".join(unknown)}')
    return tuple(cls.from_params({k: v for k, v in params.items() if k in specs(cls)})
                 for cls in sections)


def to_params(config: Any) -> dict[str, Any]:
    """Flatten a config to ``name -> value`` with lists for arrays (YAML / ROS friendly)."""
    return {k: list(v) if isinstance(v, tuple) else v
            for k, v in dataclasses.asdict(config).items()}

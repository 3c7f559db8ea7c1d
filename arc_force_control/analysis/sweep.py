"""
Robustness sweeps: many offline closed-loop runs over surfaces, sensing and controllers.

A sweep spec (YAML, see ``config/sweeps/default.yaml``) names a base scenario, a duration,
the controllers, and axes; a *design* turns it into cases:

* ``grid``: every combination of each axis's ``values``;
* ``lhs``: ``cases`` Latin-hypercube points over each axis's ``range`` (``scale: log`` or
  ``linear``; integer axes are rounded), seeded by ``seed``, each run for every controller.

An axis is any parameter ``arc-force-control simulate --set`` takes (plant, sensor,
controller, safety), plus conveniences: ``beta_scale`` (the true robot's beta times this
factor: a payload mismatch), a scalar ``force_bias`` (the same bias on x and y),
``motion_omega`` and ``admittance_omega`` (the hybrid law's and the admittance law's PD loop
critically damped: k_p = omega^2, k_d = 2 omega),
``compensator_omega`` (ARC's motion compensator (29) likewise: C_p = omega^2, D_p = 2 omega,
A_p = 0, B_p = 1), ``k_z_scale`` and ``k_rs_scale`` (the paper's K_z, K_rs times a factor).
The controllers are law labels (:mod:`~arc_force_control.analysis.laws`): a mode with its
tuned gains, or ``arc_paper``. Each case is resolved to plain ``--set`` values, the law's
gains included, so every row of the results carries the command that reruns it alone
(:func:`case_command`).

A spec with ``robot: ur5e`` (or ``panda``) runs its cases through the arm's offline loop:
an axis is any parameter ``simulate --robot`` takes with ``--set`` or the controller's
``force_lowpass``, the controllers are the arm study's labels (:mod:`.robots`), and each row
is scored by the plant's truth under the SCARA's column names where they mean the same.

Cases run on a local process pool (all cores by default) or on a Dask distributed cluster;
each result row is appended to the CSV as it finishes, so an interrupted sweep resumes
where it stopped: cases whose ``case_id`` is already in the file are not run again. A case
is a pure function of its spec, so a row is the same whichever worker ran it.
"""

from __future__ import annotations

from collections import namedtuple
from concurrent.futures import as_completed, ProcessPoolExecutor
import csv
from dataclasses import dataclass, field
import functools
import hashlib
import itertools
import json
import math
import os
from pathlib import Path
import time
from typing import Any, Iterable, Sequence

import numpy as np
import yaml

from .laws import law_gains
from .robots import robot as robot_table, ROBOTS
from ..core.config.params import ConfigError

__all__ = ['SweepSpec', 'Axis', 'load_spec', 'make_cases', 'run_case', 'run_sweep', 'with_fixed',
           'check_parameters',
           'run_cases', 'read_results', 'case_command', 'RESULT_COLUMNS',
           'ARM_RESULT_COLUMNS', 'result_columns']

#: The result table's columns after the case's own values (one per axis), in order.
RESULT_COLUMNS = (
    'case_id', 'index', 'controller', 'scenario', 'duration', 'feasible', 'inside', 'failed',
    'contact_kept', 'contact_lost_time', 'contact_losses', 'contact_lost_seen', 'rms_e_p',
    'max_e_p', 'rms_e_f', 'max_e_f', 'rms_e_p_final', 'rms_e_f_final', 'max_tau1', 'max_tau2',
    'chatter', 'saturated', 'refused', 'output_faults', 'stops', 'failed_at',
    'certificate_held', 'certificate_exceeded', 'certificate_first', 'infeasible_why',
    'outside_why', 'wall', 'overrides', 'command',
)
#: An arm's result columns after the case's own values.
ARM_RESULT_COLUMNS = (
    'case_id', 'index', 'controller', 'robot', 'scenario', 'duration', 'inside', 'failed',
    'contact_kept', 'failed_at', 'rms_path_mm_final', 'rms_orientation_deg_final',
    'rms_path_mm', 'rms_orientation_deg', 'rms_e_f', 'rms_e_f_final', 'max_e_f',
    'max_path_mm', 'max_tau', 'saturated', 'refused', 'output_faults', 'stops',
    'stop_reason', 'certificate_held', 'certificate_exceeded', 'certificate_first',
    'outside_why', 'wall', 'overrides', 'command')
#: Section IV's K_z and K_rs, which k_z_scale and k_rs_scale multiply.
PAPER_K_Z, PAPER_K_RS = (200.0, 400.0), (600.0, 600.0)
SPECIAL_AXES = ('beta_scale', 'force_bias', 'motion_omega', 'admittance_omega',
                'compensator_omega', 'k_z_scale', 'k_rs_scale')
#: Columns read back as text (a hex case id such as '1e5...' must not become a number).
TEXT_COLUMNS = ('case_id', 'controller', 'scenario', 'overrides', 'command',
                'velocity_source', 'infeasible_why', 'outside_why', 'robot', 'stop_reason')


@dataclass(frozen=True)
class Axis:
    """One swept parameter: explicit ``values`` (grid) or a ``range`` with a ``scale`` (lhs)."""

    name: str
    values: tuple = ()
    range: tuple = ()  # noqa: A003 - the spec's own word
    scale: str = 'linear'
    integer: bool = False

    def sample(self, u: float) -> Any:
        """Map u in [0, 1) to the axis (Latin hypercube)."""
        x = scaled(*self.range, u, self.scale)
        return int(round(x)) if self.integer else float(x)


def scaled(lo: float, hi: float, u: float, scale: str = 'linear') -> float:
    """Map u in [0, 1) to [lo, hi), in equal steps of x (linear) or of log x (log)."""
    if scale == 'log':
        return math.exp(math.log(lo) + u * (math.log(hi) - math.log(lo)))
    return lo + u * (hi - lo)


@dataclass(frozen=True)
class SweepSpec:
    """A sweep: what to run; see the module docstring."""

    name: str = 'sweep'
    scenario: str = 's1'
    #: scara (Section IV's simulate), or ur5e / panda (the arm's offline loop)
    robot: str = 'scara'
    duration: float = 4.0
    controllers: tuple = ('arc', 'drc', 'ac', 'hybrid', 'admittance')
    design: str = 'grid'
    cases: int = 0
    seed: int = 0
    axes: tuple = ()
    fixed: dict = field(default_factory=dict)
    heatmap: tuple = ()   # the report's two axes (x, y); default the first two


def _reject(where: str, why: str) -> None:
    raise ConfigError(f'sweep spec {where}: {why}')


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec YAML file; ConfigError names the field and the reason."""
    try:
        raw = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'sweep spec {path}: {exc}') from exc
    return spec_from_dict(raw, str(path))


def spec_from_dict(raw: dict, where: str = 'sweep spec') -> SweepSpec:
    """Validate a sweep spec given as a dict (the YAML's content)."""
    if not isinstance(raw, dict):
        _reject(where, 'must be a mapping')
    known = {'name', 'scenario', 'duration', 'controllers', 'design', 'cases', 'seed', 'axes',
             'fixed', 'heatmap', 'robot'}
    unknown = sorted(set(raw) - known)
    if unknown:
        _reject(where, f'unknown key(s) {", ".join(unknown)}; known: {", ".join(sorted(known))}')
    design = raw.get('design', 'grid')
    if design not in ('grid', 'lhs'):
        _reject(f'{where}: design', f'{design!r} is not grid or lhs')
    robot = str(raw.get('robot', 'scara'))
    if robot not in ROBOTS:
        arms = [r for r in ROBOTS if r != 'scara']
        _reject(f'{where}: robot', f'{robot!r} is not scara or one of {", ".join(arms)}')
    laws = tuple(robot_table(robot).sweep_laws)
    controllers = tuple(raw.get('controllers', SweepSpec.controllers))
    bad = [c for c in controllers if c not in laws]
    if not controllers or bad:
        _reject(f'{where}: controllers', f'{bad or "none"} not among {", ".join(laws)}')
    duration = raw.get('duration', SweepSpec.duration)
    if not isinstance(duration, (int, float)) or not 0.0 < duration <= 60.0:
        _reject(f'{where}: duration', f'{duration!r} must be a number in (0, 60] s')
    axes = []
    for name, a in (raw.get('axes') or {}).items():
        at = f'{where}: axes.{name}'
        if not isinstance(a, dict):
            a = {'values': a}
        if design == 'grid':
            values = a.get('values')
            if not isinstance(values, list) or not values:
                _reject(at, 'a grid axis needs a non-empty list of values')
            axes.append(Axis(name, values=tuple(values)))
        else:
            rng = a.get('range')
            if (not isinstance(rng, list) or len(rng) != 2
                    or not all(isinstance(v, (int, float)) for v in rng) or rng[0] >= rng[1]):
                _reject(at, 'an lhs axis needs range: [low, high] with low < high')
            scale = a.get('scale', 'linear')
            if scale not in ('linear', 'log') or (scale == 'log' and rng[0] <= 0):
                _reject(at, f'scale {scale!r}: linear, or log with a positive range')
            axes.append(Axis(name, range=tuple(float(v) for v in rng), scale=scale,
                             integer=bool(a.get('integer', False))))
    cases = raw.get('cases', 0)
    if design == 'lhs' and (not isinstance(cases, int) or cases < 1):
        _reject(f'{where}: cases', 'an lhs design needs cases: a positive integer')
    heatmap = tuple(raw.get('heatmap') or ())
    names = [a.name for a in axes]
    if heatmap and (len(heatmap) != 2 or any(h not in names for h in heatmap)):
        _reject(f'{where}: heatmap', f'{list(heatmap)} must name two of the axes '
                f'({", ".join(names)})')
    scenario = str(raw.get('scenario', robot_table(robot).scenarios[0]))
    spec = SweepSpec(str(raw.get('name', 'sweep')), scenario, robot, float(duration),
                     controllers, design, int(cases), int(raw.get('seed', 0)), tuple(axes),
                     dict(raw.get('fixed') or {}), heatmap)
    for name in [a.name for a in spec.axes] + list(spec.fixed):
        _check_name(name, where, robot)
    # every case must be a valid configuration: resolve the first one now
    first = next(iter(make_cases(spec)), None)
    if first is not None:
        _validate(first, where)
    return spec


def with_fixed(spec: SweepSpec, values: dict, where: str = '--set') -> SweepSpec:
    """
    Return ``spec`` with ``values`` fixed in every case (over its own ``fixed``).

    Checked as the spec's own ``fixed`` is (ConfigError naming the value), the first case
    resolved; an axis of the spec cannot be fixed (it would be swept and fixed at once).
    """
    import dataclasses
    swept = sorted(set(values) & {a.name for a in spec.axes})
    if swept:
        _reject(f'{where} {", ".join(swept)}', 'is an axis of the sweep: it is swept, not fixed')
    check_parameters(values, where, spec.robot)
    out = dataclasses.replace(spec, fixed={**spec.fixed, **values})
    first = next(iter(make_cases(out)), None)
    if first is not None:
        _validate(first, where)
    return out


def check_parameters(names, where: str, robot: str = 'scara') -> None:
    """Refuse (ConfigError) a name that is no parameter a case on ``robot`` can set."""
    cases = _CASES[robot_table(robot).family]
    for name in names:
        if name != 'controller' and not cases.axis(name):
            raise ConfigError(f'{where} {name}: {cases.not_an_axis}')


def _check_name(name: str, where: str, robot: str = 'scara') -> None:
    if name == 'controller':
        return
    cases = _CASES[robot_table(robot).family]
    if not cases.axis(name):
        _reject(f'{where}: axes.{name}', cases.not_an_axis)


def _scara_axis(name: str) -> bool:
    """Return whether ``name`` is a parameter (or a convenience) a SCARA case can set."""
    from ..core.config.loading import split_overrides
    if name in SPECIAL_AXES:
        return True
    try:
        split_overrides({name: 0})
    except ConfigError:
        return False
    return True


#: Parameters of the arm's controller node the offline loop models too.
ARM_NODE_AXES = ('force_lowpass',)


def _arm_axis(name: str) -> bool:
    """Return whether ``name`` is a parameter an arm case can set."""
    from ..core.config.urdf_params import (ArmConfig, ArmControllerConfig, ArmPlantConfig,
                                           ArmSensorConfig)
    from ..core.config.params import SafetyConfig, specs
    return name in ARM_NODE_AXES or any(name in specs(c) for c in (
        ArmConfig, ArmControllerConfig, ArmPlantConfig, ArmSensorConfig, SafetyConfig))


def _validate(case: dict, where: str) -> None:
    try:
        _CASES[robot_table(case['robot']).family].validate(case)
    except ConfigError as exc:
        _reject(where, f'a case is not a valid configuration: {exc}')


def _validate_scara(case: dict) -> None:
    """Raise ConfigError with the reason if ``case`` is not a valid SCARA configuration."""
    from ..core.config.loading import GUARD_SECTIONS, load_run, load_section, load_sensor
    load_run(case['scenario'], case['mode'], (), case['overrides'])
    for section in GUARD_SECTIONS:
        load_section(section, (), case['overrides'])
    load_sensor((), case['overrides'])


def _split_arm(overrides: dict) -> tuple[dict, dict, dict, dict, float]:
    """Split an arm case's values into (law, plant, sensor, safety, force_lowpass)."""
    from ..core.config.urdf_params import split_plant_overrides
    over = dict(overrides)
    lowpass = float(over.pop('force_lowpass', 0.0))
    law, plant, sensor, safety = split_plant_overrides(over)
    return law, plant, sensor, safety, lowpass


def _validate_arm(case: dict) -> None:
    """Raise ConfigError with the reason if ``case`` is not a valid arm configuration."""
    from ..core.config.urdf_params import ArmSensorConfig, load_arm_config, load_arm_plant_config
    from ..core.config.params import SafetyConfig
    law, plant, sensor, safety, lowpass = _split_arm(case['overrides'])
    arm, _ = load_arm_config(case['robot'], overrides=law)
    load_arm_plant_config(case['scenario'], plant, case['robot']).joint_values(len(arm.home))
    ArmSensorConfig.from_params(sensor)
    SafetyConfig.from_params(safety)
    if lowpass < 0.0:
        raise ConfigError(f'force_lowpass = {lowpass!r} must be >= 0')


#: The conveniences that set a loop critically damped: (k_p, k_d, what else they fix). ARC's
#: motion compensator (29) as in Section IV (A_p = 0, B_p = 1), each baseline's PD loop.
CRITICAL = {'compensator_omega': ('c_p', 'd_p', {'a_p': 0.0, 'b_p': 1.0}),
            'motion_omega': ('motion_kp', 'motion_kd', {}),
            'admittance_omega': ('admittance_kp', 'admittance_kd', {})}


def _resolve(values: dict, scenario: str) -> dict:
    """Turn axis values into plain ``--set`` overrides (see the module's conveniences)."""
    out = {}
    for name, v in values.items():
        if name in ('k_z_scale', 'k_rs_scale'):   # Section IV's K_z, K_rs times the factor
            base = PAPER_K_Z if name == 'k_z_scale' else PAPER_K_RS
            out[name[:-6]] = [float(b) * float(v) for b in base]
            continue
        if name in CRITICAL:   # a PD loop critically damped: k_p = omega^2, k_d = 2 omega
            kp, kd, fixed = CRITICAL[name]
            out.update(fixed)
            out[kp], out[kd] = float(v) ** 2, 2.0 * float(v)
        elif name == 'beta_scale':
            from ..core.config.params import load_plant_config
            beta = load_plant_config(scenario)[1].beta
            out['beta'] = [float(b) * float(v) for b in beta]
        elif name == 'force_bias' and not isinstance(v, (list, tuple)):
            out['force_bias'] = [float(v), float(v)]
        else:
            out[name] = v
    return out


def _scara_overrides(label: str, tuned: bool, values: dict, scenario: str
                     ) -> tuple[dict, bool]:
    """Return a SCARA case's ``--set`` values: the law's tuned gains, then the case's."""
    return {**law_gains(label), **_resolve(values, scenario)}, False


def _arm_overrides(label: str, tuned: bool, values: dict, scenario: str
                   ) -> tuple[dict, bool]:
    """Return an arm case's ``--set`` values (lists for tuples); tuned gains load in the run."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}, tuned


def new_case(robot: str, controller: str, mode: str, scenario: str, duration: float,
             values: dict, overrides: dict, tuned: bool = False, index: int = 0) -> dict:
    """Return a case: what it runs (``tuned``: the law loads its tuned gains), and its id."""
    case = {'index': index, 'controller': controller, 'mode': mode, 'robot': robot,
            'tuned': tuned, 'scenario': scenario, 'duration': duration,
            'values': dict(values), 'overrides': overrides}
    case['case_id'] = case_id(case)
    return case


def make_cases(spec: SweepSpec) -> list[dict]:
    """Return the cases of ``spec``: dicts with the axis values, the overrides and an id."""
    names = [a.name for a in spec.axes]
    if spec.design == 'grid':
        points = [dict(zip(names, combo)) for combo in
                  itertools.product(*(a.values for a in spec.axes))]
    else:
        rng = np.random.default_rng(spec.seed)
        n = spec.cases
        u = {a.name: (rng.permutation(n) + rng.random(n)) / n for a in spec.axes}
        points = [{a.name: a.sample(float(u[a.name][i])) for a in spec.axes} for i in range(n)]
    table = robot_table(spec.robot)
    cases = []
    for point in points:
        controllers = ([point.pop('controller')] if 'controller' in point
                       else list(spec.controllers))
        for ctl in controllers:
            mode, tuned = table.sweep_laws[ctl]
            overrides, tuned = _CASES[table.family].overrides(ctl, tuned,
                                                              {**spec.fixed, **point},
                                                              spec.scenario)
            cases.append(new_case(spec.robot, ctl, mode, spec.scenario, spec.duration, point,
                                  overrides, tuned, len(cases)))
    return cases


def case_id(case: dict) -> str:
    """
    Return a stable id of what a case runs and of what runs it.

    The controller, scenario, duration, overrides, robot and whether it loads tuned gains,
    and :func:`code_fingerprint`: a resumed sweep reruns every case once the code or the
    configuration files changed.
    """
    key = [case['controller'], case['scenario'], case['duration'], case['overrides'],
           code_fingerprint(), case['robot'], case['tuned']]
    key = json.dumps(key, sort_keys=True)
    return hashlib.sha1(key.encode()).hexdigest()[:12]


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """
    Return a hash of what an offline case's result depends on besides its own values.

    The numerical core, the loading of a run's configuration, this module, the metrics and
    the feasibility check, and the package's configuration files (the defaults every override
    applies to). A law's tuned gains are not among them: they are in the case's overrides.
    """
    from ..core.config.params import config_dir
    package = Path(__file__).resolve().parents[1]
    analysis = package / 'analysis'
    files = sorted([*package.glob('core/*.py'), analysis / 'sweep.py',
                    analysis / 'metrics.py', analysis / 'feasibility.py', analysis / 'laws.py',
                    *config_dir().glob('*.yaml'), *config_dir().glob('scenarios/*.yaml')])
    digest = hashlib.sha1()
    for path in files:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def case_command(case: dict) -> str:
    """Return the command that reruns ``case`` alone and prints its metrics."""
    sets = ' '.join(f"--set {k}={json.dumps(v).replace(' ', '')}"
                    for k, v in sorted(case['overrides'].items()))
    robot = '' if case['robot'] == 'scara' else f' --robot {case["robot"]}'  # the default
    return (f'arc-force-control simulate{robot} --scenario {case["scenario"]} --controller '
            f'{case["mode"]} --duration {case["duration"]:g}'
            f'{" --tuned-gains" if case["tuned"] else ""} {sets}').strip()


def run_case(case: dict) -> dict:
    """Run one case offline and return its result row (its robot's :data:`COLUMNS`)."""
    t0 = time.perf_counter()
    row = _CASES[robot_table(case['robot']).family].scores(case)
    return {**case['values'], **row,
            'case_id': case['case_id'], 'index': case['index'], 'controller': case['controller'],
            'robot': case['robot'], 'scenario': case['scenario'], 'duration': case['duration'],
            'wall': time.perf_counter() - t0,
            'overrides': json.dumps(case['overrides'], sort_keys=True),
            'command': case_command(case)}


def _first(t: np.ndarray, when: np.ndarray) -> float:
    """Return the time of the first sample where ``when`` holds; NaN if none does."""
    return float(t[np.argmax(when)]) if when.any() else math.nan


def _counted(counters: dict) -> dict:
    """Return the safety layer's counts of a run: refused inputs, output faults, stops."""
    return {'refused': counters['rejected_inputs'], 'output_faults': counters['output_faults'],
            'stops': counters['stops']}


def _scara_scores(case: dict) -> dict:
    """Run a SCARA case and score it from the plant's truth and the safety layer's counts."""
    from ..core.config.loading import load_run, load_safety, load_section, load_sensor
    from ..core.config.params import ApproachConfig, ScaraLimitsConfig
    from ..core.plant.scara_simulate import simulate
    from .feasibility import assumptions, feasibility
    from .metrics import chattering_ratio, peak, rms
    over = case['overrides']
    geometry, plant, ctrl = load_run(case['scenario'], case['mode'], (), over)
    safety = load_safety((), over)
    limits = load_section(ScaraLimitsConfig, (), over)
    log = simulate(geometry, plant, ctrl, case['duration'], safety, load_sensor((), over),
                   approach=load_section(ApproachConfig, (), over), limits=limits)
    counters = log.meta['counters']
    T = ctrl.sample_period
    t = log['t']
    final = t >= max(0.0, t[-1] - 0.5 * case['duration'])
    # A sample the safety layer answered with the safe command has no law internals (NaN):
    # the errors are over the samples the law computed, the torque is the one sent.
    e_p, e_f = log['e_p'], log['e_f']
    finite = bool(np.all(np.isfinite(log['cmd1'])) and np.all(np.isfinite(log['cmd2'])))
    # contact from the plant's truth: a sample with the tool not pressed into the surface
    off = np.asarray(log['in_contact']) == 0.0
    lost = int(np.count_nonzero(off))
    # when it failed: the first sample off the surface, stopped, not finite, or answered
    # with the safe command of an output fault (NaN: never)
    finite_cmd = np.isfinite(log['cmd1']) & np.isfinite(log['cmd2'])
    bad = off | (np.asarray(log['stop']) == 1.0) | ~finite_cmd
    failed_at = float(np.fmin(_first(t, bad), log.meta['first_output_fault']
                              if counters['output_faults'] else math.nan))
    tripped = np.asarray(log['certificate']) == 0.0
    infeasible = feasibility(geometry, plant, ctrl, limits, case['duration'])
    outside = assumptions(plant, ctrl)
    return {
        'feasible': int(not infeasible), 'inside': int(not outside),
        'failed': int(lost > 0 or counters['output_faults'] > 0 or counters['stops'] > 0
                      or not finite),
        'contact_kept': int(lost == 0), 'contact_lost_time': lost * T,
        'contact_losses': int(np.count_nonzero(off[1:] & ~off[:-1]) + off[0]),
        'contact_lost_seen': counters['contact_lost_samples'] * T,
        'rms_e_p': rms(e_p), 'max_e_p': peak(e_p), 'rms_e_f': rms(e_f),
        'max_e_f': peak(e_f), 'rms_e_p_final': rms(e_p[final]),
        'rms_e_f_final': rms(e_f[final]),
        'max_tau1': peak(log['cmd1']), 'max_tau2': peak(log['cmd2']),
        'chatter': max(chattering_ratio(np.nan_to_num(log['u_r1']), T),
                       chattering_ratio(np.nan_to_num(log['u_r2']), T)),
        'saturated': counters['saturated'], **_counted(counters),
        'failed_at': failed_at,
        # Theorem 1's online check on the law's own V (arc and drc only; NaN otherwise)
        'certificate_held': (float(counters['certificate_exceeded'] == 0)
                             if np.any(np.isfinite(log['V_bound'])) else math.nan),
        'certificate_exceeded': counters['certificate_exceeded'],
        'certificate_first': _first(t, tripped),
        'infeasible_why': infeasible, 'outside_why': outside,
    }


def _arm_outside(case: dict) -> str:
    """Return which of the arm law's sets the case's plant lies outside ('' if none)."""
    from ..core.config.urdf_params import load_arm_config, load_arm_plant_config
    law, plant_over, _, _, _ = _split_arm(case['overrides'])
    arm, ctrl = load_arm_config(case['robot'], overrides=law)
    plant = load_arm_plant_config(case['scenario'], plant_over, case['robot'])
    why = []
    if not ctrl.theta_min <= 1.0 / plant.k_e <= ctrl.theta_max:
        why.append(f'k_e = {plant.k_e:g} outside [{1 / ctrl.theta_max:g}, '
                   f'{1 / ctrl.theta_min:g}]')
    if not ctrl.mu_min <= plant.mu <= ctrl.mu_max:
        why.append(f'mu = {plant.mu:g} outside [{ctrl.mu_min:g}, {ctrl.mu_max:g}]')
    if not arm.payload_mass_min <= plant.payload_mass <= arm.payload_mass_max:
        why.append(f'payload mass {plant.payload_mass:g} kg outside '
                   f'[{arm.payload_mass_min:g}, {arm.payload_mass_max:g}]')
    return '; '.join(why)


def _arm_scores(case: dict) -> dict:
    """
    Run an arm case and score it from the plant's truth (:func:`~.metrics.run_metrics`).

    A run the numbers break (a singular matrix, an overflow) failed: its errors are NaN.
    """
    from ..core.plant.mujoco_simulate import simulate_arm
    from .metrics import final_span_of, run_metrics
    law, plant, sensor, safety, lowpass = _split_arm(case['overrides'])
    outside = _arm_outside(case)
    try:
        log = simulate_arm(case['robot'], case['scenario'], case['mode'], case['duration'],
                           law, plant, tuned=case['tuned'], sensor=sensor, safety=safety,
                           force_lowpass=lowpass)
    except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError) as exc:
        return {'inside': int(not outside), 'failed': 1, 'saturated': 0,
                'rms_path_mm': math.nan, 'rms_orientation_deg': math.nan,
                'rms_e_f': math.nan, 'stop_reason': f'{type(exc).__name__}: {exc}'[:200],
                'outside_why': outside}
    c = log.columns
    m = run_metrics(c, robot=case['robot'],
                    final_span=final_span_of(case['robot'], case['duration']))
    t = np.asarray(c['t'])
    off = np.asarray(c['f_n']) >= 0.0
    bad = off | (np.asarray(c['stop']) > 0.0) | (np.asarray(c['fault']) > 0.0)
    tripped = np.nan_to_num(np.asarray(c['certificate_exceeded'])) > 0.0
    return {
        'inside': int(not outside), 'failed': int(not m['ran_through']),
        'contact_kept': int(m['contact_kept']),
        'failed_at': _first(t, bad),
        'rms_path_mm_final': m['rms_path_mm_final'],
        'rms_orientation_deg_final': m['rms_orientation_deg_final'],
        'rms_path_mm': m['rms_path_mm_all'], 'rms_orientation_deg': m['rms_orientation_deg_all'],
        'rms_e_f': m['rms_e_f_all'], 'rms_e_f_final': m['rms_e_f_final'],
        'max_e_f': m['max_e_f_all'], 'max_path_mm': m['max_path_mm_all'],
        'max_tau': max(v for k, v in m.items() if k.startswith('max_tau')),
        'saturated': m['saturated'], **_counted(log.meta['counters']),
        'stop_reason': log.meta.get('stop', ''),
        'certificate_held': (float(m.get('certificate_exceeded', 0) == 0)
                             if np.any(np.isfinite(np.asarray(c['V_bound']))) else math.nan),
        'certificate_exceeded': m.get('certificate_exceeded', 0),
        'certificate_first': _first(t, tripped),
        'outside_why': outside,
    }


#: What a case is on each kind of robot: which names are axes (and what the others are not),
#: how a case is validated, how its values become overrides (and whether the run loads the
#: law's tuned gains: the SCARA's are resolved into the overrides), how it is run and scored,
#: and the columns of its row.
_Cases = namedtuple('_Cases', 'axis not_an_axis validate overrides scores columns')
_CASES = {
    'scara': _Cases(_scara_axis, 'not a parameter of the plant, the sensors, the controller or '
                    'the safety layer', _validate_scara, _scara_overrides, _scara_scores,
                    RESULT_COLUMNS),
    'arm': _Cases(_arm_axis, 'not a parameter of the arm, the law, the plant, the sensors, the '
                  "safety layer or the controller node's force_lowpass", _validate_arm,
                  _arm_overrides, _arm_scores, ARM_RESULT_COLUMNS)}


def read_results(path: str | Path) -> list[dict]:
    """Read a results CSV (numbers as floats where they parse); [] if there is none."""
    path = Path(path)
    if not path.is_file():
        return []
    rows = []
    with open(path, newline='') as f:
        for row in csv.DictReader(f):
            if None in row or None in row.values():  # a line cut short (an interrupted write)
                continue
            rows.append({k: v if k in TEXT_COLUMNS else _number(v) for k, v in row.items()})
    return rows


def _number(v: str) -> Any:
    try:
        return float(v)
    except (TypeError, ValueError):
        return v


def result_columns(robot: str) -> tuple:
    """Return the result columns of a case of ``robot``, after the case's own values."""
    return _CASES[robot_table(robot).family].columns


def _columns(spec: SweepSpec) -> list[str]:
    own = result_columns(spec.robot)
    return [a.name for a in spec.axes if a.name not in own] + list(own)


def run_sweep(spec: SweepSpec, out: str | Path, workers: int | None = None,
              dask_address: str | None = None, progress: bool = True) -> list[dict]:
    """
    Run every case of ``spec`` not yet in ``out`` (a CSV), appending rows as they finish.

    ``workers``: local processes (default: all cores; 1 runs in this process). With
    ``dask_address`` the cases go to that Dask distributed scheduler instead (an address, or
    a ``Client`` / ``LocalCluster`` object for tests). Returns all rows of the file, in
    case order.
    """
    return run_cases(make_cases(spec), out, _columns(spec), spec.name, workers, dask_address,
                     progress)


def run_cases(cases: Sequence[dict], out: str | Path, columns: Sequence[str], name: str,
              workers: int | None = None, dask_address: str | None = None,
              progress: bool = True) -> list[dict]:
    """Run the ``cases`` not yet in ``out`` as :func:`run_sweep` does; return their rows."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    _drop_partial_line(out)
    done = {r['case_id'] for r in read_results(out)}
    todo = [c for c in cases if c['case_id'] not in done]
    columns = _header(out, list(columns))
    new_file = not out.is_file() or out.stat().st_size == 0
    with open(out, 'a', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=columns, extrasaction='ignore', restval='')
        if new_file:
            writer.writeheader()
        bar = _progress(len(todo), len(cases) - len(todo), name, progress)
        for row in _execute(todo, workers, dask_address):
            writer.writerow(row)
            f.flush()
            bar.update(1)
        bar.close()
    rows = read_results(out)
    order = {c['case_id']: c['index'] for c in cases}
    return sorted((r for r in rows if r['case_id'] in order), key=lambda r: order[r['case_id']])


def _header(path: Path, columns: list[str]) -> list[str]:
    """
    Return the columns to append with: the file's own, widened if needed.

    If this spec has columns the file lacks, the file is rewritten under the wider header,
    so every row stays under its own columns.
    """
    if not path.is_file() or path.stat().st_size == 0:
        return columns
    with open(path, newline='') as f:
        header = next(csv.reader(f), [])
    missing = [c for c in columns if c not in header]
    if not missing:
        return header
    rows = read_results(path)
    union = missing + header
    with open(path, 'w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=union, restval='')
        writer.writeheader()
        writer.writerows(rows)
    return union


def _drop_partial_line(path: Path) -> None:
    """Remove a line an interrupted write left cut short at the end of the file."""
    if not path.is_file():
        return
    data = path.read_bytes()
    if data and not data.endswith(b'\n'):
        path.write_bytes(data[:data.rfind(b'\n') + 1])


def _progress(total: int, skipped: int, name: str, enabled: bool):
    from tqdm import tqdm
    desc = f'{name} ({skipped} done before)' if skipped else name
    return tqdm(total=total, desc=desc, unit='case', disable=not enabled, smoothing=0.1)


def _execute(cases: Sequence[dict], workers: int | None, dask_address) -> Iterable[dict]:
    """Yield the result rows of ``cases`` as they finish."""
    if not cases:
        return
    if dask_address is not None:
        yield from _execute_dask(cases, dask_address)
        return
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        for case in cases:
            yield run_case(case)
        return
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = [pool.submit(run_case, c) for c in cases]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except BaseException:
            for fut in futures:
                fut.cancel()
            raise


def _execute_dask(cases: Sequence[dict], address) -> Iterable[dict]:
    from dask.distributed import as_completed as dask_completed, Client
    client = address if isinstance(address, Client) else Client(address)
    try:
        futures = client.map(run_case, list(cases), pure=False)
        for fut in dask_completed(futures):
            yield fut.result()
    finally:
        if client is not address:
            client.close()

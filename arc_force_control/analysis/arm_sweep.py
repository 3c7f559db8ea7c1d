"""
Robustness sweeps on an arm: the sweep machinery of :mod:`.sweep` over the arm's offline loop.

A sweep spec with ``robot: ur5e`` (or ``panda``) runs its cases through
:func:`~arc_force_control.core.arm_simulate.simulate_arm` instead of the SCARA's simulate:
an axis is any parameter ``arc-force-control simulate --robot`` takes with ``--set`` (the
arm, the law, the plant, the sensors, the safety layer) or the controller's
``force_lowpass``; the controllers are the arm study's labels (ARC, DRC and AC on the
reference gains, ``arc_tuned`` and the baselines on their tuned ones). Each row is scored by
the plant's truth (:func:`~arc_force_control.analysis.metrics.run_metrics`) under the
column names the SCARA's sweep uses where they mean the same (``failed``, ``failed_at``,
``rms_e_f_final``, ``certificate_held``, ...), so the CSV, resume and the workers are one.
"""

from __future__ import annotations

import json
import math
import time
from typing import Sequence

import numpy as np

from ..core.params import ConfigError

__all__ = ['ARM_RESULT_COLUMNS', 'ARM_SWEEP_LAWS', 'check_arm_axis', 'validate_arm_case',
           'arm_overrides', 'run_arm_case', 'arm_case_command', 'arm_sweep_markdown']

#: The arm sweep's result columns after the case's own values.
ARM_RESULT_COLUMNS = (
    'case_id', 'index', 'controller', 'robot', 'scenario', 'duration', 'inside', 'failed',
    'contact_kept', 'failed_at', 'rms_path_mm_final', 'rms_orientation_deg_final', 'rms_e_f',
    'rms_e_f_final', 'max_e_f', 'max_path_mm', 'max_tau', 'saturated', 'refused',
    'output_faults', 'stops', 'stop_reason', 'certificate_held', 'certificate_exceeded',
    'certificate_first', 'outside_why', 'wall', 'overrides', 'command')
#: The arm study's law labels: (mode, whether it runs its tuned gains).
ARM_SWEEP_LAWS = {'arc': ('arc', False), 'drc': ('drc', False), 'ac': ('ac', False),
                  'arc_tuned': ('arc', True), 'hybrid': ('hybrid', True),
                  'admittance': ('admittance', True)}
#: Parameters of the controller node the offline loop models too.
NODE_AXES = ('force_lowpass',)


def check_arm_axis(name: str) -> bool:
    """Return whether ``name`` is a parameter an arm case can set."""
    from ..core.arm_params import ArmConfig, ArmControllerConfig, ArmPlantConfig, ArmSensorConfig
    from ..core.params import SafetyConfig
    from ..core.params import specs
    return name in NODE_AXES or any(name in specs(c) for c in (
        ArmConfig, ArmControllerConfig, ArmPlantConfig, ArmSensorConfig, SafetyConfig))


def arm_overrides(values: dict) -> dict:
    """Return a case's ``--set`` values (lists for the tuple parameters)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}


def _split(overrides: dict) -> tuple[dict, dict, dict, dict, float]:
    from ..core.arm_params import split_plant_overrides
    over = dict(overrides)
    lowpass = float(over.pop('force_lowpass', 0.0))
    law, plant, sensor, safety = split_plant_overrides(over)
    return law, plant, sensor, safety, lowpass


def validate_arm_case(case: dict) -> None:
    """Raise ConfigError with the reason if ``case`` is not a valid arm configuration."""
    from ..core.arm_params import ArmSensorConfig, load_arm_config, load_arm_plant_config
    from ..core.params import SafetyConfig
    if case['controller'] not in ARM_SWEEP_LAWS:
        raise ConfigError(f'controller {case["controller"]!r} is not one of the arm sweep\'s '
                          f'{", ".join(ARM_SWEEP_LAWS)}')
    law, plant, sensor, safety, lowpass = _split(case['overrides'])
    arm, _ = load_arm_config(case['robot'], overrides=law)
    load_arm_plant_config(case['scenario'], plant, case['robot']).joint_values(len(arm.home))
    ArmSensorConfig.from_params(sensor)
    SafetyConfig.from_params(safety)
    if lowpass < 0.0:
        raise ConfigError(f'force_lowpass = {lowpass!r} must be >= 0')


def _outside(case: dict) -> str:
    """Return which of the law's sets the case's plant lies outside ('' if none)."""
    from ..core.arm_params import load_arm_config, load_arm_plant_config
    law, plant_over, _, _, _ = _split(case['overrides'])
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


def arm_case_command(case: dict) -> str:
    """Return the command that reruns ``case`` alone and prints its metrics."""
    mode, tuned = ARM_SWEEP_LAWS[case['controller']]
    sets = ' '.join(f"--set {k}={json.dumps(v).replace(' ', '')}"
                    for k, v in sorted(case['overrides'].items()))
    return (f'arc-force-control simulate --robot {case["robot"]} --scenario '
            f'{case["scenario"]} --controller {mode} --duration {case["duration"]:g}'
            f'{" --tuned-gains" if tuned else ""} {sets}').strip()


def run_arm_case(case: dict) -> dict:
    """Run one arm case offline and return its result row (:data:`ARM_RESULT_COLUMNS`)."""
    from ..core.arm_simulate import simulate_arm
    from .metrics import final_span_of, run_metrics
    t0 = time.perf_counter()
    mode, tuned = ARM_SWEEP_LAWS[case['controller']]
    law, plant, sensor, safety, lowpass = _split(case['overrides'])
    log = simulate_arm(case['robot'], case['scenario'], mode, case['duration'], law, plant,
                       tuned=tuned, sensor=sensor, safety=safety, force_lowpass=lowpass)
    c = log.columns
    m = run_metrics(c, robot=case['robot'],
                    final_span=final_span_of(case['robot'], case['duration']))
    t = np.asarray(c['t'])
    off = np.asarray(c['f_n']) >= 0.0
    bad = off | (np.asarray(c['stop']) > 0.0) | (np.asarray(c['fault']) > 0.0)
    tripped = np.nan_to_num(np.asarray(c['certificate_exceeded'])) > 0.0
    taus = [k for k in c if k.startswith('tau') and k[3:].isdigit()]
    counters = log.meta['counters']
    e_f = np.asarray(c['e_f'], dtype=float)
    finite = e_f[np.isfinite(e_f)]
    return {
        **case['values'],
        'case_id': case['case_id'], 'index': case['index'], 'controller': case['controller'],
        'robot': case['robot'], 'scenario': case['scenario'], 'duration': case['duration'],
        'inside': int(not _outside(case)), 'failed': int(not m['ran_through']),
        'contact_kept': int(m['contact_kept']),
        'failed_at': float(t[np.argmax(bad)]) if bad.any() else math.nan,
        'rms_path_mm_final': m['rms_path_mm_final'],
        'rms_orientation_deg_final': m['rms_orientation_deg_final'],
        'rms_e_f': float(np.sqrt(np.mean(finite * finite))) if len(finite) else math.nan,
        'rms_e_f_final': m['rms_e_f_final'], 'max_e_f': m['max_e_f_all'],
        'max_path_mm': m['max_path_mm_all'],
        'max_tau': max(float(np.max(np.abs(c[k]))) for k in taus),
        'saturated': m['saturated'], 'refused': counters['rejected_inputs'],
        'output_faults': counters['output_faults'], 'stops': counters['stops'],
        'stop_reason': log.meta.get('stop', ''),
        'certificate_held': (float(m.get('certificate_exceeded', 0) == 0)
                             if np.any(np.isfinite(np.asarray(c['V_bound']))) else math.nan),
        'certificate_exceeded': m.get('certificate_exceeded', 0),
        'certificate_first': float(t[np.argmax(tripped)]) if tripped.any() else math.nan,
        'outside_why': _outside(case), 'wall': time.perf_counter() - t0,
        'overrides': json.dumps(case['overrides'], sort_keys=True),
        'command': arm_case_command(case),
    }


def _median(values) -> str:
    v = [x for x in values if isinstance(x, (int, float)) and math.isfinite(x)]
    return f'{float(np.median(v)):.3g}' if v else '-'


def arm_sweep_markdown(rows: Sequence[dict], title: str, controllers: Sequence[str]) -> str:
    """Return the sweep's report: failures and final errors per law, inside and outside."""
    lines = [f'# {title}', '',
             f'{len(rows)} cases on the {rows[0]["robot"].upper() if rows else "arm"}, scored '
             "by the plant's truth. A case fails when the tool leaves the surface on any "
             'sample, the safe command goes out, or the safety layer stops the arm. Inside: '
             "the plant's k_e, mu and payload mass lie in the law's sets. Errors are the RMS "
             'over the final span of the cases that ran through.', '',
             '| law | cases | failed | failed inside | failed outside | path [mm] | '
             'orientation [deg] | force [N] | certificate held (ARC, DRC) |',
             '| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |']
    for law in controllers:
        mine = [r for r in rows if r['controller'] == law]
        if not mine:
            continue
        inside = [r for r in mine if r['inside']]
        outside = [r for r in mine if not r['inside']]
        kept = [r for r in mine if not r['failed']]
        held = [r['certificate_held'] for r in mine
                if isinstance(r['certificate_held'], (int, float))
                and math.isfinite(r['certificate_held'])]
        lines.append(
            f'| {law} | {len(mine)} | {sum(r["failed"] for r in mine):.0f} | '
            f'{sum(r["failed"] for r in inside):.0f} of {len(inside)} | '
            f'{sum(r["failed"] for r in outside):.0f} of {len(outside)} | '
            f'{_median(r["rms_path_mm_final"] for r in kept)} | '
            f'{_median(r["rms_orientation_deg_final"] for r in kept)} | '
            f'{_median(r["rms_e_f_final"] for r in kept)} | '
            f'{f"{sum(held):.0f} of {len(held)}" if held else "-"} |')
    failed = [r for r in rows if r['failed']]
    if failed:
        lines += ['', 'Why the failed cases failed (the first of each law):', '']
        for law in controllers:
            first = next((r for r in failed if r['controller'] == law), None)
            if first is not None:
                why = first.get('stop_reason') or 'contact lost or a fault'
                lines.append(f'- {law}: `{first["command"]}`: {why}')
    return '\n'.join(lines) + '\n'

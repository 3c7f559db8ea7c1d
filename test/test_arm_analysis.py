"""
The arm's metrics, study report, tuning helpers and command line, on hand-built inputs.

The metrics against signals whose RMS and maxima are known; the claims table against
results built to pass and to fail; the tuning's gain resolution and candidate draw; and the
``simulate --robot`` and ``arm-study`` commands from another process.
"""

import math
import subprocess
import sys

from arc_force_control.analysis.claims import arm_claims
from arc_force_control.analysis.metrics import run_metrics
from arc_force_control.analysis.study import Study, study_markdown
from arc_force_control.analysis.tuning import (ARM_INCUMBENTS, ARM_SPACES, candidates, gains,
                                               refine, score)
from arc_force_control.core.plant.scara_simulate import Log
import numpy as np
import pytest


def _columns(n=1001, path=0.002, angle=0.01, e_f=0.5):
    t = np.linspace(0.0, 10.0, n)
    return {'t': t, 'path_error': np.full(n, path), 'orientation_error': np.full(n, angle),
            'e_f': np.where(t >= 8.0, e_f, 2.0 * e_f), 'f_n': np.full(n, -20.0),
            'tau1': np.sin(t), 'tau2': -3.0 * np.ones(n), 'saturated': np.zeros(n),
            'theta_hat': np.full(n, 0.0005), 'mu_hat': np.full(n, 0.2),
            'beta_hat1': np.full(n, 2.0)}


def _metrics(columns):
    return run_metrics(columns, robot='ur5e')


def test_the_metrics_of_known_signals():
    m = _metrics(_columns())
    assert m['rms_path_mm_final'] == pytest.approx(2.0)
    assert m['rms_orientation_deg_all'] == pytest.approx(math.degrees(0.01))
    assert m['rms_e_f_final'] == pytest.approx(0.5)
    assert m['max_e_f_all'] == pytest.approx(1.0)
    assert m['max_tau2'] == pytest.approx(3.0) and m['max_tau1'] <= 1.0
    assert m['contact_kept'] and m['final_k_e_hat'] == pytest.approx(2000.0)
    cols = _columns()
    cols['f_n'][500] = 0.0
    assert not _metrics(cols)['contact_kept']


def _result(path, angle, force, kept=True, stopped=0):
    return {'rms_path_mm_final': path, 'rms_orientation_deg_final': angle,
            'rms_e_f_final': force, 'contact_kept': kept, 'max_f_n': -20.0,
            'max_path_mm_all': 3.0, 'max_e_f_all': 2.0, 'saturated': 0, 'faults': 0,
            'stop_samples': stopped, 'ran_through': kept and not stopped,
            'final_k_e_hat': 2000.0, 'final_mu_hat': 0.2, 'final_mass_hat': 2.0}


def arm_study_markdown(results, duration, stops=None):
    """Return the study's markdown of the UR5e's ``results``, runs stopped with ``stops``."""
    logs = {k: Log({}, {'stop': (stops or {}).get(k, '')}) for k in results}
    study = Study(results, {'k_e': 2000.0, 'mu': 0.2, 'mass': 2.0}, None, logs)
    return study_markdown({'ur5e': study}, duration)


def test_the_claims_hold_and_fail_as_the_numbers_say():
    good = {('a1', 'arc'): _result(0.01, 0.003, 0.16),
            ('a1', 'drc'): _result(0.2, 0.05, 0.8),
            ('a2', 'arc'): _result(0.9, 0.3, 0.8),
            ('a2', 'drc'): _result(2.0, 2.5, 1.3),
            ('a2', 'ac'): _result(1.4, 0.4, 1.4)}
    assert all(c.confirmed for c in arm_claims('ur5e', good))
    text, ok = arm_study_markdown(good, 10.0)
    assert ok and '| a1 | ARC | 0.010 |' in text
    bad = dict(good)
    bad['a1', 'drc'] = _result(0.02, 0.05, 0.8)     # DRC's path not 3 times worse
    bad['a2', 'ac'] = _result(1.4, 0.2, 1.4)        # AC orients better on a2
    held = {c.text: c.confirmed for c in arm_claims('ur5e', bad)}
    assert not held["ur5e a1: ARC's final errors at most a third of DRC's"]
    assert not held['ur5e a2: ARC tracks best of ARC, DRC and AC (path, orientation, force)']
    assert not arm_study_markdown(bad, 10.0)[1]
    # a law the safety layer stopped tracked worse than any that ran through, whatever its
    # numbers; ARC stopped holds no claim
    stopped = dict(good)
    stopped['a2', 'ac'] = _result(0.1, 0.1, 0.1, stopped=4000)
    held = {c.text: (c.confirmed, c.evidence) for c in arm_claims('ur5e', stopped)}
    ok, fig = held['ur5e a2: ARC tracks best of ARC, DRC and AC (path, orientation, force)']
    assert ok and 'AC stopped by the safety layer (4000 samples)' in fig
    why = {('a2', 'ac'): 't = 0.2200 s: |qd6| = 3.2 rad/s exceeds'}
    assert 'Stopped by the safety layer (docs/arm.md, Safety), and why: a2 AC at t = 0.2200 s' \
        in arm_study_markdown(stopped, 10.0, why)[0]
    stopped['a1', 'arc'] = _result(0.01, 0.003, 0.16, stopped=10)
    held = {c.text: c.confirmed for c in arm_claims('ur5e', stopped)}
    assert not held['ur5e a1: ARC keeps contact throughout (plant truth), never faulted or '
                    'stopped']


def test_the_tuning_resolves_its_conveniences_and_draws_in_its_ranges():
    g = gains('arc', {**ARM_INCUMBENTS['arc'], 'compensator_omega': 30.0}, 'ur5e')
    assert g == {'d1': 10.0, 'd2': 0.01, 'omega_z': 40.0, 'omega_rs': 100.0, 'a_p': 0.0,
                 'b_p': 1.0, 'c_p': 900.0, 'd_p': 60.0, 'phi_z': 1500.0}
    assert gains('hybrid', {**ARM_INCUMBENTS['hybrid'], 'motion_omega': 20.0}, 'panda') == {
        'motion_kp': 400.0, 'motion_kd': 40.0, 'hybrid_force_kp': 1.0, 'hybrid_force_ki': 40.0,
        'hybrid_normal_damping': 60.0}
    assert gains('admittance', {**ARM_INCUMBENTS['admittance'], 'admittance_omega': 5.0},
                 'ur5e')['admittance_kd'] == 10.0
    for law, space in ARM_SPACES.items():
        cands = candidates(law, 16, 2026, robot='ur5e')
        assert cands[0] == ARM_INCUMBENTS[law] and len(cands) == 17
        for c in cands[1:] + refine(law, cands[3], 8, 2026, robot='ur5e'):
            for k, r in space.items():
                assert r.lo * (1 - 1e-3) <= c[k] <= r.hi * (1 + 1e-3), (law, k, c[k])
        # the same seed draws the same points (the tuning is reproducible), each arm its own
        assert candidates(law, 16, 2026, robot='ur5e') == cands
        assert candidates(law, 16, 2026, robot='panda')[1:] != cands[1:]
    assert score({'rms_path_mm': 1.0, 'rms_orientation_deg': 0.5, 'rms_e_f': 2.0},
                 'panda') == 3.5


def _cli(*args):
    return subprocess.run([sys.executable, '-m', 'arc_force_control.cli', *args],
                          capture_output=True, text=True, timeout=300)


def test_simulate_runs_an_arm_and_refuses_a_wrong_scenario():
    p = _cli('simulate', '--robot', 'panda', '--scenario', 'a2', '--duration', '0.5',
             '--set', 'mu=0.3', '--set', 'omega_z=30')
    assert p.returncode == 0, p.stderr
    assert 'PANDA A2 ARC: 251 samples' in p.stdout and '(kept)' in p.stdout
    p = _cli('simulate', '--robot', 'ur5e', '--scenario', 's1')
    assert p.returncode == 2 and "scenario 's1' is the SCARA's" in p.stderr
    p = _cli('simulate', '--scenario', 'a1')
    assert p.returncode == 2 and "scenario 'a1' is an arm's" in p.stderr
    p = _cli('simulate', '--robot', 'ur5e', '--duration', '0.1', '--set', 'k_zz=1')
    assert p.returncode == 2 and 'unknown arm parameter(s) k_zz' in p.stderr


def test_the_arm_study_command_writes_its_report_and_figures(tmp_path):
    p = _cli('arm-study', '--robot', 'ur5e', '--duration', '0.3', '--figures',
             str(tmp_path), '--out', str(tmp_path / 'study.md'))
    assert p.returncode == 0, p.stderr
    text = (tmp_path / 'study.md').read_text()
    assert '### ur5e' in text and '### Claims' in text
    names = sorted(f.name for f in tmp_path.glob('*.png'))
    assert names == sorted(f'arm_ur5e_{s}_{k}.png' for s in ('a1', 'a2')
                           for k in ('path', 'force', 'estimates', 'torques'))

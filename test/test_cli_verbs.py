"""
Every verb of ``arc-force-control`` for every robot, as a user types it.

``test_every_verb_on`` (mark ``verbs``, ``make test-verbs``) runs each verb for the SCARA, the
UR5e and the Panda as separate processes: ``simulate``, ``run`` recorded, ``analyze`` and
``replay`` of that bag, ``reproduce`` (short runs), ``sweep`` (one case), ``study`` (short
runs). ``tune`` runs its full budget for hours, so there it is the dispatch that is checked:
each robot reaches its own procedure with the options given. The default suite keeps the
checks that are the arm's own and quick: ``run --robot``, a sweep on the other arm, the
routing of ``--set`` and the refusals that name the right robot.
"""

import json
import os
from pathlib import Path
import subprocess
import sys

from arc_force_control import cli
import pytest

ROOT = Path(__file__).resolve().parents[1]
ROBOTS = ('scara', 'ur5e', 'panda')


def _cli(*args, timeout=300.0) -> subprocess.CompletedProcess:
    """Run ``arc-force-control args`` as a process, as a user would."""
    return subprocess.run([sys.executable, '-m', 'arc_force_control.cli', *args],
                          capture_output=True, text=True, timeout=timeout, cwd=ROOT,
                          env=dict(os.environ))


def _ok(p: subprocess.CompletedProcess) -> str:
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return p.stdout


def _tiny_sweep(tmp_path: Path, robot: str) -> Path:
    spec = tmp_path / f'{robot}_tiny.yaml'
    if robot == 'scara':
        spec.write_text('name: tiny\nscenario: s1\nduration: 0.3\ncontrollers: [arc]\n'
                        'design: grid\naxes:\n  k_e: {values: [1500.0]}\n')
    else:
        spec.write_text('name: tiny\nrobot: ur5e\nscenario: a1\nduration: 0.3\n'
                        'controllers: [arc]\ndesign: grid\naxes:\n  k_e: {values: [2000.0]}\n')
    return spec


@pytest.mark.verbs
@pytest.mark.parametrize('robot', ROBOTS)
def test_every_verb_on(robot, tmp_path):
    arm = robot != 'scara'
    scenario = 'a1' if arm else 's1'
    out = _ok(_cli('simulate', '--robot', robot, '--duration', '0.4', '--scenario', scenario))
    assert f'{scenario.upper()} ARC' in out and 'contact' in out
    bag = tmp_path / 'run.mcap'
    out = _ok(_cli('run', '--robot', robot, '--duration', '0.4', '--record', str(bag)))
    assert 'ROS' in out and bag.is_file()
    out = _ok(_cli('analyze', str(bag), '--out', str(tmp_path / 'analysis')))
    assert (tmp_path / 'analysis' / 'metrics.json').is_file()
    out = _ok(_cli('replay', str(bag), '--rate', '0'))
    assert 'messages published' in out
    # runs this short decide the claims for runs of 10 s: no, mostly; the exit says so (1)
    setting = 'force_lowpass=20.0' if arm else 'k_z=[200.0,400.0]'
    p = _cli('reproduce', '--robot', robot, '--duration', '0.3', '--jobs', '2', '--set',
             setting, '--out', str(tmp_path / 'reproduce'))
    assert p.returncode in (0, 1) and 'claims' in p.stderr, p.stderr[-3000:]
    assert json.loads((tmp_path / 'reproduce' / 'metrics.json').read_text())
    sweep = _tiny_sweep(tmp_path, robot)
    _ok(_cli('sweep', str(sweep), '--robot', robot, '--out', str(tmp_path / 'sweep'),
             '--quiet', '--workers', '1'))
    rows = (tmp_path / 'sweep' / 'results.csv').read_text().splitlines()
    assert len(rows) == 2 and (robot in rows[1] or not arm)
    study = _cli('study', '--robot', robot, '--duration', '0.3')
    assert study.returncode in (0, 1) and 'claim' in study.stdout.lower(), study.stderr[-2000:]


@pytest.mark.parametrize('robots', [['scara'], ['ur5e'], ['ur5e', 'panda']])
def test_tune_takes_each_robot_to_its_procedure(robots, monkeypatch, tmp_path):
    """The budget runs for hours: here the dispatch, with the options the user gave."""
    from arc_force_control.analysis import tuning
    calls = []
    best = {'candidate': 0, 'passed': 1, 'cases': 1, 'worst': 0.5}

    def fake_tune(mode, out, workers, progress=True, robot='scara', fixed=None):
        calls.append((robot, mode, str(out), workers, fixed))
        return best, {}, [{}]
    monkeypatch.setattr(tuning, 'tune', fake_tune)
    monkeypatch.setattr(tuning, 'tuning_markdown', lambda results: 'report')
    code = cli.main(['tune', '--robot', *robots, '--controller', 'hybrid',
                     '--out', str(tmp_path), '--workers', '3', '--set', 'k_e=6000'])
    assert code == 0
    best['passed'] = 0   # a chosen candidate that fails a case: exit 1, on every robot
    assert cli.main(['tune', '--robot', *robots, '--controller', 'hybrid',
                     '--out', str(tmp_path), '--workers', '3']) == 1
    calls = calls[:len(calls) // 2]
    assert calls == [(r, 'hybrid', str(tmp_path), 3, {'k_e': 6000}) for r in robots]


def test_study_takes_the_arms_to_their_study(monkeypatch):
    from arc_force_control.analysis import study
    seen = []

    def fake(duration=10.0, overrides=None, progress=None, robot='scara'):
        seen.append((robot, duration, overrides))
        return study.Study({}, {}, None, {})
    monkeypatch.setattr(study, 'run_study', fake)
    monkeypatch.setattr(study, 'study_markdown', lambda studies, d: ('tables', True))
    assert cli.main(['study', '--robot', 'panda', '--duration', '2']) == 0
    assert cli.main(['arm-study', '--robot', 'ur5e', 'panda', '--duration', '3']) == 0
    assert seen == [('panda', 2.0, None), ('ur5e', 3.0, None), ('panda', 3.0, None)]


@pytest.mark.parametrize('argv, message', [
    (['study', '--robot', 'scara', 'ur5e'], 'studied apart'),
    (['tune', '--robot', 'panda', '--controller', 'drc'], "run ARC's gains"),
    (['run', '--robot', 'ur5e', '--scenario', 's2'], "not the ur5e's"),
    (['run', '--robot', 'scara', '--scenario', 'a1'], "not the scara's"),
    (['run', '--robot', 'panda', '--set', 'no_such_parameter=1'], 'no parameter of the arm'),
    (['reproduce', '--robot', 'ur5e', '--set', 'mode=drc'], 'cannot change mode'),
    (['run', '--robot', 'ur5e', '--set', 'robot=panda'], 'robot: the arm is --robot'),
    (['run', '--robot', 'ur5e', '--set', 'publish_truth=false'], "the run's bag needs it"),
    (['reproduce', '--robot', 'panda', '--set', 'duration=3'], 'the run lasts --duration'),
    (['run', '--robot', 'panda', '--set', 'mode=ac'], 'the law is --controller'),
    (['sweep', str(ROOT / 'config' / 'sweeps' / 'default.yaml'), '--robot', 'panda'],
     "sweep of the scara's parameters"),
])
def test_a_verb_refuses_what_is_not_the_robot_s_with_the_reason(argv, message, capsys):
    assert cli.main(argv) == 2
    assert message in capsys.readouterr().err


def test_set_goes_to_the_arm_node_that_has_the_parameter():
    ctrl, sim = cli._arm_node_overrides(['force_lowpass=20', 'k_e=3000', 'payload_mass=1',
                                         'omega_z=25', 'plane_normal=[0, 0, 1]'])
    assert ctrl == {'force_lowpass': 20.0, 'omega_z': 25.0, 'plane_normal': [0.0, 0.0, 1.0]}
    assert sim == {'k_e': 3000.0, 'payload_mass': 1.0, 'plane_normal': [0.0, 0.0, 1.0]}


def test_run_on_an_arm_through_the_nodes_with_a_user_s_file_and_set(tmp_path):
    """``run --robot panda``: a user's parameter file and --set reach the nodes, as documented."""
    user = tmp_path / 'cell.yaml'
    user.write_text('arc_controller:\n  ros__parameters:\n    f_nd_offset: -15.0\n')
    bag = tmp_path / 'panda.mcap'
    out = _ok(_cli('run', '--robot', 'panda', '--duration', '0.6', '--params-file', str(user),
                   '--set', 'k_e=2500', '--record', str(bag)))
    assert out.startswith('PANDA A1 ARC (LOCK-STEP, ROS): 301 samples'), out
    from arc_force_control.analysis.bag import read_bag
    run = read_bag(str(bag), topics=()).run
    assert json.loads(run['arc_controller.f_nd_offset']) == -15.0
    assert json.loads(run['arc_sim.k_e']) == 2500.0


def test_a_sweep_spec_of_one_arm_runs_on_the_other(tmp_path):
    spec = _tiny_sweep(tmp_path, 'ur5e')
    _ok(_cli('sweep', str(spec), '--robot', 'panda', '--out', str(tmp_path / 'sweep'),
             '--quiet', '--workers', '1'))
    header, row = (tmp_path / 'sweep' / 'results.csv').read_text().splitlines()
    values = dict(zip(header.split(','), row.split(',')))
    assert values['robot'] == 'panda' and values['controller'] == 'arc'
    assert 'simulate --robot panda' in row


def test_run_takes_set_values_as_the_nodes_declare_them():
    """``--set k_z=[200,400]`` (YAML integers) is a double array to the SCARA's controller."""
    out = _ok(_cli('run', '--duration', '0.2', '--set', 'k_z=[200,400]', '--set', 'k_e=2000'))
    assert out.startswith('S1 ARC (LOCK-STEP, ROS)'), out
    ctrl, sim = cli._node_overrides(['k_z=[200,400]', 'k_e=2000', 'force_noise=1'])
    assert ctrl == {'k_z': [200.0, 400.0]} and type(ctrl['k_z'][0]) is float
    assert sim == {'k_e': 2000.0, 'force_noise': 1.0}

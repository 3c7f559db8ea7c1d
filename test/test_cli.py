"""The command line as a user runs it."""

import csv
import subprocess
import sys

REQUIRED = ('t,q1,q2,qd1,qd2,r_f,r_p,r_pd,r_pr,f_n,f_nd,f_nr,u_r1,u_r2,tau1,tau2,theta_hat,'
            'mu_hat,beta_hat1,beta_hat2,beta_hat3,vartheta_hat1,vartheta_hat2,vartheta_hat3')


def run(*args):
    return subprocess.run([sys.executable, '-m', 'arc_force_control.cli', *args],
                          capture_output=True, text=True, timeout=120)


def test_simulate_writes_the_trace(tmp_path):
    trace = tmp_path / 'out' / 's2_drc.csv'
    p = run('simulate', '--scenario', 's2', '--controller', 'drc', '--duration', '1',
            '--trace', str(trace))
    assert p.returncode == 0, p.stderr
    assert 'S2 DRC: 501 samples' in p.stdout and 'RMS    0-1 s' in p.stdout
    with open(trace) as f:
        rows = list(csv.reader(f))
    assert ','.join(rows[0]).startswith(REQUIRED)
    assert len(rows) == 502
    t = [float(r[0]) for r in rows[1:]]
    assert t[0] == 0.0 and abs(t[-1] - 1.0) < 1e-12 and abs(t[1] - 0.002) < 1e-12


def test_bad_parameter_is_a_clear_error_with_status_2():
    p = run('simulate', '--duration', '0.1', '--set', 'theta_min=0.005')
    assert p.returncode == 2
    assert 'theta_min = 0.005 must be < theta_max = 0.004' in p.stderr
    p = run('simulate', '--set', 'nope=1')
    assert p.returncode == 2 and 'unknown parameter(s) nope' in p.stderr


def test_help_lists_the_commands():
    p = run('--help')
    assert p.returncode == 0
    for command in ('simulate', 'study'):
        assert command in p.stdout
    p = run('simulate', '--help')
    assert '--trace' in p.stdout and '--scenario' in p.stdout


def test_reproduce_refuses_set_values_that_would_relabel_its_runs(capsys):
    """--set mode or scenario would run other laws or plants under Section IV's bag names."""
    from arc_force_control.cli import main
    assert main(['reproduce', '--set', 'mode=ac', '--out', 'unused']) == 2
    assert 'cannot change mode' in capsys.readouterr().err
    assert main(['reproduce', '--robot', 'ur5e', '--set', 'mode=drc', '--out', 'unused']) == 2
    assert 'cannot change mode' in capsys.readouterr().err


def test_each_verb_has_its_own_default_duration():
    """Give reproduce a duration by robot and the other verbs 10 s (one default leaked)."""
    from arc_force_control.cli import build_parser
    parser = build_parser()
    assert parser.parse_args(['reproduce']).duration is None
    for verb in ('simulate', 'run', 'study'):
        assert parser.parse_args([verb]).duration == 10.0, verb

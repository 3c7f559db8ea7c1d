"""The robustness sweep: designs, validation, resume, local pool and Dask alike, report."""

import contextlib
import io
import math
import shlex

from arc_force_control import cli
from arc_force_control.analysis.sweep import (case_command, load_spec, make_cases,
                                              run_case, run_sweep, spec_from_dict)
from arc_force_control.analysis.sweep_report import write_report
from arc_force_control.core.config.params import config_dir, ConfigError
import numpy as np
import pytest

SMALL = {'name': 'small', 'scenario': 's1', 'duration': 0.3, 'controllers': ['arc', 'hybrid'],
         'design': 'grid', 'axes': {'k_e': [2000.0, 8000.0], 'force_noise': [0.0, 1.0]}}
TIMING = ('wall',)


def _same(a: dict, b: dict) -> None:
    assert a.keys() == b.keys()
    for k in a:
        if k in TIMING:
            continue
        if isinstance(a[k], float) and math.isnan(a[k]):
            assert isinstance(b[k], float) and math.isnan(b[k]), k
        else:
            assert a[k] == b[k], (k, a[k], b[k])


def test_set_fixes_a_value_in_every_case_and_refuses_an_axis_or_an_unknown_name(tmp_path):
    """``sweep --set``: a value fixed in every case, checked as the spec's own fixed ones."""
    from arc_force_control.analysis.sweep import with_fixed
    import yaml
    path = tmp_path / 'small.yaml'
    path.write_text(yaml.safe_dump(SMALL))
    spec = with_fixed(load_spec(path), {'w_e': 3.0})
    cases = list(make_cases(spec))
    assert len(cases) == 8 and all(c['overrides']['w_e'] == 3.0 for c in cases)
    assert all('w_e=3.0' in case_command(c) for c in cases)
    with pytest.raises(ConfigError, match='k_e: is an axis of the sweep'):
        with_fixed(spec, {'k_e': 1.0})
    with pytest.raises(ConfigError, match='bogus: not a parameter'):
        with_fixed(spec, {'bogus': 1.0})


def test_a_grid_has_every_combination_for_every_controller():
    cases = make_cases(spec_from_dict(SMALL))
    assert len(cases) == 2 * 2 * 2 and len({c['case_id'] for c in cases}) == 8
    assert {(c['controller'], c['values']['k_e'], c['values']['force_noise']) for c in cases} \
        == {(m, k, n) for m in ('arc', 'hybrid') for k in (2000.0, 8000.0) for n in (0.0, 1.0)}


def test_a_latin_hypercube_puts_one_point_in_each_stratum_of_each_axis():
    spec = spec_from_dict({'design': 'lhs', 'cases': 40, 'seed': 3, 'controllers': ['arc'],
                           'axes': {'k_e': {'range': [500.0, 50000.0], 'scale': 'log'},
                                    'mu': {'range': [0.0, 0.6]},
                                    'force_delay_samples': {'range': [0, 3], 'integer': True}}})
    cases = make_cases(spec)
    assert len(cases) == 40
    k = np.array([c['values']['k_e'] for c in cases])
    mu = np.array([c['values']['mu'] for c in cases])
    strata_k = np.floor((np.log(k) - np.log(500.0)) / (np.log(100.0)) * 40).astype(int)
    strata_mu = np.floor(mu / 0.6 * 40).astype(int)
    assert sorted(strata_k) == list(range(40)) and sorted(strata_mu) == list(range(40))
    delays = {c['values']['force_delay_samples'] for c in cases}
    assert delays == {0, 1, 2, 3} and all(isinstance(d, int) for d in delays)
    assert make_cases(spec) == cases   # the seed fixes the design


def test_conveniences_resolve_to_plain_parameters():
    spec = spec_from_dict({**SMALL, 'axes': {'beta_scale': [2.0], 'force_bias': [1.5],
                                             'motion_omega': [100.0]}})
    over = make_cases(spec)[0]['overrides']
    assert over['beta'] == pytest.approx([2 * 5.1023, 2 * 0.7502, 2 * 1.03685])
    assert over['force_bias'] == [1.5, 1.5]
    assert over['motion_kp'] == 10000.0 and over['motion_kd'] == 200.0
    arc = make_cases(spec_from_dict({**SMALL, 'controllers': ['arc'], 'axes': {
        'k_z_scale': [2.0], 'k_rs_scale': [0.5], 'compensator_omega': [20.0]}}))[0]['overrides']
    assert arc['k_z'] == [400.0, 800.0] and arc['k_rs'] == [300.0, 300.0]
    assert (arc['a_p'], arc['b_p'], arc['c_p'], arc['d_p']) == (0.0, 1.0, 400.0, 40.0)


@pytest.mark.parametrize('raw, message', [
    ({'axes': {'stiffness': [1.0]}}, 'axes.stiffness: not a parameter'),
    ({'controllers': ['pid']}, "['pid'] not among"),
    ({'design': 'random'}, "'random' is not grid or lhs"),
    ({'design': 'lhs', 'cases': 10, 'axes': {'mu': {'range': [0.5, 0.1]}}}, 'low < high'),
    ({'design': 'lhs', 'axes': {'mu': {'range': [0.0, 0.5]}}}, 'cases: a positive integer'),
    ({'axes': {'k_e': [-5.0]}}, 'not a valid configuration'),
    ({'duration': 0}, 'duration'),
    ({'speed': 1}, 'unknown key(s) speed'),
])
def test_a_bad_spec_is_refused_with_the_reason(raw, message):
    with pytest.raises(ConfigError, match=None) as info:
        spec_from_dict(raw)
    assert message in str(info.value), str(info.value)


def test_the_default_spec_has_at_least_500_cases_and_a_command_delay_axis():
    spec = load_spec(config_dir() / 'sweeps' / 'default.yaml')
    assert len(make_cases(spec)) >= 500 and len(spec.controllers) == 6
    assert 'arc_paper' in spec.controllers
    delays = {c['values']['command_delay_samples'] for c in make_cases(spec)}
    assert delays == {0, 1}


def test_every_point_of_the_inside_spec_lies_inside_the_law_s_assumptions():
    from arc_force_control.analysis.feasibility import assumptions
    from arc_force_control.core.config.loading import load_run
    spec = load_spec(config_dir() / 'sweeps' / 'inside.yaml')
    cases = [c for c in make_cases(spec) if c['controller'] == 'arc_paper']
    assert len(cases) == spec.cases >= 60
    for case in cases:
        _, plant, ctrl = load_run('s1', 'arc', (), case['overrides'])
        assert assumptions(plant, ctrl) == '', case['values']
    values = [c['values'] for c in cases]
    assert {v['force_delay_samples'] for v in values} == {0, 1, 2}
    assert {v['command_delay_samples'] for v in values} == {0, 1}
    assert max(v['force_noise'] for v in values) > 1.9


def test_an_interrupted_sweep_resumes_without_rerunning_finished_cases(tmp_path):
    spec = spec_from_dict(SMALL)
    out = tmp_path / 'results.csv'
    full = run_sweep(spec, out, workers=1, progress=False)
    assert [r['index'] for r in full] == list(range(8))
    lines = out.read_text().splitlines()
    # an interruption: two rows finished, the third cut off mid-line
    out.write_text('\n'.join(lines[:3]) + '\n' + lines[3][:40])
    ran = []
    import arc_force_control.analysis.sweep as sweep

    def counting(case):
        ran.append(case['case_id'])
        return run_case(case)
    original = sweep.run_case
    sweep.run_case = counting
    try:
        again = run_sweep(spec, out, workers=1, progress=False)
    finally:
        sweep.run_case = original
    assert len(ran) == 6 and not set(ran) & {r['case_id'] for r in full[:2]}
    assert len(again) == 8
    for a, b in zip(full, again):
        _same(a, b)
    assert sum(1 for _ in out.open()) == 9   # the header and 8 rows: the cut line is gone


def test_two_local_workers_and_a_dask_cluster_give_the_same_rows(tmp_path):
    from dask.distributed import Client, LocalCluster
    spec = spec_from_dict(SMALL)
    one = run_sweep(spec, tmp_path / 'one.csv', workers=1, progress=False)
    two = run_sweep(spec, tmp_path / 'two.csv', workers=2, progress=False)
    from dask.distributed import get_task_stream
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        with get_task_stream(client) as stream:
            dask = run_sweep(spec, tmp_path / 'dask.csv', dask_address=client, progress=False)
        workers = set(cluster.scheduler_info['workers'])
    cases = make_cases(spec)
    ran = [t for t in stream.data if str(t['key']).startswith('run_case')]
    assert len(ran) == len(cases) == 8  # every case ran as a task on the cluster
    assert {t['worker'] for t in ran} <= workers
    assert [r['case_id'] for r in dask] == [r['case_id'] for r in one] \
        == [c['case_id'] for c in cases]
    for a, b, c in zip(one, two, dask, strict=True):
        _same(a, b)
        _same(a, c)


def test_a_rerun_takes_the_numbers_json_writes_and_agrees_with_a_row_of_stops(tmp_path):
    """1e-05 (no dot) must be a number; a row whose law stopped prints its own numbers."""
    spec = spec_from_dict({**SMALL, 'duration': 2.0, 'controllers': ['arc_paper'],
                           'axes': {'k_e': [700.0], 'gamma_theta': [1e-05]}})
    case = make_cases(spec)[0]
    row = run_case(case)
    assert row['stops'] == 1  # too soft to press 60 N within reach: the arm runs away
    command = case_command(case)
    assert '--set gamma_theta=1e-05' in command
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli.main(shlex.split(command)[1:]) == 0
    text = buf.getvalue()
    assert 'the law computed' in text and 'nan' not in text.lower()
    assert f'{row["rms_e_f"]:.3f} N' in text and f'{1e3 * row["rms_e_p"]:.3f} mm' in text


def test_resume_reruns_every_case_once_the_code_or_configuration_changed(
        tmp_path, monkeypatch):
    import arc_force_control.analysis.sweep as sweep
    spec = spec_from_dict({**SMALL, 'controllers': ['arc']})
    out = tmp_path / 'r.csv'
    first = run_sweep(spec, out, workers=1, progress=False)
    assert len(run_sweep(spec, out, workers=1, progress=False)) == 4  # nothing to rerun
    monkeypatch.setattr(sweep, 'code_fingerprint', lambda: 'changed')
    ran = []
    monkeypatch.setattr(sweep, 'run_case', lambda c: ran.append(c) or run_case(c))
    again = run_sweep(spec, out, workers=1, progress=False)
    assert len(ran) == 4 and len(again) == 4
    assert {r['case_id'] for r in again}.isdisjoint({r['case_id'] for r in first})


def test_a_row_reruns_alone_with_its_command(tmp_path):
    spec = spec_from_dict({**SMALL, 'axes': {'k_e': [3000.0], 'force_noise': [0.5],
                                             'force_delay_samples': [1]}})
    case = make_cases(spec)[0]
    row = run_case(case)
    argv = shlex.split(case_command(case))
    assert argv[0] == 'arc-force-control' and row['command'] == case_command(case)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert cli.main(argv[1:]) == 0
    text = buf.getvalue()
    assert f'{row["rms_e_f"]:.3f} N' in text and f'{1e3 * row["rms_e_p"]:.3f} mm' in text


def test_the_report_has_heat_maps_and_a_line_per_controller(tmp_path):
    spec = spec_from_dict(SMALL)
    rows = run_sweep(spec, tmp_path / 'r.csv', workers=1, progress=False)
    report = write_report(rows, tmp_path, ['k_e', 'force_noise'], spec.controllers, 'k_e',
                          'force_noise', 'small', log_axes=['k_e'])
    text = report.read_text()
    for name in ('heatmap_failed.png', 'heatmap_error.png'):
        assert (tmp_path / name).stat().st_size > 10_000 and name in text
    assert '| arc |' in text and '| hybrid |' in text


def test_a_spec_with_another_axis_appends_under_a_widened_header(tmp_path):
    out = tmp_path / 'results.csv'
    first = run_sweep(spec_from_dict({**SMALL, 'controllers': ['arc']}), out, workers=1,
                      progress=False)
    wider = spec_from_dict({**SMALL, 'controllers': ['arc'],
                            'axes': {**SMALL['axes'], 'force_delay_samples': [1]}})
    second = run_sweep(wider, out, workers=1, progress=False)
    from arc_force_control.analysis.sweep import read_results
    rows = {r['case_id']: r for r in read_results(out)}
    assert len(rows) == len(first) + len(second) == 8
    for r in first:   # the earlier rows keep their values under the wider header
        assert rows[r['case_id']]['rms_e_f'] == r['rms_e_f']
        assert rows[r['case_id']]['k_e'] == r['k_e']
    for r in second:
        assert rows[r['case_id']]['force_delay_samples'] == 1.0
        assert rows[r['case_id']]['rms_e_f'] == r['rms_e_f']


@pytest.mark.parametrize('path', sorted((config_dir() / 'sweeps').glob('*.yaml')),
                         ids=lambda p: p.stem)
def test_every_shipped_spec_is_valid(path):
    spec = load_spec(path)
    assert make_cases(spec) and (not spec.heatmap or len(spec.heatmap) == 2)


def test_feasibility_and_the_laws_assumptions_are_judged_from_the_case():
    from arc_force_control.analysis.feasibility import assumptions, feasibility
    from arc_force_control.core.config.loading import load_run, load_section
    from arc_force_control.core.config.params import ScaraLimitsConfig
    limits = load_section(ScaraLimitsConfig)
    for scenario in ('s1', 's2'):  # Section IV: feasible, inside every set and bound
        geometry, plant, ctrl = load_run(scenario, 'arc')
        assert feasibility(geometry, plant, ctrl, limits, 10.0) == ''
        assert assumptions(plant, ctrl) == ''
    # 500 N/m: pressing 60 N takes the tool 12 cm into the surface, beyond the 0.6 m reach
    geometry, plant, ctrl = load_run('s1', 'arc', overrides={'k_e': 500.0})
    assert 'from the base' in feasibility(geometry, plant, ctrl, limits, 4.0)
    assert 'k_e 500 outside [250' not in assumptions(plant, ctrl)  # 500 >= 1 / theta_max
    # the static torque: 60 N at the tool needs more than 10 N m on joint 1
    geometry, plant, ctrl = load_run('s1', 'arc')
    weak = ScaraLimitsConfig(torque_limits=(10.0, 100.0))
    assert 'on joint 1' in feasibility(geometry, plant, ctrl, weak, 4.0)
    # each set and bound on its own
    for over, text in (({'k_e': 8000.0}, 'k_e 8000'), ({'mu': 0.5}, 'mu 0.50'),
                       ({'beta': [20.0, 0.75, 1.0]}, 'beta'),
                       ({'w_e': 30.0}, 'dPhi_e/dt'), ({'disturbance_amplitude': 40.0}, '|f~|')):
        _, plant, ctrl = load_run('s1', 'arc', overrides=over)
        assert text in assumptions(plant, ctrl), over


def test_contact_is_scored_from_the_plant_and_the_rates_carry_their_intervals():
    from arc_force_control.analysis.sweep_report import split_table, wilson
    from arc_force_control.core.config.loading import load_run, load_safety, load_sensor
    from arc_force_control.core.plant.scara_simulate import simulate
    spec = spec_from_dict({**SMALL, 'duration': 2.0, 'controllers': ['arc'],
                           'axes': {'f_nd_offset': [-8.0], 'f_nd_amplitude': [15.0],
                                    'max_contact_force': [200.0]}})
    case = make_cases(spec)[0]
    row = run_case(case)
    geometry, plant, ctrl = load_run('s1', 'arc', (), case['overrides'])
    log = simulate(geometry, plant, ctrl, 2.0, load_safety((), case['overrides']),
                   load_sensor((), case['overrides']))
    off = np.asarray(log['in_contact']) == 0.0  # the plant's truth, not the controller's
    assert off.sum() > 50 and row['contact_lost_time'] == pytest.approx(0.002 * off.sum())
    assert row['failed'] == 1 and row['contact_kept'] == 0 and row['feasible'] == 1
    # Wilson's interval against its formula's known values
    assert wilson(0, 2) == pytest.approx((0.0, 0.6576), abs=1e-4)
    assert wilson(28, 78) == pytest.approx((0.2615, 0.4695), abs=1e-3)
    rows = [{'controller': 'arc', 'feasible': f, 'inside': i, 'failed': x}
            for f, i, x in ((1, 1, 0), (1, 0, 1), (1, 0, 0), (0, 0, 1))]
    (line,) = split_table(rows, ['arc'])
    assert line[1].startswith('0 of 1') and line[2].startswith('1 of 2')
    assert line[4] == '1 (1 failed)'


def test_a_row_says_when_the_case_failed_and_when_the_check_first_tripped():
    from arc_force_control.analysis.demos import known_robot
    from arc_force_control.core.config.loading import load_run, load_safety, load_sensor
    from arc_force_control.core.plant.scara_simulate import simulate
    spec = spec_from_dict({**SMALL, 'duration': 2.0, 'controllers': ['arc_paper'],
                           'axes': {'k_e': [700.0]}})
    case = make_cases(spec)[0]
    row = run_case(case)
    geometry, plant, ctrl = load_run('s1', 'arc', (), case['overrides'])
    log = simulate(geometry, plant, ctrl, 2.0, load_safety((), case['overrides']),
                   load_sensor((), case['overrides']))
    bad = (log['in_contact'] == 0.0) | (log['stop'] == 1.0)
    assert row['failed'] == 1 and row['failed_at'] == log['t'][np.argmax(bad)]
    ok = run_case(make_cases(spec_from_dict({**SMALL, 'duration': 0.5,
                                             'controllers': ['arc_paper'],
                                             'axes': {'k_e': [4000.0]}}))[0])
    assert ok['failed'] == 0 and math.isnan(ok['failed_at'])
    assert math.isnan(ok['certificate_first'])
    burst = {**known_robot(0.02, 5.0), 'disturbance_amplitude': 60.0, 'disturbance_start': 1.0}
    spec = spec_from_dict({'name': 'b', 'scenario': 's2', 'duration': 1.6,
                           'controllers': ['arc_paper'], 'fixed': burst,
                           'axes': {'seed': [1]}})
    tripped = run_case(make_cases(spec)[0])
    assert 1.0 <= tripped['certificate_first'] < 1.6


def test_the_report_s_tables_count_what_they_say():
    from arc_force_control.analysis.sweep_report import (bootstrap_median, certificate_table,
                                                         delay_table)
    m, lo, hi = bootstrap_median(list(range(1, 102)))
    assert m == 51 and lo < 51 < hi and hi - lo < 25
    from arc_force_control.analysis.sweep_report import _median_error
    few = [{'failed': 0, 'rms_e_f': 8.82}]
    assert _median_error(few) == '8.82 (n = 1)'   # no interval from a single case
    m2, lo2, hi2 = bootstrap_median(list(range(1, 102)) * 9)
    assert m2 == 51 and hi2 - lo2 < 0.5 * (hi - lo)   # more cases, a narrower interval
    nan = math.nan
    rows = [  # failed and flagged 0.2 s before; failed unflagged; kept with and without trips
        {'controller': 'arc', 'feasible': 1, 'inside': 1, 'failed': 1, 'failed_at': 1.0,
         'certificate_first': 0.8, 'certificate_held': 0.0, 'certificate_exceeded': 5},
        {'controller': 'arc', 'feasible': 1, 'inside': 0, 'failed': 1, 'failed_at': 1.0,
         'certificate_first': 1.5, 'certificate_held': 0.0, 'certificate_exceeded': 5},
        {'controller': 'arc', 'feasible': 1, 'inside': 1, 'failed': 0, 'failed_at': nan,
         'certificate_first': 2.0, 'certificate_held': 0.0, 'certificate_exceeded': 1},
        {'controller': 'arc', 'feasible': 1, 'inside': 0, 'failed': 0, 'failed_at': nan,
         'certificate_first': nan, 'certificate_held': 1.0, 'certificate_exceeded': 0},
        {'controller': 'hybrid', 'feasible': 1, 'inside': 1, 'failed': 0, 'failed_at': nan,
         'certificate_first': nan, 'certificate_held': nan, 'certificate_exceeded': 0}]
    (arc,) = certificate_table(rows, ['arc', 'hybrid'])
    assert arc[1].startswith('1 of 2') and arc[2] == '0.200'
    assert arc[3].startswith('1 of 1') and arc[4].startswith('0 of 1')
    for r, (fd, cd) in zip(rows, ((0, 0), (0, 1), (0, 1), (2, 0), (0, 1))):
        r.update(force_delay_samples=float(fd), command_delay_samples=float(cd))
    heads, table = delay_table(rows, ['arc', 'hybrid'])
    assert heads == ['force 0, command 0', 'force 0, command 1']   # inside only
    assert table == [['arc', '1 of 1', '0 of 1'], ['hybrid', '-', '0 of 1']]


def test_the_paired_comparison_and_the_conditions_count_what_they_say():
    from arc_force_control.analysis.sweep_report import conditions_table, mcnemar, paired_table
    from scipy.stats import binomtest
    for a, b in ((8, 0), (1, 11), (3, 0), (5, 5), (0, 0), (2, 9)):
        expected = binomtest(min(a, b), a + b, 0.5).pvalue if a + b else 1.0
        assert mcnemar(a, b) == pytest.approx(expected, rel=1e-12)

    def row(ctl, k_e, failed, why='', delay=0.0, at=math.nan):
        return {'controller': ctl, 'k_e': k_e, 'feasible': 1, 'failed': failed,
                'outside_why': why, 'command_delay_samples': delay, 'failed_at': at}
    stiff = 'k_e 9000 outside [250, 5000]'
    rows = [row('arc', 1000.0, 0), row('ac', 1000.0, 0),
            row('arc', 9000.0, 1, stiff, 1.0, 0.05), row('ac', 9000.0, 0, stiff, 1.0),
            row('arc', 2000.0, 1, 'vartheta = k_e beta outside its set', 0.0, 0.5),
            row('ac', 2000.0, 1, 'vartheta = k_e beta outside its set', 0.0, 0.2),
            row('ac', 3000.0, 1)]    # no arc row at this point: not paired
    for r, e in zip(rows, (1.0, 0.7, 2.0, 3.5, 1.0, 1.0, 1.0)):
        r['rms_e_f'] = e
    (ac,) = paired_table(rows, ['arc', 'ac'], ['k_e'])
    assert ac[:5] == ['ac', '3', '1', '1', '0']
    assert ac[6].startswith('-0.30 (') and ac[6].endswith(', 1 points')   # only 1000 N/m kept
    heads, table = conditions_table(rows, ['arc', 'ac'])
    assert heads == ['k_e in the set', 'k_e outside it', 'command delay 0', 'command delay 1',
                     'failures within 0.1 s']
    arc = table[0]
    assert arc[1].startswith('1 of 2') and arc[2].startswith('1 of 1')   # vartheta is not k_e
    assert arc[3].startswith('1 of 2') and arc[4].startswith('1 of 1') and arc[5] == '1 of 2'


def test_the_exact_gains_spec_runs_the_default_points_with_the_earlier_baseline_gains():
    from arc_force_control.analysis.tuning import gains, incumbent
    default = make_cases(load_spec(config_dir() / 'sweeps' / 'default.yaml'))
    exact = make_cases(load_spec(config_dir() / 'sweeps' / 'exact_sensor_gains.yaml'))
    points = {json_key(c['values']) for c in default}
    assert {json_key(c['values']) for c in exact} == points
    for c in exact:
        mode = c['controller']
        for name, value in gains(mode, incumbent(mode)).items():
            assert c['overrides'][name] == value, (mode, name)


def json_key(values: dict) -> str:
    import json
    return json.dumps(values, sort_keys=True)

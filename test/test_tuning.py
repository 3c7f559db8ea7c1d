"""
One tuning procedure for every law: the budget, the ranges, the profile and the choice.

The tuned gains the sweeps run are the ones the report says were chosen, and the baselines'
defaults in config/controller.yaml are theirs.
"""

import math
from pathlib import Path
import re

from arc_force_control.analysis.laws import law_gains, law_mode, LAWS, tuned_file
from arc_force_control.analysis.sweep import make_cases, run_case, spec_from_dict
from arc_force_control.analysis.tuning import (candidates, choose, evaluate, gains, GLOBAL,
                                               incumbent, LOCAL, LOCAL_SPAN, PROFILE,
                                               profile_cases, refine, SPACES, tune,
                                               write_gains)
from arc_force_control.core.config.loading import load_run
from arc_force_control.core.config.params import ConfigError, load_controller_config
import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_every_law_gets_the_same_budget_inside_its_stated_ranges():
    assert set(SPACES) == {'arc', 'drc', 'ac', 'hybrid', 'admittance'}
    for mode, space in SPACES.items():
        cands = candidates(mode)
        assert len(cands) == GLOBAL + 1
        assert cands[0] == incumbent(mode) and set(cands[0]) == set(space)
        for c in cands[1:]:
            assert set(c) == set(space)
            for name, r in space.items():
                assert r.lo * (1 - 1e-3) <= c[name] <= r.hi * (1 + 1e-3), (mode, name)
                assert r.why  # each range says why
        # a Latin hypercube: one candidate per stratum of each (log) axis
        for name, r in space.items():
            u = [(math.log(c[name]) - math.log(r.lo)) / (math.log(r.hi) - math.log(r.lo))
                 for c in cands[1:]]
            strata = sorted(min(GLOBAL - 1, int(x * GLOBAL + 1e-3)) for x in u)
            assert len(set(strata)) >= GLOBAL - 1, (mode, name)
        # the local stage: LOCAL points in the box around the best, inside the ranges
        for best in (cands[1], {k: r.lo for k, r in space.items()}):
            near = refine(mode, best)
            assert len(near) == LOCAL and near != refine(mode, cands[2])
            for c in near:
                for name, r in space.items():
                    span = math.log(r.hi / r.lo)
                    assert r.lo * (1 - 1e-3) <= c[name] <= r.hi * (1 + 1e-3)
                    assert abs(math.log(c[name] / best[name])) <= 2 * LOCAL_SPAN * span + 1e-3
    # ARC's incumbent is Section IV's gains, which config/controller.yaml keeps
    paper = load_controller_config()[1]
    g = gains('arc', incumbent('arc'))
    for name in ('d1', 'd2', 'k_z', 'k_rs', 'a_p', 'b_p', 'c_p', 'd_p', 'phi_z'):
        assert g[name] == pytest.approx(getattr(paper, name)), name
    # the baselines' incumbent is their earlier exact-sensor choice, whatever the defaults
    assert gains('hybrid', incumbent('hybrid')) == {
        'motion_kp': 250000.0, 'motion_kd': 1000.0, 'hybrid_force_kp': 40.0,
        'hybrid_force_ki': 3200.0, 'hybrid_normal_damping': 800.0}
    assert gains('admittance', incumbent('admittance')) == {
        'admittance_kp': 250000.0, 'admittance_kd': 1000.0, 'admittance_mass': 1.0,
        'admittance_damping': 5.0}


def test_the_profile_is_the_sensing_a_real_arm_has():
    assert {(fd, cd) for _, fd, cd in PROFILE} == {(fd, cd) for fd in (0, 1, 2)
                                                   for cd in (0, 1)}
    assert {s for s, _, _ in PROFILE} == {'s1', 's2'}
    cases = profile_cases('hybrid', candidates('hybrid')[:2])
    assert len(cases) == 2 * len(PROFILE) and len({c['case_id'] for c in cases}) == len(cases)
    for c in cases:
        o = c['overrides']
        assert o['force_noise'] > 0 and o['force_bias'][0] != 0.0
        # the candidate's gains are resolved to parameters the controller takes
        load_run(c['scenario'], 'hybrid', (), o)
        assert o['motion_kd'] == pytest.approx(2.0 * math.sqrt(o['motion_kp']), rel=1e-5)


def test_the_choice_is_the_fewest_failures_then_the_least_worst_case():
    def rows(i, failed, scores):
        return [{'candidate': i, 'failed': f, 'saturated': 0, 'rms_e_p': 0.0,
                 'rms_e_f': s} for f, s in zip(failed, scores)]
    summary = evaluate(rows(0, [0, 1], [1.0, 1.0]) + rows(1, [0, 0], [5.0, 9.0])
                       + rows(2, [0, 0], [8.0, 6.0]))
    assert [s['passed'] for s in summary] == [1, 2, 2]
    assert choose(summary)['candidate'] == 2   # worst 8 beats worst 9; 0 failed one
    sat = evaluate([{'candidate': 0, 'failed': 0, 'saturated': 3, 'rms_e_p': 0.0,
                     'rms_e_f': 1.0}])
    assert sat[0]['passed'] == 0   # a saturating candidate does not pass


def test_a_tuning_run_resumes_and_writes_a_parameter_file_the_law_loads(tmp_path):
    best, summary, cands = tune('ac', tmp_path, workers=1, progress=False, sizes=(1, 1),
                                duration=0.1)
    assert len(summary) == len(cands) == 3 and all(s['cases'] == len(PROFILE) for s in summary)
    lines = (tmp_path / 'tune_ac.csv').read_text().splitlines()
    assert len(lines) == 1 + 3 * len(PROFILE)
    again = tune('ac', tmp_path, workers=1, progress=False, sizes=(1, 1), duration=0.1)
    assert (tmp_path / 'tune_ac.csv').read_text().splitlines() == lines   # nothing rerun
    assert again[0]['candidate'] == best['candidate']
    path = write_gains('ac', cands[best['candidate']], path=tmp_path / 'ac.yaml')
    text = path.read_text()
    assert 'arc_controller:' in text and 'mode: ac' in text
    import yaml
    params = yaml.safe_load(text)['/**/arc_controller']['ros__parameters']
    expected = gains('ac', cands[best['candidate']])
    assert {k: v for k, v in params.items() if k != 'mode'} == expected
    load_run('s1', 'ac', (), expected)


def test_the_sweeps_run_the_tuned_gains_and_arc_paper_the_paper_s():
    assert law_mode('arc_paper') == 'arc' and law_gains('arc_paper') == {}
    with pytest.raises(ConfigError, match='not one of'):
        law_mode('pid')
    spec = spec_from_dict({'name': 't', 'duration': 0.1, 'controllers': list(LAWS),
                           'axes': {'k_e': [3000.0]}})
    cases = {c['controller']: c for c in make_cases(spec)}
    for label in LAWS:
        mode = law_mode(label)
        assert cases[label]['mode'] == mode
        assert f'--controller {mode} ' in run_case(cases[label])['command']
        if label != 'arc_paper':
            assert tuned_file(mode).is_file()
            for name, value in law_gains(label).items():
                assert cases[label]['overrides'][name] == value
    # an axis overrides a tuned gain
    over = make_cases(spec_from_dict({'name': 't', 'controllers': ['hybrid'],
                                      'axes': {'hybrid_force_ki': [123.0]}}))[0]['overrides']
    assert over['hybrid_force_ki'] == 123.0


def test_the_tuning_report_names_the_gains_the_files_hold():
    """docs/tuning.md's chosen gains are config/tuned/*.yaml's and the baselines' defaults."""
    text = (ROOT / 'docs' / 'tuning.md').read_text()
    ctrl = load_controller_config()[1]
    for mode in SPACES:
        section = text.split(f'\n## {mode}\n', 1)[1].split('\n## ', 1)[0]
        chosen = re.search(r'^Chosen \(candidate (\d+)\): (.*)$', section, re.M)
        assert chosen, mode
        stated = dict(re.findall(r'`(\w+): ([^`]+)`', chosen.group(2)))
        held = law_gains(mode)
        assert set(stated) == set(held), mode
        for name, value in held.items():
            values = value if isinstance(value, list) else [value]
            shown = [float(x) for x in stated[name].strip('[]').split(',')]
            assert shown == pytest.approx(values, rel=1e-3), (mode, name)
            if mode in ('hybrid', 'admittance'):   # the nodes' defaults: both baselines'
                assert getattr(ctrl, name) == pytest.approx(value, rel=1e-12), name


def test_set_runs_every_profile_case_with_a_value_the_procedure_does_not_own(tmp_path):
    """``tune --set``: in every case's overrides; a tuned gain or the profile's is refused."""
    from arc_force_control.analysis.tuning import profile_cases, tune
    cases = profile_cases('arc', candidates('arc', 2), fixed={'k_e': 6000.0})
    assert cases and all(c['overrides']['k_e'] == 6000.0 for c in cases)
    for owned in ({'k_z': [300.0, 400.0]}, {'force_delay_samples': 2}):
        with pytest.raises(ConfigError, match='the tuning procedure sets it'):
            tune('arc', tmp_path, sizes=(1, 0), fixed=owned, progress=False)
    with pytest.raises(ConfigError, match='tune --set bogus: not a parameter'):
        tune('arc', tmp_path, sizes=(1, 0), fixed={'bogus': 1.0}, progress=False)

"""The claims can fail: each reworked claim turns on its evidence, and the verdict counts."""

import copy
from pathlib import Path

from arc_force_control.analysis.claims import BASES, check_claims, EXPECTED_CLAIMS
from arc_force_control.analysis.report import interpretation
from arc_force_control.cli import _report_verdict
from arc_force_control.core.config.loading import load_run
import pytest


def _claim(claims, start):
    found = [c for c in claims if c.text.startswith(start)]
    assert len(found) == 1, start
    return found[0]


def test_every_claim_names_its_basis(study):
    results, truth, bounds, _ = study
    claims = check_claims(results, truth, bounds)
    assert len(claims) == EXPECTED_CLAIMS
    assert {c.basis for c in claims} == set(BASES)
    project = [c.text for c in claims if c.basis == 'project']
    assert any('<= 1 mm' in t for t in project) and any('3 x' in t for t in project)


def test_the_estimates_claim_separates_s2_ac_from_s1_ac_and_from_arc(study):
    """S1 AC's estimates leave Omega too: as S2 AC's, they do not make the claim."""
    results, truth, bounds, _ = study
    text = "AC's estimates go wrong"
    assert _claim(check_claims(results, truth, bounds), text).confirmed
    as_s1 = dict(results)
    as_s1['s2', 'ac'] = results['s1', 'ac']
    assert not _claim(check_claims(as_s1, truth, bounds), text).confirmed
    arc_as_ac = dict(results)
    arc_as_ac['s2', 'arc'] = results['s2', 'ac']
    assert not _claim(check_claims(arc_as_ac, truth, bounds), text).confirmed
    no_bounds = {k: {n: v for n, v in m.items() if not n.startswith('excursion')}
                 for k, m in results.items()}
    assert not _claim(check_claims(no_bounds, truth, bounds), text).confirmed


def test_the_transient_claim_turns_on_the_force_error_too(study):
    results, truth, bounds, _ = study
    text = 'ARC has the better transient'
    assert _claim(check_claims(results, truth, bounds), text).confirmed
    swapped = dict(results)
    swapped['s1', 'arc'], swapped['s1', 'ac'] = results['s1', 'ac'], results['s1', 'arc']
    assert not _claim(check_claims(swapped, truth, bounds), text).confirmed
    force_only = copy.deepcopy(dict(results))
    force_only['s1', 'arc']['iae_e_f_first'] = results['s1', 'ac']['iae_e_f_first'] * 1.01
    assert not _claim(check_claims(force_only, truth, bounds), text).confirmed


def test_the_worst_force_tracking_claim_can_fail(study):
    results, truth, bounds, _ = study
    text = 'AC has the worst force tracking'
    swapped = dict(results)
    swapped['s2', 'ac'], swapped['s2', 'drc'] = results['s2', 'drc'], results['s2', 'ac']
    assert not _claim(check_claims(swapped, truth, bounds), text).confirmed


def test_a_report_short_of_claims_fails_the_reproduction(study, tmp_path):
    results, truth, bounds, _ = study
    claims = check_claims(results, truth, bounds)
    report = {'claims': claims, 'figures': [], 'report': '', 'summary': ''}
    assert _report_verdict(report, Path(tmp_path), 6, 0.0) == 0
    for fewer in ([], claims[:-1]):
        assert _report_verdict({**report, 'claims': fewer}, Path(tmp_path), 6, 0.0) == 1
    failing = [claims[0].__class__(**{**vars(claims[0]), 'confirmed': False})] + claims[1:]
    assert _report_verdict({**report, 'claims': failing}, Path(tmp_path), 6, 0.0) == 1


@pytest.mark.parametrize('change, text', [
    ({'filter_omega': 7.0}, 'critically damped filter (7 rad/s)'),
    ({'disturbance_bound': 33.0}, 'a 33 N disturbance bound'),
    ({'k_z': (150.0, 250.0)}, 'K_z = [150.0, 250.0] N s/m alone where ARC and DRC have K_z + '
                              'K_rs = [750.0, 850.0]'),
])
def test_the_interpretation_comes_from_the_run_parameters(change, text):
    _, plant, ctrl = load_run('s2', 'arc')
    assert text in interpretation(ctrl.replace(**change), plant)
    assert '(S2 30 N)' in interpretation(ctrl, plant)
    _, plant1, _ = load_run('s1', 'arc')
    assert '(S1 0 N, S2 30 N)' in interpretation(ctrl, {'s1': plant1, 's2': plant})
    assert '4 ms sample' in interpretation(ctrl.replace(sample_period=0.004), plant)


def test_a_bag_without_a_node_s_parameters_decides_no_claim():
    """The recorder's 'node.error' (a service that never answered) is not filled by defaults."""
    import json
    from arc_force_control.analysis.report import configs_from_metadata, MissingParameters
    from arc_force_control.core.config.params import ControllerConfig, PlantConfig, specs
    meta = {f'arc_controller.{k}': json.dumps(list(v) if isinstance(v, tuple) else v)
            for k, v in vars(ControllerConfig()).items() if k in specs(ControllerConfig)}
    meta.update({f'arc_sim.{k}': json.dumps(list(v) if isinstance(v, tuple) else v)
                 for k, v in vars(PlantConfig()).items() if k in specs(PlantConfig)})
    ctrl, plant = configs_from_metadata(meta)
    assert ctrl == ControllerConfig() and plant == PlantConfig()
    # a bag recorded when the SCARA's sim node was scara_sim is read as it was
    old = {k.replace('arc_sim.', 'scara_sim.', 1): v for k, v in meta.items()}
    assert configs_from_metadata(old) == (ControllerConfig(), PlantConfig())
    sim_lost = {k: v for k, v in meta.items() if not k.startswith('arc_sim.')}
    with pytest.raises(MissingParameters, match='no parameters of arc_sim recorded'):
        configs_from_metadata({**sim_lost, 'arc_sim.error': 'get_parameters did not answer'})
    with pytest.raises(MissingParameters, match='none in the bag'):
        configs_from_metadata(sim_lost)
    # and analyze_bags decides no claim while one bag is such
    from arc_force_control.analysis.report import claims_decidable
    six = {(s, m): {} for s in ('s1', 's2') for m in ('arc', 'drc', 'ac')}
    assert claims_decidable(six, {'theta': 0.25}, [])
    assert not claims_decidable(six, {'theta': 0.25}, ['s1_ac.mcap'])
    assert not claims_decidable({k: v for k, v in six.items() if k != ('s2', 'ac')},
                                {'theta': 0.25}, [])
    assert not claims_decidable(six, None, [])

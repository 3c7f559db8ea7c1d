"""The closed loop against the paper's claims and the acceptance numbers, 10 s runs offline."""

from arc_force_control.analysis.claims import check_claims, EXPECTED_CLAIMS
from arc_force_control.core.config.loading import load_run
from arc_force_control.core.plant.scara_simulate import CERTIFICATE_COLUMNS, TRACE_COLUMNS
import numpy as np
import pytest


def test_every_claim_of_section_iv_is_confirmed(study):
    results, truth, bounds, _ = study
    claims = check_claims(results, truth, bounds)
    assert len(claims) == EXPECTED_CLAIMS
    failed = [f'{c.scenario}: {c.text} ({c.evidence})' for c in claims if not c.confirmed]
    assert not failed, '\n'.join(failed)


def test_acceptance_numbers(study):
    r = study[0]
    for key, m in r.items():
        assert m['max_f_n'] < 0, key
        assert m['chatter_u_r1'] < 0.02 and m['chatter_u_r2'] < 0.02, key
    arc, drc, ac = r['s1', 'arc'], r['s1', 'drc'], r['s1', 'ac']
    assert arc['rms_e_p_final'] <= 1e-3 and arc['rms_e_f_final'] <= 1.0
    assert drc['rms_e_p_final'] >= 3 * arc['rms_e_p_final']
    assert drc['rms_e_f_final'] >= 3 * arc['rms_e_f_final']
    for err in ('e_p', 'e_f'):
        assert ac[f'rms_{err}_final'] < drc[f'rms_{err}_final']
        key = f'rms_{err}_final'
        assert r['s2', 'arc'][key] < min(r['s2', 'drc'][key], r['s2', 'ac'][key])


def test_arc_estimates_stay_in_their_projection_sets(study):
    _, _, bounds, logs = study
    from arc_force_control.core.law.projection import outer_bounds
    c = load_run('s1', 'arc')[2]
    for scenario in ('s1', 's2'):
        log = logs[scenario, 'arc']
        lo, hi = outer_bounds(c.theta_n, c.w_theta, c.eps_theta)
        assert np.all((log['theta_hat'] >= lo) & (log['theta_hat'] <= hi))
        for name, (lo, hi) in bounds.items():
            if name != 'theta_hat':
                assert np.all((log[name] >= lo) & (log[name] <= hi)), name


def test_arc_v_stays_small_without_uncertain_nonlinearities(study):
    """
    Theorem 1: V stays bounded and settles below its early peak (S1).

    V(t) <= eps / lambda_V (1 - exp(-lambda_V t)) (63); the log's V uses the estimates in place
    of the unknown K_f and beta, so we check boundedness and decay, not the constant.
    """
    log = study[3]['s1', 'arc']
    v = log['V']
    assert np.all(np.isfinite(v)) and v[0] < 1e-20
    early = v[log['t'] <= 1.0].max()
    assert v[log['t'] >= 8.0].max() < early


def test_trace_has_every_required_column(study):
    log = study[3]['s2', 'ac']
    assert len(log) == 5001
    for name in TRACE_COLUMNS:
        if name in CERTIFICATE_COLUMNS:  # AC has no guarantee to check
            assert np.all(np.isnan(log[name])), name
        else:
            assert np.all(np.isfinite(log[name])), name
    arc = study[3]['s2', 'arc']  # the certificate's columns, as on the node's internals
    assert np.all(np.isfinite(arc['V_bound'])) and np.all(arc['V_margin'] >= 0.0)
    assert set(np.unique(arc['certificate'])) == {1.0}


@pytest.mark.parametrize('scenario', ['s1'])
def test_exact_estimates_track_the_filtered_trajectories(scenario):
    """
    Theorem 1 with theta~ = beta~ = mu~ = vartheta~ = 0 and no uncertain nonlinearity.

    Then dV/dt <= -lambda_V V and V(0) = 0, so V = 0: the robot follows r_pr and f_nr exactly,
    up to the 2 ms sampling. The frozen law (DRC) with the true values must track them far
    better than any run with wrong estimates, which checks every model term of (44) at once.
    """
    from arc_force_control.core.plant.scara_simulate import simulate
    geometry, plant, ctrl = load_run(scenario, 'drc')
    k_e = plant.k_e
    exact = ctrl.replace(theta_hat0=1 / k_e, beta_hat0=plant.beta, mu_hat0=plant.mu,
                         vartheta_hat0=tuple(k_e * b for b in plant.beta))
    log = simulate(geometry, plant, exact, 3.0)
    assert np.max(np.abs(log['e_p_r'])) < 2e-4       # m, against r_pr (ARC: 4 mm)
    assert np.max(np.abs(log['e_f_r'])) < 0.05       # N, against f_nr (peak 15 N error at 0)

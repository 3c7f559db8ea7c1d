"""Metrics on hand-built signals with known answers."""

from arc_force_control.analysis.metrics import (chattering_ratio, high_frequency_rms, peak,
                                                rms, run_metrics, window)
import numpy as np
import pytest

T = 0.002
t = np.arange(0, 10 + T / 2, T)


def test_rms_and_peak_of_a_sine():
    x = 3.0 * np.sin(2 * np.pi * t)
    assert rms(x) == pytest.approx(3 / np.sqrt(2), rel=1e-3)
    assert peak(x) == pytest.approx(3.0, rel=1e-6)
    assert np.isnan(rms(np.array([])))


def test_window_is_closed():
    w = window(t, 8.0, 10.0)
    assert t[w][0] == pytest.approx(8.0) and t[w][-1] == pytest.approx(10.0)
    assert w.sum() == 1001


def test_high_frequency_rms_separates_bands():
    low = 100.0 * np.sin(2 * np.pi * 5 * t)
    high = 2.0 * np.sin(2 * np.pi * 100 * t)
    assert high_frequency_rms(low + high, T, 50.0) == pytest.approx(2 / np.sqrt(2), rel=1e-2)
    # 50.01 periods in the window: the leakage above 50 Hz stays below 0.1 % of the peak
    assert high_frequency_rms(low, T, 50.0) < 1e-3 * 100.0
    # end points that differ (a ramp) add no spurious high-frequency power
    assert high_frequency_rms(low + 30.0 * t, T, 50.0) < 1e-3 * 100.0
    assert chattering_ratio(low + high, T) == pytest.approx(np.sqrt(2) / 102, rel=2e-2)
    # a bang-bang (chattering) signal has most of its power high up
    assert chattering_ratio(np.sign(np.sin(2 * np.pi * 125 * t + 0.1)), T) > 0.5


def test_run_metrics_on_a_built_log():
    e_p = np.where(t < 8, 0.01, 0.001)
    log = {'t': t, 'e_p': e_p, 'e_f': -2.0 * np.ones_like(t), 'f_n': -20 + 0 * t,
           'u_r1': 10 * np.sin(2 * np.pi * t), 'u_r2': -50 + 0 * t}
    for name in ('theta_hat', 'beta_hat1', 'beta_hat2', 'beta_hat3', 'mu_hat',
                 'vartheta_hat1', 'vartheta_hat2', 'vartheta_hat3'):
        log[name] = np.linspace(0, 1, t.size)
    m = run_metrics(log)
    assert m['rms_e_p_final'] == pytest.approx(0.001)
    assert m['max_e_p_all'] == pytest.approx(0.01)
    assert m['rms_e_f_all'] == pytest.approx(2.0)
    assert m['max_u_r2'] == 50 and m['max_f_n'] == -20 and m['contact_kept'] == 1.0
    assert m['final_mu_hat'] == 1.0
    assert m['chatter_u_r1'] < 1e-3


def test_chattering_is_not_measured_on_internals_too_sparse_to_show_it():
    """At 20 ms (internals on every 10th sample) 50 Hz is above Nyquist: NaN, not 0."""
    t = np.arange(0.0, 2.0, 0.002)
    u = np.sin(2 * np.pi * 2 * t) + 0.2 * np.sin(2 * np.pi * 120 * t)
    assert chattering_ratio(u, 0.002) > 0.1
    assert np.isnan(chattering_ratio(u[::10], 0.02))
    assert np.isnan(chattering_ratio(u[::5], 0.01))   # Nyquist exactly at the cutoff

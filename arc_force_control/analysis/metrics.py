"""
Pure metrics of a run: arrays in, numbers out.

Errors are against the desired trajectories: e_p = r_p - r_pd [m], e_f = f_n - f_nd [N].
Windows are closed intervals of time [s]: ``all`` the whole run, ``final`` its last
FINAL_SPAN seconds (8-10 s of a 10 s run), ``first`` its first second.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

__all__ = ['rms', 'peak', 'iae', 'window', 'high_frequency_rms', 'chattering_ratio',
           'excursion', 'run_metrics', 'ESTIMATES', 'FINAL_SPAN', 'windows',
           'period_statistics']

FINAL_SPAN = 2.0
ESTIMATES = ('theta_hat', 'beta_hat1', 'beta_hat2', 'beta_hat3', 'mu_hat', 'vartheta_hat1',
             'vartheta_hat2', 'vartheta_hat3')


def rms(x: np.ndarray) -> float:
    """
    Root mean square over the finite samples; NaN if there are none.

    A sample the safety layer answered without the law (the safe command, the stop) has
    NaN internals: the errors are those of the samples the law computed.
    """
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x * x))) if x.size else float('nan')


def peak(x: np.ndarray) -> float:
    """Return max |x| over the finite samples; NaN if there are none."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    return float(np.max(np.abs(x))) if x.size else float('nan')


def iae(t: np.ndarray, x: np.ndarray) -> float:
    """Integral of |x| over t by the trapezoidal rule, over the intervals with finite ends."""
    t, x = np.asarray(t, dtype=float), np.abs(np.asarray(x, dtype=float))
    if t.size < 2:
        return 0.0
    parts = 0.5 * (x[1:] + x[:-1]) * np.diff(t)
    return float(np.sum(parts[np.isfinite(parts)]))


def excursion(t: np.ndarray, x: np.ndarray, lo: float, hi: float) -> float:
    """
    How far and how long x leaves [lo, hi]: integral of dist(x, [lo, hi]) / (hi - lo) dt [s].

    0 while x stays inside; one second spent a whole width outside counts 1.
    """
    x = np.asarray(x, dtype=float)
    d = (np.maximum(lo - x, 0.0) + np.maximum(x - hi, 0.0)) / (hi - lo)
    return iae(t, d)


def window(t: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Boolean mask of lo <= t <= hi (with a tolerance of 1e-9 s for sampled times)."""
    t = np.asarray(t, dtype=float)
    return (t >= lo - 1e-9) & (t <= hi + 1e-9)


def high_frequency_rms(x: np.ndarray, sample_period: float, cutoff_hz: float) -> float:
    """
    RMS of the part of x above ``cutoff_hz``: FFT, zero the bins below, inverse FFT.

    The line through the first and last samples is removed first, so that the periodic
    extension the FFT assumes has no jump (which would add spurious high-frequency power).
    """
    x = np.asarray(x, dtype=float)
    if x.size > 1:
        x = x - np.linspace(x[0], x[-1], x.size)
    spectrum = np.fft.rfft(x)
    freqs = np.fft.rfftfreq(x.size, d=sample_period)
    spectrum[freqs < cutoff_hz] = 0.0
    return rms(np.fft.irfft(spectrum, n=x.size))


def chattering_ratio(x: np.ndarray, sample_period: float, cutoff_hz: float = 50.0) -> float:
    """
    RMS of x above ``cutoff_hz`` divided by its peak |x|; NaN when x is sampled too slowly.

    The claims read a ratio below 0.02 as no chattering (a threshold of this project). A
    series whose Nyquist frequency is not above the cutoff (internals recorded on every 10th
    2 ms sample: 25 Hz) cannot show what lies above it (it folds below): not measured.
    """
    if 0.5 / sample_period <= cutoff_hz:
        return float('nan')
    p = peak(x)
    return high_frequency_rms(x, sample_period, cutoff_hz) / p if p > 0 else 0.0


def windows(t_end: float) -> dict[str, tuple[float, float]]:
    """Return the metric windows of a run ending at ``t_end`` [s], by name."""
    return {'all': (0.0, t_end), 'final': (max(0.0, t_end - FINAL_SPAN), t_end),
            'first': (0.0, min(1.0, t_end))}


def run_metrics(log: Mapping[str, np.ndarray], sample_period: float | None = None,
                bounds: Mapping[str, tuple[float, float]] | None = None) -> dict:
    """
    Compute the metrics of one run from its columns (t, e_p, e_f, f_n, u_r1, u_r2, estimates).

    Returns a flat dict of floats: ``rms_e_p_all``, ``max_e_p_final``, ``rms_e_f_first``,
    ``iae_e_f_first`` (integral of |e_f| over the window), ..., ``t_end`` and ``final_from``
    (the windows), ``max_f_n`` (the contact margin: negative means contact was kept),
    ``max_u_r1``, ``chatter_u_r1``, ``final_<estimate>``, ``min_<estimate>``,
    ``max_<estimate>``; with ``bounds`` (the sets Omega, estimate -> (min, max)) also
    ``excursion_<estimate>`` (see :func:`excursion`) and their sum ``excursion``.
    """
    t = np.asarray(log['t'], dtype=float)
    if sample_period is None:
        sample_period = float(np.median(np.diff(t)))
    wins = windows(float(t[-1]))
    out: dict[str, float] = {'t_end': wins['all'][1], 'final_from': wins['final'][0]}
    for name, (lo, hi) in wins.items():
        w = window(t, lo, hi)
        for err in ('e_p', 'e_f'):
            x = np.asarray(log[err], dtype=float)[w]
            out[f'rms_{err}_{name}'] = rms(x)
            out[f'max_{err}_{name}'] = peak(x)
            out[f'iae_{err}_{name}'] = iae(t[w], x)
    out['law_samples'] = float(np.count_nonzero(np.isfinite(np.asarray(log['e_f'], float))))
    f_n = np.asarray(log['f_n'], dtype=float)
    f_n = f_n[np.isfinite(f_n)]
    out['max_f_n'] = float(np.max(f_n)) if f_n.size else float('nan')
    out['contact_kept'] = float(f_n.size > 0 and np.all(f_n < 0.0))
    for u in ('u_r1', 'u_r2'):
        x = np.asarray(log[u], dtype=float)
        out[f'max_{u}'] = peak(x)
        # the samples the law did not compute count as zero input, as in the sweep
        out[f'chatter_{u}'] = chattering_ratio(np.nan_to_num(x), sample_period)
    for est in ESTIMATES:
        x = np.asarray(log[est], dtype=float)
        x = x[np.isfinite(x)]  # the last value the law had, and its range
        out[f'final_{est}'] = float(x[-1]) if x.size else float('nan')
        out[f'min_{est}'] = float(np.min(x)) if x.size else float('nan')
        out[f'max_{est}'] = float(np.max(x)) if x.size else float('nan')
    if bounds is not None:
        out['excursion'] = 0.0
        for est in ESTIMATES:
            out[f'excursion_{est}'] = excursion(t, log[est], *bounds[est])
            out['excursion'] += out[f'excursion_{est}']
    return out


def period_statistics(tick_ns, period_ns: int) -> dict:
    """
    Jitter of a periodic loop from the times of its ticks [ns].

    Returns the count of periods, the median, 99th percentile and largest |period - T| [s],
    and ``missed``: the sample slots in which the loop did not run, sum over periods of
    max(0, round(period / T) - 1).
    """
    t = np.asarray(tick_ns, dtype=np.int64)
    if t.size < 2:
        return {'periods': 0, 'p50_error': float('nan'), 'p99_error': float('nan'),
                'max_error': float('nan'), 'missed': 0}
    d = np.diff(t).astype(float)
    err = np.abs(d - period_ns) * 1e-9
    missed = int(np.sum(np.maximum(0, np.rint(d / period_ns) - 1)))
    return {'periods': int(d.size), 'p50_error': float(np.percentile(err, 50)),
            'p99_error': float(np.percentile(err, 99)), 'max_error': float(err.max()),
            'missed': missed}

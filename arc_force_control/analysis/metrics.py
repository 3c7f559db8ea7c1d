"""
Pure metrics of a run, on any robot: arrays in, numbers out.

Errors are against the desired trajectories: on the SCARA e_p = r_p - r_pd [m] and
e_f = f_n - f_nd [N]; on an arm, from the plant's truth, the path error (the distance on the
plane between the tool tip and the desired point) [mm], the orientation error (the angle of
R_0^T R, the tool against its start orientation) [deg] and f_n - f_nd [N]. Which errors, and
what else a run is scored by, is the robot's table (:mod:`.robots`). Windows are closed
intervals of time [s]: ``all`` the whole run, ``final`` its last FINAL_SPAN seconds (8-10 s
of a 10 s run), ``first`` its first second.
"""

from __future__ import annotations

import itertools
import math
from typing import Mapping

import numpy as np

from .robots import FINAL_SPAN, robot as robot_table, SCARA_ESTIMATES

__all__ = ['rms', 'peak', 'iae', 'window', 'high_frequency_rms', 'chattering_ratio',
           'excursion', 'run_metrics', 'ESTIMATES', 'FINAL_SPAN', 'windows', 'final_span_of',
           'period_statistics']

#: The SCARA's estimates, by column.
ESTIMATES = SCARA_ESTIMATES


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


def windows(t_end: float, final_span: float = FINAL_SPAN) -> dict[str, tuple[float, float]]:
    """Return the metric windows of a run ending at ``t_end`` [s], by name."""
    return {'all': (0.0, t_end), 'final': (max(0.0, t_end - final_span), t_end),
            'first': (0.0, min(1.0, t_end))}


def final_span_of(robot: str, duration: float) -> float:
    """Return the span [s] of a run's final window: FINAL_SPAN, on an arm at most half the run."""
    span = robot_table(robot).final_share * duration
    return min(FINAL_SPAN, span) if math.isfinite(duration) else FINAL_SPAN


def run_metrics(log: Mapping[str, np.ndarray], sample_period: float | None = None,
                bounds: Mapping[str, tuple[float, float]] | None = None,
                robot: str = 'scara', final_span: float = FINAL_SPAN) -> dict:
    """
    Compute the metrics of one run of ``robot`` from its columns.

    A flat dict, named by the robot's table (:mod:`.robots`): ``t_end``, ``final_from``;
    ``rms_``, ``max_`` (SCARA: and ``iae_``) ``<error>_<window>`` over the samples the law
    computed (``law_samples``); ``contact_kept`` (f_n < 0 throughout), ``max_f_n``;
    ``max_<input>`` (and ``chatter_<input>``, :func:`chattering_ratio`); on an arm the
    samples ``saturated``, ``faults``, ``stop_samples``, whether it ``ran_through`` and
    ``certificate_exceeded``; ``final_<estimate>`` (SCARA: and its ``min_``, ``max_``). With
    ``bounds`` (the sets Omega) also ``excursion_<estimate>`` and their sum ``excursion``.
    """
    table = robot_table(robot)
    t = np.asarray(log['t'], dtype=float)
    if sample_period is None:
        sample_period = float(np.median(np.diff(t)))
    wins = windows(float(t[-1]), final_span)
    out: dict = {'t_end': wins['all'][1], 'final_from': wins['final'][0]}
    masks = {name: window(t, *wins[name]) for name in table.windows}
    for signal in table.errors:
        x = np.asarray(log[signal.column], dtype=float) * signal.scale
        for name, w in masks.items():
            for kind in table.kinds:
                out[f'{kind}_{signal.key}_{name}'] = _KINDS[kind](t[w], x[w])
    if 'law_samples' in table.extras:
        out['law_samples'] = float(np.count_nonzero(np.isfinite(np.asarray(log['e_f'], float))))
    f_n = _finite(log, 'f_n')
    out['contact_kept'] = table.flag(f_n.size > 0 and np.all(f_n < 0.0))
    out['max_f_n'] = float(np.max(f_n)) if f_n.size else float('nan')
    inputs = list(itertools.takewhile(log.__contains__,
                                      (f'{table.inputs}{i}' for i in itertools.count(1))))
    out.update({f'max_{u}': peak(log[u]) for u in inputs})
    if 'chatter' in table.extras:   # the samples the law did not compute count as zero input
        out.update({f'chatter_{u}': chattering_ratio(np.nan_to_num(np.asarray(log[u], float)),
                                                     sample_period) for u in inputs})
    if 'status' in table.extras:
        for key, column in (('saturated', 'saturated'), ('faults', 'fault'),
                            ('stop_samples', 'stop')):
            out[key] = int(np.sum(np.asarray(log[column]) > 0.0)) if column in log else 0
        out['ran_through'] = table.flag(out['contact_kept'] and out['faults'] == 0
                                        and out['stop_samples'] == 0)
        if 'certificate_exceeded' in log:   # the online check of Theorem 1: (63) or (53)
            exceeded = np.nan_to_num(np.asarray(log['certificate_exceeded'], dtype=float))
            out['certificate_exceeded'] = int(np.sum(exceeded > 0.0))
    for est in table.estimates:
        x = _finite(log, est.column)   # the last value the law had, and its range
        last = float(x[-1]) if x.size else math.nan
        if est.inverse:   # a stiffness from its compliance
            last = 1.0 / last if last > 0.0 else math.nan
        out[f'final_{est.key}'] = last
    if 'ranges' in table.extras:
        for est in table.estimates:
            x = _finite(log, est.column)
            out[f'min_{est.key}'] = float(np.min(x)) if x.size else math.nan
            out[f'max_{est.key}'] = float(np.max(x)) if x.size else math.nan
    if bounds is not None:
        out['excursion'] = 0.0
        for est in (e.column for e in table.estimates if e.column in bounds):
            out[f'excursion_{est}'] = excursion(t, log[est], *bounds[est])
            out['excursion'] += out[f'excursion_{est}']
    return out


#: What is taken of an error over a window: its RMS, its peak, the integral of |error|.
_KINDS = {'rms': lambda t, x: rms(x), 'max': lambda t, x: peak(x), 'iae': iae}


def _finite(log, column) -> np.ndarray:
    x = np.asarray(log[column], dtype=float)
    return x[np.isfinite(x)]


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

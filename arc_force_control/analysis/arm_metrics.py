"""
Metrics of a run on a general arm: pure functions of the log's columns.

Errors are against the *desired* path and force, from the plant's truth: the path error is
the distance on the plane between the tool tip and the desired point, the orientation error
the angle of R_0^T R (the tool against its start orientation), the force error f_n - f_nd.
"Final" is the last 2 s of the run (Section IV's convention: 8-10 s of 10 s).
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

__all__ = ['arm_metrics', 'FINAL_SPAN']

#: Seconds at the end of a run over which the final errors are taken.
FINAL_SPAN = 2.0


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x))) if len(x) else math.nan


def arm_metrics(columns: Mapping[str, np.ndarray], final_span: float = FINAL_SPAN) -> dict:
    """
    Return the run's metrics (SI units unless the key says mm or deg).

    Keys: t_end, final_from; rms_path_mm_all, max_path_mm_all, rms_path_mm_final,
    max_path_mm_final; rms_orientation_deg_all, ..._final; rms_e_f_all, max_e_f_all,
    rms_e_f_final, max_e_f_final; contact_kept (f_n < 0 at every sample), max_f_n;
    max_tau<i> [N m]; saturated, faults, stop_samples (samples), ran_through (contact kept,
    no fault, never stopped); final_theta_hat,
    final_k_e_hat, final_mu_hat, final_mass_hat (the first adapted parameter: the payload
    mass when it is the payload).
    """
    t = np.asarray(columns['t'], dtype=float)
    t_end = float(t[-1])
    start = t_end - final_span
    fin = t >= start - 1e-9
    path = np.asarray(columns['path_error'], dtype=float) * 1e3
    angle = np.degrees(np.asarray(columns['orientation_error'], dtype=float))
    e_f = np.asarray(columns['e_f'], dtype=float)
    f_n = np.asarray(columns['f_n'], dtype=float)
    out = {'t_end': t_end, 'final_from': start}
    for name, x in (('path_mm', path), ('orientation_deg', angle), ('e_f', e_f)):
        out[f'rms_{name}_all'] = _rms(x)
        out[f'max_{name}_all'] = float(np.max(np.abs(x)))
        out[f'rms_{name}_final'] = _rms(x[fin])
        out[f'max_{name}_final'] = float(np.max(np.abs(x[fin])))
    out['contact_kept'] = bool(np.all(f_n < 0.0))
    out['max_f_n'] = float(np.max(f_n))
    i = 1
    while f'tau{i}' in columns:
        out[f'max_tau{i}'] = float(np.max(np.abs(columns[f'tau{i}'])))
        i += 1
    out['saturated'] = int(np.sum(np.asarray(columns['saturated']) > 0.0))
    # samples the law could not give (a refused input, a torque fault): the safe command
    out['faults'] = int(np.sum(np.asarray(columns['fault']) > 0.0)) if 'fault' in columns else 0
    # samples of the latched stop (a state that must not go on): the run was stopped
    out['stop_samples'] = (int(np.sum(np.asarray(columns['stop']) > 0.0))
                           if 'stop' in columns else 0)
    # the run went through: contact kept, no fault, never stopped by the safety layer
    out['ran_through'] = (out['contact_kept'] and out['faults'] == 0
                          and out['stop_samples'] == 0)
    # the online check of Theorem 1: samples where the bound (63) or (53) was exceeded
    if 'certificate_exceeded' in columns:
        exceeded = np.nan_to_num(np.asarray(columns['certificate_exceeded'], dtype=float))
        out['certificate_exceeded'] = int(np.sum(exceeded > 0.0))
    theta = float(columns['theta_hat'][-1])
    out['final_theta_hat'] = theta
    out['final_k_e_hat'] = 1.0 / theta if theta > 0.0 else math.nan
    out['final_mu_hat'] = float(columns['mu_hat'][-1])
    out['final_mass_hat'] = float(columns['beta_hat1'][-1])
    return out

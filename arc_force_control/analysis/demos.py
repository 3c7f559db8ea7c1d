"""
The demonstrations docs/real_robot.md shows: what the package adds for a real arm, run offline.

Each is the offline ``simulate`` of a run the nodes give bit for bit (the tests compare
them): the approach to the surface, tracking and the retract; a reference change from a
topic; a gain change mid-run; the force low-pass on a noisy sensor. :func:`write_demos`
computes the figures and the numbers docs/real_robot.md quotes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .metrics import chattering_ratio, rms
from .plots import plt, save

__all__ = ['DEMO_FIGURES', 'demos_markdown', 'run_with_twin', 'write_demos']

DEMO_FIGURES = ('approach_retract.png', 'reference_change.png', 'gain_change.png',
                'force_filter.png', 'certificate.png')

#: The robot and surface ARC is told within +-2 % (``known_robot``) and the disturbances of
#: the certificate demonstration: assumed |f~| <= 5 N, applied 60 N (S2's shape).
TRUE_BETA = (5.1023, 0.7502, 1.03685)
ASSUMED_DISTURBANCE, APPLIED_DISTURBANCE = 5.0, 60.0


def known_robot(rel: float = 0.02, disturbance_bound: float = ASSUMED_DISTURBANCE,
                k_e: float = 4000.0, mu: float = 0.3) -> dict:
    """Return ARC's parameter sets and estimates for a robot and surface known within rel."""
    th = 1.0 / k_e
    b = TRUE_BETA
    return {
        'beta_min': [x * (1 - rel) for x in b], 'beta_max': [x * (1 + rel) for x in b],
        'beta_hat0': list(b), 'mu_min': mu * (1 - rel), 'mu_max': mu * (1 + rel),
        'mu_hat0': mu, 'vartheta_min': [k_e * x * (1 - rel) ** 2 for x in b],
        'vartheta_max': [k_e * x * (1 + rel) ** 2 for x in b],
        'vartheta_hat0': [k_e * x for x in b], 'theta_min': th / (1 + rel),
        'theta_max': th / (1 - rel), 'theta_n': th, 'w_theta': 1.0 / (th * rel * 1.2),
        'theta_hat0': th, 'disturbance_bound': disturbance_bound}


def _finish(fig, axes, path: Path, title: str, mark: float | None = None,
            legend: bool = True, fontsize: int = 10) -> None:
    """Grid (a marked time, legends) on every axis, the title on the first; save."""
    for ax in axes:
        if mark is not None:
            ax.axvline(mark, color='0.5', lw=0.8, ls=':')
        if legend:
            ax.legend(loc='upper right', fontsize=7)
        ax.grid(True, color='0.85', lw=0.6)
    axes[0].set_title(title, fontsize=fontsize)
    fig.tight_layout()
    save(fig, path)


def _normal_force(log, geometry):
    from ..core.models.surface import normal_force, SurfaceAngle
    return np.array([normal_force((fx, fy), SurfaceAngle.at(t, geometry).phi)
                     for fx, fy, t in zip(log['fx'], log['fy'], log['t'])])


def approach_retract(out: Path) -> dict:
    """Start 1 cm off the surface, approach, track for 4 s, retract, hold."""
    from ..core.config.loading import load_run
    from ..core.safety.supervisor import PHASES
    from ..core.config.loading import load_section
    from ..core.config.params import ApproachConfig
    from ..core.plant.scara_simulate import simulate
    geometry, plant, ctrl = load_run('s1', 'arc')
    approach = load_section(ApproachConfig, (), {'start_phase': 'approach',
                                                 'task_duration': 4.0})
    log = simulate(geometry, plant.replace(initial_gap=0.01), ctrl, 8.0, approach=approach)
    t, phase = np.asarray(log['t']), np.asarray(log['phase']).astype(int)
    f_n = _normal_force(log, geometry)
    from ..core.models.surface import normal_coordinate
    r_f = np.array([normal_coordinate(tt, (a, b), geometry)
                    for tt, a, b in zip(t, log['q1'], log['q2'])])
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.0), sharex=True)
    colors = ('#f2e6c9', '#d9ead3', '#f4cccc', '#cfe2f3', '#e6e6e6')
    for ax in axes:
        start = 0
        for k in range(1, len(t) + 1):
            if k == len(t) or phase[k] != phase[start]:
                ax.axvspan(t[start], t[k - 1], color=colors[phase[start]], lw=0,
                           label=PHASES[phase[start]] if ax is axes[0] else None)
                start = k
    axes[0].plot(t, f_n, color='#1f4e9c', lw=1.2, label='f_n')
    axes[0].plot(t, log['f_nd'], color='0.3', lw=0.9, ls='--', label='f_nd')
    axes[0].set_ylabel('normal force [N]')
    axes[0].legend(loc='lower right', fontsize=7, ncol=4)
    axes[1].plot(t, r_f * 1e3, color='#1f4e9c', lw=1.2, label='r_f (tool)')
    axes[1].plot(t, np.asarray(log['phi_e']) * 1e3, color='0.3', lw=0.9, ls='--',
                 label='Phi_e (surface at rest)')
    axes[1].set_ylabel('normal coordinate [mm]')
    axes[1].set_xlabel('time t [s]')
    axes[1].legend(loc='upper right', fontsize=7)
    _finish(fig, axes, out / 'approach_retract.png',
            'Approach, first contact, ARC tracking, retract and hold (S1, 1 cm gap)',
            legend=False)
    first = int(np.flatnonzero(phase == PHASES.index('contact'))[0])
    touch = int(np.flatnonzero(np.asarray(log['in_contact']) == 1.0)[0])
    return {'contact_at': float(t[first]), 'impact_peak': float(-f_n[touch:first + 6].min()),
            'hold_gap': float((r_f[-1] - log['phi_e'][-1]) * 1e3)}


def reference_change(out: Path) -> dict:
    """At 3 s a force reference of -30 N and a motion reference r_pd = 0.05 m come in."""
    from ..core.config.loading import load_run
    from ..core.plant.scara_simulate import simulate
    geometry, plant, ctrl = load_run('s1', 'arc')

    def change(t, controller):
        if abs(t - 3.0) < 1e-9:
            controller.set_reference('force', -30.0, t)
            controller.set_reference('motion', 0.05, t)
    log = simulate(geometry, plant, ctrl, 6.0, before_sample=change)
    t = np.asarray(log['t'])
    tau = np.c_[log['cmd1'], log['cmd2']]
    steps = np.abs(np.diff(tau, axis=0))
    k = int(np.flatnonzero(t >= 3.0)[0])
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 6.5), sharex=True)
    axes[0].plot(t, log['f_n'], color='#1f4e9c', lw=1.2, label='f_n')
    axes[0].plot(t, log['f_nr'], color='#d2691e', lw=1.0, label='f_nr (filtered)')
    axes[0].plot(t, log['f_nd'], color='0.3', lw=0.9, ls='--', label='f_nd')
    axes[0].set_ylabel('force [N]')
    axes[1].plot(t, np.asarray(log['r_p']) * 1e3, color='#1f4e9c', lw=1.2, label='r_p')
    axes[1].plot(t, np.asarray(log['r_pd']) * 1e3, color='0.3', lw=0.9, ls='--', label='r_pd')
    axes[1].set_ylabel('position [mm]')
    axes[2].plot(t[1:], steps[:, 0], color='#1f4e9c', lw=1.0, label='|d tau1| per sample')
    axes[2].plot(t[1:], steps[:, 1], color='#2e8b57', lw=1.0, label='|d tau2| per sample')
    axes[2].set_ylabel('torque step [N m]')
    axes[2].set_xlabel('time t [s]')
    _finish(fig, axes, out / 'reference_change.png',
            'References from topics at t = 3 s: f_nd to -30 N, r_pd to 50 mm (S1)', mark=3.0)
    return {'step_at_change': [float(v) for v in steps[k - 1:k + 10].max(axis=0)],
            'step_before': [float(v) for v in steps[k - 501:k - 1].max(axis=0)]}


def run_with_twin(scenario: str, t_change: float, change, duration: float):
    """
    Run ``scenario`` (ARC) offline with ``change(t, controller)`` applied at ``t_change``.

    At that sample a copy of the controller, left unchanged, steps on the same measurement:
    returns (command without the change, command with it, the run's log), so the change's
    own effect on the command is told apart from the run's sample-to-sample change.
    """
    import copy
    from ..core.config.loading import load_run
    from ..core.plant.scara_simulate import simulate
    geometry, plant, ctrl = load_run(scenario, 'arc')
    seen = {}

    def hook(t, controller):
        if abs(t - t_change) < 1e-9:
            twin = copy.deepcopy(controller)
            step = controller.step

            def both(*args):
                del controller.step  # this sample only
                seen['without'] = twin.step(*args)
                seen['with'] = step(*args)
                return seen['with']
            controller.step = both
            change(t, controller)
    log = simulate(geometry, plant, ctrl, duration, before_sample=hook)
    if not seen:
        raise ValueError(f'no sample at t = {t_change} s (sample period '
                         f'{ctrl.sample_period} s)')
    return seen['without'], seen['with'], log


def gain_change(out: Path) -> dict:
    """
    At 5.25 s, mid-stroke, the gains K_z and K_rs double (a change through the parameters).

    The change's own effect on the command at that sample is J^T (-(dK_z + dK_rs) z_2), the
    rest of the step is the run's own change over one sample.
    """
    from ..core.config.loading import load_run
    _, _, ctrl = load_run('s2', 'arc')
    stiffer = ctrl.replace(k_z=tuple(2 * v for v in ctrl.k_z),
                           k_rs=tuple(2 * v for v in ctrl.k_rs))
    t_change = 5.25
    without, with_, log = run_with_twin('s2', t_change, lambda t, c: c.reconfigure(stiffer),
                                        8.0)
    t = np.asarray(log['t'])
    tau = np.c_[log['cmd1'], log['cmd2']]
    steps = np.abs(np.diff(tau, axis=0))
    k = int(np.flatnonzero(t >= t_change - 1e-9)[0])
    own = np.abs(np.subtract(with_.tau, without.tau))
    regular = np.abs(np.subtract(without.tau, tau[k - 1]))  # the step without the change
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 4.6), sharex=True)
    axes[0].plot(t, tau[:, 0], color='#1f4e9c', lw=1.0, label='tau1')
    axes[0].plot(t, tau[:, 1], color='#2e8b57', lw=1.0, label='tau2')
    axes[0].set_ylabel('joint torque [N m]')
    axes[1].plot(t[1:], steps[:, 0], color='#1f4e9c', lw=1.0, label='|d tau1| per sample')
    axes[1].plot(t[1:], steps[:, 1], color='#2e8b57', lw=1.0, label='|d tau2| per sample')
    axes[1].plot([t_change], [steps[k - 1, 0]], 'o', mfc='none', color='#1f4e9c', ms=7)
    axes[1].plot([t_change], [steps[k - 1, 1]], 'o', mfc='none', color='#2e8b57', ms=7)
    axes[1].set_ylabel('torque step [N m]')
    axes[1].set_xlabel('time t [s]')
    _finish(fig, axes, out / 'gain_change.png',
            f'K_z and K_rs doubled mid-run at t = {t_change} s (S2, ARC); spikes every 0.5 s: '
            'velocity reversals', mark=t_change, fontsize=9)
    return {'step_at_change': [float(v) for v in steps[k - 1]],
            'own_part': [float(v) for v in own], 'regular_step': [float(v) for v in regular],
            'largest_step_before': [float(v) for v in steps[:k - 1].max(axis=0)]}


def force_filter(out: Path) -> dict:
    """
    Run a 2 N noisy force sensor (seeded), the low-pass off and second order at 30 Hz.

    The error shown is the true one, f_n - f_nd from the plant's contact force, not the
    law's e_f (which is measured on the filtered force and so flatters the filter).
    """
    from ..core.config.loading import load_run
    from ..core.config.params import ForceSensorConfig, SensorConfig
    from ..core.plant.scara_simulate import simulate
    geometry, plant, ctrl = load_run('s1', 'arc')
    noisy = SensorConfig(force_noise=2.0, seed=1)
    runs = {name: simulate(geometry, plant, ctrl, 4.0, sensor=noisy,
                           force_sensor=ForceSensorConfig(force_filter=mode))
            for name, mode in (('off', 'off'), ('30 Hz', 'second_order'))}
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True)
    numbers = {}
    for (name, log), color in zip(runs.items(), ('#d2691e', '#1f4e9c')):
        t = np.asarray(log['t'])
        error = _normal_force(log, geometry) - np.asarray(log['f_nd'])
        axes[0].plot(t, error, color=color, lw=0.8, label=f'filter {name}')
        axes[1].plot(t, log['u_r1'], color=color, lw=0.8, label=f'filter {name}')
        w = t >= 2.0
        numbers[name] = {'rms_true_force_error': rms(error[w]),
                         'rms_e_f_as_measured': rms(np.asarray(log['e_f'])[w]),
                         'chatter_u_r1': chattering_ratio(np.asarray(log['u_r1']), 0.002)}
    axes[0].set_ylabel('true f_n - f_nd [N]')
    axes[1].set_ylabel('u_r1 [N]')
    axes[1].set_xlabel('time t [s]')
    _finish(fig, axes, out / 'force_filter.png',
            'Force sensor noise 2 N (S1): the low-pass off and second order at 30 Hz')
    return numbers


def certificate(out: Path) -> dict:
    """
    V(t) against the online bound of Theorem 1: S1 and S2, and a run that breaks it.

    The third run is ARC told the robot within 2 % and |f~| <= 5 N, with S2's disturbance
    at 60 N: the assumption no longer holds and the check trips.
    """
    from ..core.config.loading import load_run
    from ..core.law.certificate import check_log, rates
    from ..core.plant.scara_simulate import simulate
    runs = [('S1', 's1', {}), ('S2', 's2', {}),
            (f'S2, {APPLIED_DISTURBANCE:g} N where {ASSUMED_DISTURBANCE:g} N is assumed', 's2',
             {**known_robot(), 'disturbance_amplitude': APPLIED_DISTURBANCE})]
    fig, axes = plt.subplots(len(runs), 2, figsize=(10.0, 7.2), sharex=True)
    numbers = {}
    for (ax, ax_s), (title, scenario, over) in zip(axes, runs):
        geometry, plant, ctrl = load_run(scenario, 'arc', overrides=over)
        log = simulate(geometry, plant, ctrl, 10.0)
        true = check_log(log, geometry, ctrl, 1.0 / plant.k_e, plant.beta)
        t = np.asarray(log['t'])
        ax.semilogy(t[1:], true['bound'][1:], color='0.3', lw=1.0, label='bound B(t), (63)')
        ax.semilogy(t[1:], true['V_true'][1:], color='#1f4e9c', lw=0.9,
                    label='V (true K_f, beta)')
        ax.semilogy(t[1:], np.asarray(log['V'])[1:], color='#d2691e', lw=0.7, ls='--',
                    label="V (the law's estimates)")
        ax_s.plot(t, true['slack'], color='#1f4e9c', lw=0.9, label='slack S(t), true V')
        ax_s.plot(t, log['V_margin'], color='#d2691e', lw=0.7, ls='--',
                  label="slack S(t), the law's V")
        ax_s.axhline(0.0, color='0.2', lw=0.8)
        ax_s.set_yscale('symlog', linthresh=1e-2)
        tripped = np.flatnonzero(true['exceeded'])
        for a in (ax, ax_s):
            if tripped.size:
                a.fill_between(t, 0, 1, where=true['exceeded'], transform=a.get_xaxis_transform(),
                               color='#f4cccc', lw=0, label='check tripped')
            a.grid(True, color='0.85', lw=0.6)
            a.legend(loc='lower right', fontsize=7, ncol=2)
        ax.set_title(title, fontsize=9)
        ax_s.set_title(f'{title}: slack S of (53)', fontsize=9)
        ax.set_ylabel('V')
        ax_s.set_ylabel('S')
        lam_vf, lam_vp = rates(ctrl)
        numbers[title] = {
            'max_V_true': float(np.nanmax(true['V_true'])),
            'max_V_law': float(np.nanmax(log['V'])),
            'min_ratio': float(np.nanmin(true['bound'][1:] / true['V_true'][1:])),
            'min_slack': float(np.nanmin(true['slack'])),
            'final_bound': float(true['bound'][-1]),
            'tripped_true': int(true['exceeded'].sum()),
            'tripped_law': int(log.meta['counters']['certificate_exceeded']),
            'first_trip': float(t[tripped[0]]) if tripped.size else None,
            'lambda_vf': lam_vf, 'lambda_vp': lam_vp}
    for a in axes[-1]:
        a.set_xlabel('time t [s]')
    fig.suptitle('Theorem 1 checked online: V(t) and the bound (ARC)', fontsize=10)
    fig.tight_layout()
    save(fig, out / 'certificate.png')
    return numbers


def impact_sweep(stiffness=(500.0, 1500.0, 5000.0, 15000.0, 50000.0)) -> dict:
    """
    Measure the first-contact force peak over k_e, approach from a 5 mm gap.

    The approach speed asked for is 1 m/s, so the impact limit (max_impact_force, for the
    stiffest surface the law allows, 1 / theta_min) sets it. The peak is the largest push
    from the first touch until the law has acted for 10 ms.
    """
    from ..core.config.loading import load_run
    from ..core.safety.supervisor import PHASES
    from ..core.config.loading import load_section
    from ..core.config.params import ApproachConfig
    from ..core.plant.scara_simulate import simulate
    geometry, plant, ctrl = load_run('s1', 'arc')
    task = load_section(ApproachConfig, (), {'start_phase': 'approach', 'approach_speed': 1.0})
    peaks = {}
    for k_e in stiffness:
        log = simulate(geometry, plant.replace(initial_gap=0.005, k_e=k_e), ctrl, 1.2,
                       approach=task)
        phase = np.asarray(log['phase']).astype(int)
        touch = int(np.flatnonzero(np.asarray(log['in_contact']) == 1.0)[0])
        switch = int(np.flatnonzero(phase == PHASES.index('contact'))[0])
        peaks[k_e] = float(-_normal_force(log, geometry)[touch:switch + 6].min())
    return {'limit': task.max_impact_force, 'k_max': 1.0 / ctrl.theta_min, 'peaks': peaks}


def demos_markdown(numbers: dict) -> str:
    """Write the guide's block of demonstration numbers (what :func:`write_demos` measured)."""
    a, r = numbers['approach_retract'], numbers['reference_change']
    g, f, i = numbers['gain_change'], numbers['force_filter'], numbers['impact_sweep']
    peaks = ', '.join(f'{k:g} N/m: {v:.2f} N' for k, v in i['peaks'].items())
    return '\n'.join([
        f'- Approach from a 1 cm gap: first contact at t = {a["contact_at"]:.3f} s, impact '
        f'peak {a["impact_peak"]:.2f} N; after the retract the tool holds '
        f'{a["hold_gap"]:.1f} mm off the surface.',
        f'- First-contact peak by surface stiffness (limit {i["limit"]:g} N; the approach '
        f"speed is set for the stiffest surface of the law's set, k_e = 1 / theta_min = "
        f'{i["k_max"]:g} N/m, so stiffer ones are not covered): {peaks}.',
        f'- References at t = 3 s (S1, both moving): the largest torque step in the 10 '
        f'samples from the change is {max(r["step_at_change"]):.2f} N m; in the second '
        f'before it, {max(r["step_before"]):.2f} N m.',
        f'- K_z and K_rs doubled at t = 5.25 s (S2): tau1 stepped '
        f'{g["step_at_change"][0]:.2f} N m at that sample; the change\'s own part, '
        f'|J^T (dK_z + dK_rs) z_2|, is {g["own_part"][0]:.2f} N m and the step the run would '
        f'have made without it {g["regular_step"][0]:.2f} N m (tau2: '
        f'{g["step_at_change"][1]:.2f}, {g["own_part"][1]:.2f} and '
        f'{g["regular_step"][1]:.2f} N m). Velocity reversals step tau1 by up to '
        f'{g["largest_step_before"][0]:.1f} N m.',
        f'- Force noise 2 N (S1, 2-4 s): with the low-pass off the true RMS force error is '
        f'{f["off"]["rms_true_force_error"]:.2f} N and u_r1 chatters '
        f'{100 * f["off"]["chatter_u_r1"]:.1f} %; at 30 Hz (second order) '
        f'{f["30 Hz"]["rms_true_force_error"]:.2f} N and '
        f'{100 * f["30 Hz"]["chatter_u_r1"]:.1f} %. The law\'s own e_f, on the filtered '
        f'force, reads {f["off"]["rms_e_f_as_measured"]:.2f} N and '
        f'{f["30 Hz"]["rms_e_f_as_measured"]:.2f} N.',
        _certificate_line(numbers['certificate']),
    ])


def _certificate_line(c: dict) -> str:
    (n1, s1), (n2, s2), (n3, s3) = c.items()
    return (f'- Theorem 1 online (10 s): the bound holds on S1 and S2 with the true V (max '
            f'{s1["max_V_true"]:.3f} and {s2["max_V_true"]:.3f}; the law\'s own V, '
            f'{s1["max_V_law"]:.3f} and {s2["max_V_law"]:.3f}), at least '
            f'{s1["min_ratio"]:.1f}x and {s2["min_ratio"]:.1f}x above it; lambda_Vf = '
            f'{s1["lambda_vf"]:.3g} 1/s, lambda_Vp = {s1["lambda_vp"]:.3g} 1/s. Told the robot '
            f'within 2 % and |f~| <= {ASSUMED_DISTURBANCE:g} N under {APPLIED_DISTURBANCE:g} '
            f'N, the slack of (53) goes negative at t = {s3["first_trip"]:.2f} s (down to '
            f'{s3["min_slack"]:.2f}; {s3["tripped_true"]} samples on the true V, '
            f'{s3["tripped_law"]} on the law\'s) while V stays under the bound (63) itself.')


def write_demos(out_dir) -> dict:
    """Write the figures into ``out_dir``; return the numbers each gave."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return {'approach_retract': approach_retract(out),
            'reference_change': reference_change(out),
            'gain_change': gain_change(out), 'force_filter': force_filter(out),
            'certificate': certificate(out), 'impact_sweep': impact_sweep()}

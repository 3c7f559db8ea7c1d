"""
The demonstrations the README shows: what the package adds for a real arm, run offline.

Each is the offline ``simulate`` of a run the nodes give bit for bit (the tests compare
them): the approach to the surface, tracking and the retract; a reference change from a
topic; a gain change mid-run; the force low-pass on a noisy sensor. :func:`write_demos`
computes the figures and the numbers the README quotes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .metrics import chattering_ratio, rms
from .plots import plt, save

__all__ = ['DEMO_FIGURES', 'demos_markdown', 'run_with_twin', 'write_demos']

DEMO_FIGURES = ('approach_retract.png', 'reference_change.png', 'gain_change.png',
                'force_filter.png')


def _normal_force(log, geometry):
    from ..core.surface import normal_force, SurfaceAngle
    return np.array([normal_force((fx, fy), SurfaceAngle.at(t, geometry).phi)
                     for fx, fy, t in zip(log['fx'], log['fy'], log['t'])])


def approach_retract(out: Path) -> dict:
    """Start 1 cm off the surface, approach, track for 4 s, retract, hold."""
    from ..cli import load_run
    from ..core.params import TaskConfig
    from ..core.simulate import simulate
    from ..core.supervisor import PHASES
    geometry, plant, ctrl = load_run('s1', 'arc')
    log = simulate(geometry, plant.replace(initial_gap=0.01), ctrl, 7.0,
                   task=TaskConfig(start_phase='approach', task_duration=4.0))
    t, phase = np.asarray(log['t']), np.asarray(log['phase']).astype(int)
    f_n = _normal_force(log, geometry)
    from ..core.surface import normal_coordinate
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
    axes[0].set_title('Approach, first contact, ARC tracking, retract and hold (S1, 1 cm gap)',
                      fontsize=10)
    for ax in axes:
        ax.grid(True, color='0.85', lw=0.6)
    fig.tight_layout()
    save(fig, out / 'approach_retract.png')
    first = int(np.flatnonzero(phase == PHASES.index('contact'))[0])
    touch = int(np.flatnonzero(np.asarray(log['in_contact']) == 1.0)[0])
    return {'contact_at': float(t[first]), 'impact_peak': float(-f_n[touch:first + 6].min()),
            'hold_gap': float((r_f[-1] - log['phi_e'][-1]) * 1e3)}


def reference_change(out: Path) -> dict:
    """At 3 s a force reference of -30 N and a motion reference r_pd = 0.05 m come in."""
    from ..cli import load_run
    from ..core.simulate import simulate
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
    for ax in axes:
        ax.axvline(3.0, color='0.5', lw=0.8, ls=':')
        ax.legend(loc='upper right', fontsize=7)
        ax.grid(True, color='0.85', lw=0.6)
    axes[0].set_title('References from topics at t = 3 s: f_nd to -30 N, r_pd to 50 mm (S1)',
                      fontsize=10)
    fig.tight_layout()
    save(fig, out / 'reference_change.png')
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
    from ..cli import load_run
    from ..core.simulate import simulate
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
    from ..cli import load_run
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
    for ax in axes:
        ax.axvline(t_change, color='0.5', lw=0.8, ls=':')
        ax.legend(loc='upper right', fontsize=7)
        ax.grid(True, color='0.85', lw=0.6)
    axes[0].set_title(f'K_z and K_rs doubled mid-run at t = {t_change} s (S2, ARC); '
                      'spikes every 0.5 s: velocity reversals', fontsize=9)
    fig.tight_layout()
    save(fig, out / 'gain_change.png')
    return {'step_at_change': [float(v) for v in steps[k - 1]],
            'own_part': [float(v) for v in own], 'regular_step': [float(v) for v in regular],
            'largest_step_before': [float(v) for v in steps[:k - 1].max(axis=0)]}


def force_filter(out: Path) -> dict:
    """
    Run a 2 N noisy force sensor (seeded), the low-pass off and second order at 30 Hz.

    The error shown is the true one, f_n - f_nd from the plant's contact force, not the
    law's e_f (which is measured on the filtered force and so flatters the filter).
    """
    from ..cli import load_run
    from ..core.params import ForceSensorConfig, SensorConfig
    from ..core.simulate import simulate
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
    for ax in axes:
        ax.legend(loc='upper right', fontsize=7)
        ax.grid(True, color='0.85', lw=0.6)
    axes[0].set_title('Force sensor noise 2 N (S1): the low-pass off and second order at 30 Hz',
                      fontsize=10)
    fig.tight_layout()
    save(fig, out / 'force_filter.png')
    return numbers


def impact_sweep(stiffness=(500.0, 1500.0, 5000.0, 15000.0, 50000.0)) -> dict:
    """
    Measure the first-contact force peak over k_e, approach from a 5 mm gap.

    The approach speed asked for is 1 m/s, so the impact limit (max_impact_force, for the
    stiffest surface the law allows, 1 / theta_min) sets it. The peak is the largest push
    from the first touch until the law has acted for 10 ms.
    """
    from ..cli import load_run
    from ..core.params import TaskConfig
    from ..core.simulate import simulate
    from ..core.supervisor import PHASES
    geometry, plant, ctrl = load_run('s1', 'arc')
    task = TaskConfig(start_phase='approach', approach_speed=1.0)
    peaks = {}
    for k_e in stiffness:
        log = simulate(geometry, plant.replace(initial_gap=0.005, k_e=k_e), ctrl, 0.8, task=task)
        phase = np.asarray(log['phase']).astype(int)
        touch = int(np.flatnonzero(np.asarray(log['in_contact']) == 1.0)[0])
        switch = int(np.flatnonzero(phase == PHASES.index('contact'))[0])
        peaks[k_e] = float(-_normal_force(log, geometry)[touch:switch + 6].min())
    return {'limit': task.max_impact_force, 'k_max': 1.0 / ctrl.theta_min, 'peaks': peaks}


def demos_markdown(numbers: dict) -> str:
    """Write the README's block of demonstration numbers (what :func:`write_demos` measured)."""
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
    ])


def write_demos(out_dir) -> dict:
    """Write the four figures into ``out_dir``; return the numbers each gave."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return {'approach_retract': approach_retract(out),
            'reference_change': reference_change(out),
            'gain_change': gain_change(out), 'force_filter': force_filter(out),
            'impact_sweep': impact_sweep()}

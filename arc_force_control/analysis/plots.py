"""
Figures of runs on any robot: the paper's Figures 2-6 on the SCARA, the tool's path on an arm.

Every function takes runs as mappings of column name -> array (a simulate Log's ``columns``
or arrays read back from a bag), so the same figures come from offline runs and from bags.
Styles differ by colour, line style and width so the laws stay apart in grey print; a law
the safety layer stopped says when in its label. Each robot's figures per scenario
(:func:`write_study_figures`): on the SCARA the motion and force errors of each law, its
inputs (S2) and every estimate against the truth; on an arm the tool's path on the table
seen from above, the normal force against its desired value, the estimates against the
truth, and ARC's joint torques.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

from .robots import LABELS, robot as robot_table  # noqa: E402

__all__ = ['STYLE', 'errors_figure', 'inputs_figure', 'estimates_figure', 'save',
           'write_study_figures', 'path_figure', 'force_figure', 'torques_figure',
           'ESTIMATE_PANELS']

Run = Mapping[str, np.ndarray]

_LINES = {
    'arc': {'color': '#1f4e9c', 'linestyle': '-', 'linewidth': 1.4},
    'drc': {'color': '#d2691e', 'linestyle': '--', 'linewidth': 1.2},
    'ac': {'color': '#2e8b57', 'linestyle': ':', 'linewidth': 1.6},
    'hybrid': {'color': '#7b3294', 'linestyle': '-.', 'linewidth': 1.0},
    'admittance': {'color': '#888888', 'linestyle': (0, (5, 1, 1, 1)), 'linewidth': 1.0},
    'arc_tuned': {'color': '#6fa8dc', 'linestyle': '-', 'linewidth': 1.0},
}
#: Each law's line: colour, line style and width, and its label.
STYLE = {law: {**line, 'label': LABELS[law]} for law, line in _LINES.items()}
ORDER = ('admittance', 'hybrid', 'arc_tuned', 'drc', 'ac', 'arc')   # ARC drawn last, on top


def _style(mode: str, run: Run) -> dict:
    """Return the line style of ``mode``, its label saying when the safety layer stopped it."""
    style = dict(STYLE[mode])
    stop = _stopped(run)
    if stop.any():
        style['label'] += f' (stopped at {float(run["t"][np.argmax(stop)]):.2f} s)'
    return style


def _stopped(run: Run) -> np.ndarray:
    """Return where the latched stop commanded (False everywhere for a run without it)."""
    return np.asarray(run['stop']) > 0.0 if 'stop' in run else np.zeros(len(run['t']), bool)


def _laws(runs: Mapping[str, Run], laws=ORDER):
    """Yield (law, run) of ``runs`` in drawing order (ARC last, on top)."""
    for mode in laws:
        if mode in runs:
            yield mode, runs[mode]


def save(fig, path: Path) -> Path:
    """Write ``fig`` as a PNG at ``path`` and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return path


def errors_figure(runs: Mapping[str, Run], column: str, scale: float, ylabel: str,
                  title: str):
    """
    One tracking error of each law over time, as a matplotlib Figure.

    Parameters
    ----------
    runs : {mode: columns}
        Runs of one scenario keyed by their law ('arc', 'drc', 'ac', ...).
    column : str
        'e_p' [m] or 'e_f' [N].
    scale : float
        Factor to the plotted unit (1e3 for mm).
    ylabel, title : str
        Axis label (with unit) and figure title.

    """
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    for mode, run in _laws(runs):
        ax.plot(run['t'], np.asarray(run[column]) * scale, **_style(mode, run))
    ax.axhline(0.0, color='0.4', linewidth=0.6)
    ax.set_xlabel('time t [s]')
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, color='0.85', linewidth=0.6)
    ax.legend(loc='upper right', fontsize=8, ncol=3, framealpha=0.9)
    fig.tight_layout()
    return fig


def inputs_figure(runs: Mapping[str, Run], title: str):
    """Plot the task-space inputs u_r1 (normal) and u_r2 (tangential) of each law [N]."""
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.0), sharex=True)
    for ax, column, label in zip(axes, ('u_r1', 'u_r2'),
                                 ('normal input u_r1 [N]', 'tangential input u_r2 [N]')):
        for mode, run in _laws(runs):
            ax.plot(run['t'], run[column], **_style(mode, run))
        ax.set_ylabel(label)
        ax.grid(True, color='0.85', linewidth=0.6)
    axes[-1].set_xlabel('time t [s]')
    axes[0].legend(loc='upper right', fontsize=8, ncol=3, framealpha=0.9)
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


#: Each kind of robot's estimate panels: (column, scale to the plotted unit, plotted as its
#: inverse, label, the truth's key). An arm's: the stiffness 1/theta_hat, the friction and
#: the payload's mass (the first adapted parameter).
ESTIMATE_PANELS = {
    'scara': tuple((name, scale, False, label, name) for name, scale, label in (
        ('theta_hat', 1e3, 'theta = 1/k_e\n[mm/N]'), ('mu_hat', 1.0, 'mu\n[-]'),
        ('beta_hat1', 1.0, 'beta1 = p1\n[kg m^2]'), ('beta_hat2', 1.0, 'beta2 = p2\n[kg m^2]'),
        ('beta_hat3', 1.0, 'beta3 = p3\n[kg m^2]'),
        ('vartheta_hat1', 1e-3, 'vartheta1 = k_e p1\n[1e3 N kg m]'),
        ('vartheta_hat2', 1e-3, 'vartheta2 = k_e p2\n[1e3 N kg m]'),
        ('vartheta_hat3', 1e-3, 'vartheta3 = k_e p3\n[1e3 N kg m]'))),
    'arm': (('theta_hat', 1.0, True, 'k_e_hat [N/m]', 'k_e'),
            ('mu_hat', 1.0, False, 'mu_hat', 'mu'),
            ('beta_hat1', 1.0, False, 'payload mass_hat [kg]', 'mass')),
}
#: Each kind of robot's estimates figure: the panels' grid, the size [in] and the laws
#: drawn (on an arm the two that adapt: DRC's are frozen, the baselines have none).
_ESTIMATES_LAYOUT = {'scara': ((4, 2), (8.0, 8.5), ORDER),
                     'arm': ((3, 1), (7.0, 6.0), ('ac', 'arc'))}


def estimates_figure(runs: Mapping[str, Run], truth: Mapping[str, float], title: str,
                     robot: str = 'scara'):
    """Plot every estimate the robot reports of each law over time, the truth dashed in grey."""
    family = robot_table(robot).family
    grid, size, laws = _ESTIMATES_LAYOUT[family]
    fig, axes = plt.subplots(*grid, figsize=size, sharex=True, squeeze=False)
    for ax, (name, scale, inverse, label, key) in zip(axes.flat, ESTIMATE_PANELS[family]):
        for mode, run in _laws(runs, laws):
            value = 1.0 / np.asarray(run[name]) if inverse else np.asarray(run[name])
            ax.plot(run['t'], value * scale, **_style(mode, run))
        if key in truth:
            ax.axhline(truth[key] * scale, color='0.35', linestyle=(0, (6, 3)), linewidth=1.0,
                       label='true')
        ax.set_ylabel(label, fontsize=8)
        ax.tick_params(labelsize=8)
        ax.grid(True, color='0.85', linewidth=0.6)
    for ax in axes[-1]:
        ax.set_xlabel('time t [s]')
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc='upper center', ncol=4, fontsize=8,
               bbox_to_anchor=(0.5, 0.985))
    fig.suptitle(title, fontsize=10, y=0.998)
    fig.tight_layout(rect=(0, 0, 1, 0.965))
    return fig


def path_figure(runs: Mapping[str, Run], title: str):
    """Plot an arm's tip on the plane (t1, t2) [mm], seen from above, and the desired path."""
    fig, ax = plt.subplots(figsize=(5.2, 5.0))
    any_run = next(iter(runs.values()))
    ax.plot(any_run['path_d1'] * 1e3, any_run['path_d2'] * 1e3, color='k', linewidth=3.0,
            alpha=0.25, label='desired')
    for mode, r in _laws(runs):
        ax.plot(r['path1'] * 1e3, r['path2'] * 1e3, **_style(mode, r))
    ax.set_aspect('equal', adjustable='datalim')
    ax.set_xlabel('along t1 [mm]')
    ax.set_ylabel('along t2 [mm]')
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def force_figure(runs: Mapping[str, Run], title: str):
    """Plot an arm's normal force f_n and the desired f_nd [N] over time, the error below."""
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 4.8), sharex=True)
    any_run = next(iter(runs.values()))
    top.plot(any_run['t'], any_run['f_nd'], color='k', linewidth=2.5, alpha=0.25,
             label='f_nd')
    for mode, r in _laws(runs):
        top.plot(r['t'], r['f_n'], **_style(mode, r))
        # stopped, the law's f_nd is no longer followed: no force error drawn
        bottom.plot(r['t'], np.where(_stopped(r), np.nan, r['e_f']), **STYLE[mode])
    top.set_ylabel('f_n [N]')
    bottom.set_ylabel('f_n - f_nd [N]')
    bottom.set_xlabel('t [s]')
    top.set_title(title)
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    top.legend(fontsize=8, ncol=3)
    fig.tight_layout()
    return fig


def torques_figure(run: Run, title: str):
    """Plot an arm's joint torques [N m] over time, one line per joint."""
    fig, ax = plt.subplots(figsize=(7.0, 3.4))
    i = 1
    while f'tau{i}' in run:
        ax.plot(run['t'], run[f'tau{i}'], linewidth=1.0, label=f'joint {i}')
        i += 1
    ax.set_xlabel('t [s]')
    ax.set_ylabel('tau [N m]')
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    fig.tight_layout(rect=(0.0, 0.08, 1.0, 1.0))
    fig.legend(*ax.get_legend_handles_labels(), loc='lower center', ncol=i - 1, fontsize=7,
               frameon=False)
    return fig


#: The paper's figures of each scenario: (file, what: an error column or the inputs, title).
_PAPER_FIGURES = {
    's1': (('fig2_motion_s1', 'e_p', 'Fig. 2: motion tracking errors'),
           ('fig3_force_s1', 'e_f', 'Fig. 3: force tracking errors')),
    's2': (('fig4_motion_s2', 'e_p', 'Fig. 4: motion tracking errors'),
           ('fig5_force_s2', 'e_f', 'Fig. 5: force tracking errors'),
           ('fig6_input_s2', 'inputs', 'Fig. 6: control inputs')),
}
_PAPER_CONDITIONS = {'s1': 'parametric uncertainties (S1)',
                     's2': 'uncertainties and large disturbances (S2)'}
_PAPER_AXES = {'e_p': (1e3, 'motion error e_p = r_p - r_pd [mm]'),
               'e_f': (1.0, 'force error e_f = f_n - f_nd [N]')}


def _scara_figures(runs: Mapping[str, Run], robot: str, scenario: str,
                   truth: Mapping[str, float], out: Path) -> list[Path]:
    """Write the paper's Figures 2-6 of one scenario, and its estimates."""
    written = []
    for stem, what, figure in _PAPER_FIGURES[scenario]:
        title = f'{figure}, {_PAPER_CONDITIONS[scenario]}'
        figure = (inputs_figure(runs, title) if what == 'inputs'
                  else errors_figure(runs, what, *_PAPER_AXES[what], title))
        written.append(save(figure, out / f'{stem}.png'))
    written.append(save(estimates_figure(runs, truth, f'Parameter estimates, '
                                         f'{scenario.upper()}', robot),
                        out / f'estimates_{scenario}.png'))
    return written


def _arm_figures(runs: Mapping[str, Run], robot: str, scenario: str,
                 truth: Mapping[str, float], out: Path) -> list[Path]:
    """Write an arm's figures of one scenario: arm_<robot>_<scenario>_*.png."""
    name = f'{robot.upper()} {scenario}'
    stem = f'arm_{robot}_{scenario}'
    paths = [save(path_figure(runs, f'{name}: the tool tip on the table, from above'),
                  out / f'{stem}_path.png'),
             save(force_figure(runs, f'{name}: normal force'), out / f'{stem}_force.png'),
             save(estimates_figure(runs, truth, f'{name}: estimates', robot),
                  out / f'{stem}_estimates.png')]
    if 'arc' in runs:
        paths.append(save(torques_figure(runs['arc'], f'{name}: ARC joint torques'),
                          out / f'{stem}_torques.png'))
    return paths


#: Each kind of robot's figures of one scenario.
_FIGURES = {'scara': _scara_figures, 'arm': _arm_figures}


def write_study_figures(runs: Mapping[tuple[str, str], Run], truth: Mapping[str, float],
                        out_dir: str | Path, robot: str = 'scara') -> list[Path]:
    """
    Write every figure of a robot's runs into ``out_dir``, scenario by scenario.

    ``runs`` is keyed by (scenario, law), ``truth`` the robot's true values. Returns the PNG
    paths written.
    """
    table = robot_table(robot)
    written = []
    for scenario in table.scenarios:
        of_scenario = {m: r for (s, m), r in runs.items() if s == scenario}
        if of_scenario:
            written += _FIGURES[table.family](of_scenario, robot, scenario, truth,
                                              Path(out_dir))
    return written

"""
Figures like the paper's Figures 2-6, and the parameter estimates over time.

Every function takes runs as mappings of column name -> array (a simulate Log's ``columns``
or arrays read back from a bag), so the same figures come from offline runs and from bags.
Styles differ by colour, line style and width so the three laws stay apart in grey print.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402

__all__ = ['STYLE', 'errors_figure', 'inputs_figure', 'estimates_figure', 'plot_errors',
           'plot_inputs', 'plot_estimates', 'save', 'write_study_figures']

Run = Mapping[str, np.ndarray]

STYLE = {
    'arc': {'color': '#1f4e9c', 'linestyle': '-', 'linewidth': 1.4, 'label': 'ARC'},
    'drc': {'color': '#d2691e', 'linestyle': '--', 'linewidth': 1.2, 'label': 'DRC'},
    'ac': {'color': '#2e8b57', 'linestyle': ':', 'linewidth': 1.6, 'label': 'AC'},
}
ORDER = ('drc', 'ac', 'arc')  # ARC drawn last, on top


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
        Runs of one scenario keyed by 'arc', 'drc', 'ac'.
    column : str
        'e_p' [m] or 'e_f' [N].
    scale : float
        Factor to the plotted unit (1e3 for mm).
    ylabel, title : str
        Axis label (with unit) and figure title.

    """
    fig, ax = plt.subplots(figsize=(7.0, 3.2))
    for mode in ORDER:
        if mode in runs:
            run = runs[mode]
            ax.plot(run['t'], np.asarray(run[column]) * scale, **STYLE[mode])
    ax.axhline(0.0, color='0.4', linewidth=0.6)
    ax.set_xlabel('time t [s]')
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, color='0.85', linewidth=0.6)
    ax.legend(loc='upper right', fontsize=8, ncol=3, framealpha=0.9)
    fig.tight_layout()
    return fig


def plot_errors(runs: Mapping[str, Run], column: str, scale: float, ylabel: str, title: str,
                path: Path) -> Path:
    """Write :func:`errors_figure` to ``path`` (PNG)."""
    return save(errors_figure(runs, column, scale, ylabel, title), path)


def inputs_figure(runs: Mapping[str, Run], title: str):
    """Plot the task-space inputs u_r1 (normal) and u_r2 (tangential) of each law [N]."""
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.0), sharex=True)
    for ax, column, label in zip(axes, ('u_r1', 'u_r2'),
                                 ('normal input u_r1 [N]', 'tangential input u_r2 [N]')):
        for mode in ORDER:
            if mode in runs:
                ax.plot(runs[mode]['t'], runs[mode][column], **STYLE[mode])
        ax.set_ylabel(label)
        ax.grid(True, color='0.85', linewidth=0.6)
    axes[-1].set_xlabel('time t [s]')
    axes[0].legend(loc='upper right', fontsize=8, ncol=3, framealpha=0.9)
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    return fig


def plot_inputs(runs: Mapping[str, Run], title: str, path: Path) -> Path:
    """Write :func:`inputs_figure` to ``path`` (PNG)."""
    return save(inputs_figure(runs, title), path)


ESTIMATE_PANELS = (
    ('theta_hat', 1e3, 'theta = 1/k_e\n[mm/N]'),
    ('mu_hat', 1.0, 'mu\n[-]'),
    ('beta_hat1', 1.0, 'beta1 = p1\n[kg m^2]'),
    ('beta_hat2', 1.0, 'beta2 = p2\n[kg m^2]'),
    ('beta_hat3', 1.0, 'beta3 = p3\n[kg m^2]'),
    ('vartheta_hat1', 1e-3, 'vartheta1 = k_e p1\n[1e3 N kg m]'),
    ('vartheta_hat2', 1e-3, 'vartheta2 = k_e p2\n[1e3 N kg m]'),
    ('vartheta_hat3', 1e-3, 'vartheta3 = k_e p3\n[1e3 N kg m]'),
)


def estimates_figure(runs: Mapping[str, Run], truth: Mapping[str, float], title: str):
    """Plot every parameter estimate of each law over time, the true value dashed in grey."""
    fig, axes = plt.subplots(4, 2, figsize=(8.0, 8.5), sharex=True)
    for ax, (name, scale, label) in zip(axes.flat, ESTIMATE_PANELS):
        for mode in ORDER:
            if mode in runs:
                ax.plot(runs[mode]['t'], np.asarray(runs[mode][name]) * scale, **STYLE[mode])
        if name in truth:
            ax.axhline(truth[name] * scale, color='0.35', linestyle=(0, (6, 3)), linewidth=1.0,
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


def plot_estimates(runs: Mapping[str, Run], truth: Mapping[str, float], title: str,
                   path: Path) -> Path:
    """Write :func:`estimates_figure` to ``path`` (PNG)."""
    return save(estimates_figure(runs, truth, title), path)


def write_study_figures(runs: Mapping[tuple[str, str], Run], truth: Mapping[str, float],
                        out_dir: str | Path) -> list[Path]:
    """
    Write the paper's Figures 2-6 and the estimates of each scenario into ``out_dir``.

    ``runs`` is keyed by (scenario, mode). Returns the PNG paths written.
    """
    out = Path(out_dir)
    s1 = {m: r for (s, m), r in runs.items() if s == 's1'}
    s2 = {m: r for (s, m), r in runs.items() if s == 's2'}
    written = []
    if s1:
        written += [
            plot_errors(s1, 'e_p', 1e3, 'motion error e_p = r_p - r_pd [mm]',
                        'Fig. 2: motion tracking errors, parametric uncertainties (S1)',
                        out / 'fig2_motion_s1.png'),
            plot_errors(s1, 'e_f', 1.0, 'force error e_f = f_n - f_nd [N]',
                        'Fig. 3: force tracking errors, parametric uncertainties (S1)',
                        out / 'fig3_force_s1.png'),
            plot_estimates(s1, truth, 'Parameter estimates, S1', out / 'estimates_s1.png'),
        ]
    if s2:
        written += [
            plot_errors(s2, 'e_p', 1e3, 'motion error e_p = r_p - r_pd [mm]',
                        'Fig. 4: motion tracking errors, uncertainties and large disturbances '
                        '(S2)', out / 'fig4_motion_s2.png'),
            plot_errors(s2, 'e_f', 1.0, 'force error e_f = f_n - f_nd [N]',
                        'Fig. 5: force tracking errors, uncertainties and large disturbances '
                        '(S2)', out / 'fig5_force_s2.png'),
            plot_inputs(s2, 'Fig. 6: control inputs, uncertainties and large disturbances (S2)',
                        out / 'fig6_input_s2.png'),
            plot_estimates(s2, truth, 'Parameter estimates, S2', out / 'estimates_s2.png'),
        ]
    return written

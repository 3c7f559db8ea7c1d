"""The figures draw the data they are given, and the study writes one PNG per figure."""

from arc_force_control.analysis.plots import (errors_figure, ESTIMATE_PANELS, estimates_figure,
                                              inputs_figure, STYLE, write_study_figures)
from arc_force_control.analysis.study import run_study
import matplotlib.pyplot as plt
import numpy as np
import pytest

NAMES = {'fig2_motion_s1.png', 'fig3_force_s1.png', 'fig4_motion_s2.png', 'fig5_force_s2.png',
         'fig6_input_s2.png', 'estimates_s1.png', 'estimates_s2.png'}


@pytest.fixture(scope='module')
def short_study():
    return run_study(0.5)


def _lines(ax):
    """Return {legend label: (x, y)} of the curves drawn in ``ax``."""
    return {line.get_label(): (np.asarray(line.get_xdata()), np.asarray(line.get_ydata()))
            for line in ax.get_lines() if not line.get_label().startswith('_')}


def test_error_figures_draw_each_law_s_errors(short_study):
    logs = short_study[3]
    runs = {m: logs['s1', m].columns for m in ('arc', 'drc', 'ac')}
    fig = errors_figure(runs, 'e_p', 1e3, 'e_p [mm]', 'title')
    lines = _lines(fig.axes[0])
    assert set(lines) == {STYLE[m]['label'] for m in runs}
    for mode, run in runs.items():
        x, y = lines[STYLE[mode]['label']]
        np.testing.assert_array_equal(x, run['t'])
        np.testing.assert_array_equal(y, np.asarray(run['e_p']) * 1e3)
    plt.close(fig)


def test_the_input_and_estimate_figures_draw_their_columns(short_study):
    _, truth, _, logs = short_study
    runs = {m: logs['s2', m].columns for m in ('arc', 'drc', 'ac')}
    fig = inputs_figure(runs, 'inputs')
    for ax, column in zip(fig.axes, ('u_r1', 'u_r2')):
        for mode, run in runs.items():
            np.testing.assert_array_equal(_lines(ax)[STYLE[mode]['label']][1], run[column])
    plt.close(fig)
    fig = estimates_figure(runs, truth, 'estimates')
    for ax, (name, scale, _, _, key) in zip(fig.axes, ESTIMATE_PANELS['scara']):
        lines = _lines(ax)
        for mode, run in runs.items():
            np.testing.assert_allclose(lines[STYLE[mode]['label']][1],
                                       np.asarray(run[name]) * scale, rtol=0, atol=0)
        np.testing.assert_allclose(lines['true'][1], truth[key] * scale)
    plt.close(fig)


def test_write_study_figures(tmp_path, short_study):
    _, truth, _, logs = short_study
    paths = write_study_figures({k: v.columns for k, v in logs.items()}, truth, tmp_path)
    assert {p.name for p in paths} == NAMES
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20_000, p.name

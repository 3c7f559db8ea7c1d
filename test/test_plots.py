"""The study figures are written, one PNG per paper figure and per scenario's estimates."""

from arc_force_control.analysis.plots import write_study_figures
from arc_force_control.cli import run_study

NAMES = {'fig2_motion_s1.png', 'fig3_force_s1.png', 'fig4_motion_s2.png', 'fig5_force_s2.png',
         'fig6_input_s2.png', 'estimates_s1.png', 'estimates_s2.png'}


def test_write_study_figures(tmp_path):
    _, truth, _, logs = run_study(0.5)
    paths = write_study_figures({k: v.columns for k, v in logs.items()}, truth, tmp_path)
    assert {p.name for p in paths} == NAMES
    for p in paths:
        data = p.read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 20_000, p.name

"""
The README and the guide's pages: their generated blocks current, their figures generated.

Every block between ``<!-- name:begin -->`` and ``<!-- name:end -->`` of README.md and
docs/*.md is what the command that measures it writes now (``docs/update_blocks.py``).
"""

from pathlib import Path
import sys

from arc_force_control.analysis.study import study_markdown

ROOT = Path(__file__).resolve().parents[1]
SWEEP_FIGURES = ('heatmap_failed.png', 'heatmap_error.png')
sys.path.insert(0, str(ROOT / 'docs'))
from update_blocks import block_in, block_text, BLOCKS, find_blocks, pages  # noqa: E402


def page_of(name: str) -> Path:
    """Return the one page that holds block ``name``."""
    holding = [p for p in pages() if name in find_blocks(p.read_text())]
    assert len(holding) == 1, (name, holding)
    return holding[0]


def block(name: str) -> str:
    """Return block ``name``'s current text, wherever it is."""
    return block_in(page_of(name).read_text(), name).strip()


def test_results_are_current(study):
    expected, ok = study_markdown({'scara': study}, 10.0)
    assert ok
    assert block('study') == expected.strip(), 'docs/results.md is stale: run `make docs`'
    head, table = expected.split('\n\n|', 1)
    assert block('study_table') == head + '\n\n|' + table.split('\n\n', 1)[0], \
        "the README's table is stale: run `make docs`"
    assert page_of('study_table').name == 'README.md'


def _outside_generated(text: str) -> str:
    for name in find_blocks(text):
        head, rest = text.split(f'<!-- {name}:begin -->', 1)
        text = head + rest.split(f'<!-- {name}:end -->', 1)[1]
    return text


def test_demo_numbers_are_current(tmp_path):
    """The demonstrations block is what ``arc-force-control demos`` prints now."""
    from arc_force_control.analysis.demos import DEMO_FIGURES, demos_markdown, write_demos
    assert block('demos') == demos_markdown(write_demos(tmp_path)).strip(), \
        'docs/real_robot.md is stale: run `make docs`'
    assert sorted(p.name for p in tmp_path.glob('*.png')) == sorted(DEMO_FIGURES)


def test_every_figure_the_pages_show_is_generated_by_make_docs():
    """Each image of the README and the guide is one ``make docs`` writes under docs/."""
    import re
    from arc_force_control.analysis.plots import write_study_figures  # noqa: F401
    from arc_force_control.analysis.demos import DEMO_FIGURES
    from test_plots import NAMES
    images = []
    for page in pages():
        text = _outside_generated(page.read_text())
        images += [str((page.parent / i).resolve().relative_to(ROOT))
                   for i in re.findall(r'!\[[^\]]*\]\(([^)]+)\)', text)]
    assert images
    arm = {f'arm_{r}_{s}_{k}.png' for r in ('ur5e', 'panda') for s in ('a1', 'a2')
           for k in ('path', 'force', 'estimates', 'torques')}   # an arm's figures
    for image in images:
        path = ROOT / image
        if path.parent == ROOT / 'docs' / 'figures' / 'arm':
            assert path.name in arm, image
        else:
            assert path.parent in (ROOT / 'docs' / 'figures',
                                   ROOT / 'docs' / 'figures' / 'inside',
                                   ROOT / 'docs' / 'figures' / 'exact_gains'), image
            assert path.name in NAMES | set(DEMO_FIGURES) | set(SWEEP_FIGURES), image
        assert path.is_file(), image
    assert {'approach_retract.png', 'reference_change.png', 'certificate.png',
            *SWEEP_FIGURES} <= {Path(i).name for i in images}
    makefile = (ROOT / 'Makefile').read_text()
    assert 'cp runs/docs/*.png docs/figures/' in makefile
    assert 'arc-force-control demos --out docs/figures --markdown docs/demos.md' in makefile
    assert '--report docs/sweep.md --figures docs/figures' in makefile
    assert '--report docs/sweep_exact_gains.md \\\n\t\t--figures docs/figures/exact_gains' in \
        makefile
    assert 'arm-study --out docs/arm_study.md --figures docs/figures/arm' in makefile


def test_every_block_is_the_committed_reports_and_the_reports_the_specs():
    """Each generated block is its source's text, in one page; each report covers its spec."""
    import re
    from arc_force_control.analysis.sweep import load_spec, make_cases
    for name in BLOCKS:
        assert block(name) == block_text(*BLOCKS[name]), f'{name}: run `make docs`, `make bench`'
    found = [n for p in pages() for n in find_blocks(p.read_text())]
    assert sorted(found) == sorted(BLOCKS)   # none unknown, none missing
    assert block_text(*BLOCKS['sweep']).startswith('| controller | inside')
    for spec_name, report_name, figures in (('default', 'sweep.md', 'figures'),
                                            ('inside', 'sweep_inside.md', 'figures/inside')):
        report = (ROOT / 'docs' / report_name).read_text()
        spec = load_spec(ROOT / 'config' / 'sweeps' / f'{spec_name}.yaml')
        assert re.search(rf'^{len(make_cases(spec))} cases, \d+ of them infeasible', report,
                         re.M), report_name
        for law in spec.controllers:
            assert f'| {law} |' in report, (report_name, law)
        for name in SWEEP_FIGURES:
            assert f'({figures}/{name})' in report
            assert (ROOT / 'docs' / figures / name).is_file()


def test_the_section_iv_maxima_the_faults_page_quotes_are_the_study_s(study):
    """docs/faults.md quotes Section IV's largest values: they must be the study's."""
    import re
    import numpy as np
    logs = study[3]
    T = 0.002
    qd = max(np.abs(np.c_[log['qd1'], log['qd2']]).max() for log in logs.values())
    acc = max((np.abs(np.diff(np.c_[log['qd1'], log['qd2']], axis=0)) / T).max()
              for log in logs.values())
    force = max(np.hypot(log['fx'], log['fy']).max() for log in logs.values())
    rate = max((np.hypot(np.diff(log['fx']), np.diff(log['fy'])) / T).max()
               for log in logs.values())
    q2 = min(log['q2'].min() for log in logs.values())
    tau = [max(np.abs(log[f'tau{i}']).max() for log in logs.values()) for i in (1, 2)]
    text = _outside_generated((ROOT / 'docs' / 'faults.md').read_text())
    m = re.search(r'its largest values: \|q_dot\| ([\d.]+) rad/s,\s+\|dq_dot/dt\| ([\d.]+) '
                  r'rad/s\^2, \|F\| ([\d.]+) N, \|dF/dt\| ([\d.e]+) N/s, q2 >= ([\d.]+) rad, '
                  r'torques ([\d.]+) / ([\d.]+) N m', text)
    assert m, 'the faults section no longer quotes the Section IV maxima'
    quoted = [float(g) for g in m.groups()]
    actual = [qd, acc, force, rate, q2, *tau]
    for q, a in zip(quoted, actual):
        assert abs(q - a) <= 0.05 * abs(a) + 1e-9, (quoted, actual)


def _rows(name: str) -> dict:
    """Return a block's table rows by their first cell."""
    rows = {}
    for line in block(name).splitlines():
        if line.startswith('| ') and not line.startswith('| ---'):
            cells = [c.strip() for c in line.strip('|').split('|')]
            rows[cells[0]] = cells
    return rows


def _count(cell: str) -> tuple[int, int, float]:
    """'33 of 78: 42 % (32-53 %)' -> (33, 78, 42.0)."""
    import re
    m = re.match(r'(\d+) of (\d+)(?:: ([\d.]+) %)?', cell)
    return int(m.group(1)), int(m.group(2)), float(m.group(3) or 'nan')


def test_the_sweep_readings_quote_the_blocks():
    """docs/robustness.md's "What the sweeps say" reads its own generated blocks."""
    text = (ROOT / 'docs' / 'robustness.md').read_text()
    readings = text.split('What the sweeps say:', 1)[1]
    inside, paired_in = _rows('sweep_inside'), _rows('sweep_inside_paired')
    for law in ('arc', 'arc_paper', 'ac', 'drc'):   # "failed none ...; so did AC and DRC"
        assert _count(inside[law][3])[0] == 0, law
    assert 'lower by\n  0.02 N' in readings and paired_in['ac'][6].startswith('-0.02')
    assert 'a quarter of a newton' in readings
    assert 0.2 <= float(paired_in['arc_paper'][6].split(' ')[0]) <= 0.3
    conditions, paired = _rows('sweep_conditions'), _rows('sweep_paired')
    for law in ('arc', 'ac', 'drc'):   # none in the set, 60-70 % outside, most early
        assert _count(conditions[law][1])[0] == 0, law
        assert 60 <= _count(conditions[law][2])[2] <= 70, law
        early, failed = _count(conditions[law][5])[:2]
        assert early > failed / 2, law
    assert all(float(paired[law][5]) > 0.05 for law in ('ac', 'drc', 'arc_paper'))
    assert '(p = 0.013)' in readings and round(float(paired['hybrid'][5]), 3) == 0.013
    assert '(p = 0.07)' in readings and round(float(paired['admittance'][5]), 2) == 0.07
    exact, wide = _rows('sweep_exact'), _rows('sweep')
    assert 'fail 88 and\n  91 %' in readings and 'tuned like every other law, 55 and 50 %' \
        in readings
    assert [round(_count(exact[law][3])[2]) for law in ('hybrid', 'admittance')] == [88, 91]
    assert [round(_count(wide[law][3])[2]) for law in ('hybrid', 'admittance')] == [55, 50]
    ratios = [_count(conditions[law][4])[0] / _count(conditions[law][3])[0]
              for law in conditions if law != 'controller']
    assert 'by 1.7 to 2.8' in readings
    assert (round(min(ratios), 1), round(max(ratios), 1)) == (1.7, 2.8)
    power = _rows('certificate_power')
    arc_failed = _count(conditions['arc'][5])
    assert _count(power['arc'][1])[0] == 0 and arc_failed[1] - arc_failed[0] == 10
    assert 'any of the 10 later ones' in readings
    assert all(_count(power[law][c])[0] == 0 for law in power if law != 'controller'
               for c in (3, 4))

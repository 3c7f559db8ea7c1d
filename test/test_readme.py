"""README.md's results block is what ``arc-force-control study`` prints for the current code."""

from pathlib import Path

from arc_force_control.analysis.study import study_markdown

ROOT = Path(__file__).resolve().parents[1]
SWEEP_FIGURES = ('heatmap_failed.png', 'heatmap_error.png')


def test_readme_results_are_current(study):
    text = (ROOT / 'README.md').read_text()
    block = text.split('<!-- study:begin -->', 1)[1].split('<!-- study:end -->', 1)[0].strip()
    results, truth, bounds, _ = study
    expected, ok = study_markdown(results, truth, bounds, 10.0)
    assert ok
    assert block == expected.strip(), 'README.md is stale: run `make docs`'


def _outside_generated(text: str) -> str:
    import sys
    sys.path.insert(0, str(ROOT / 'docs'))
    from update_readme import BLOCKS
    for name in BLOCKS:
        head, rest = text.split(f'<!-- {name}:begin -->', 1)
        text = head + rest.split(f'<!-- {name}:end -->', 1)[1]
    return text


def test_readme_demo_numbers_are_current(tmp_path):
    """The demonstrations block is what ``arc-force-control demos`` prints now."""
    from arc_force_control.analysis.demos import DEMO_FIGURES, demos_markdown, write_demos
    text = (ROOT / 'README.md').read_text()
    block = text.split('<!-- demos:begin -->', 1)[1].split('<!-- demos:end -->', 1)[0].strip()
    assert block == demos_markdown(write_demos(tmp_path)).strip(), \
        'README.md is stale: run `make docs`'
    assert sorted(p.name for p in tmp_path.glob('*.png')) == sorted(DEMO_FIGURES)


def test_every_figure_the_readme_shows_is_generated_by_make_docs():
    """Each image outside the generated block is one write_study_figures writes to docs/."""
    import re
    from arc_force_control.analysis.plots import write_study_figures  # noqa: F401
    from arc_force_control.analysis.demos import DEMO_FIGURES
    from test_plots import NAMES
    text = _outside_generated((ROOT / 'README.md').read_text())
    images = re.findall(r'!\[[^\]]*\]\(([^)]+)\)', text)
    assert images
    arm = {f'arm_{r}_{s}_{k}.png' for r in ('ur5e', 'panda') for s in ('a1', 'a2')
           for k in ('path', 'force', 'estimates', 'torques')}   # write_arm_figures' names
    for image in images:
        path = ROOT / image
        if path.parent == ROOT / 'docs' / 'figures' / 'arm':
            assert path.name in arm, image
        else:
            assert path.parent in (ROOT / 'docs' / 'figures',
                                   ROOT / 'docs' / 'figures' / 'inside'), image
            assert path.name in NAMES | set(DEMO_FIGURES) | set(SWEEP_FIGURES), image
        assert path.is_file(), image
    assert {'approach_retract.png', 'reference_change.png', 'certificate.png',
            *SWEEP_FIGURES} <= {Path(i).name for i in images}
    makefile = (ROOT / 'Makefile').read_text()
    assert 'cp runs/docs/*.png docs/figures/' in makefile
    assert 'arc-force-control demos --out docs/figures --markdown docs/demos.md' in makefile
    assert '--report docs/sweep.md --figures docs/figures' in makefile
    assert 'arm-study --out docs/arm_study.md --figures docs/figures/arm' in makefile


def test_the_sweep_blocks_are_the_committed_reports_and_the_reports_the_specs():
    """The README's generated blocks are the docs' sections; each report covers its spec."""
    import re
    import sys
    sys.path.insert(0, str(ROOT / 'docs'))
    from update_readme import block_text, BLOCKS
    from arc_force_control.analysis.sweep import load_spec, make_cases
    text = (ROOT / 'README.md').read_text()
    for name in BLOCKS:
        block = text.split(f'<!-- {name}:begin -->', 1)[1].split(f'<!-- {name}:end -->', 1)[0]
        assert block.strip() == block_text(*BLOCKS[name]), f'{name}: run `make docs`'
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


def test_the_section_iv_maxima_the_readme_quotes_are_the_study_s(study):
    """The faults section quotes Section IV's largest values: they must be the study's."""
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
    text = _outside_generated((ROOT / 'README.md').read_text())
    m = re.search(r'its largest values: \|q_dot\| ([\d.]+) rad/s,\s+\|dq_dot/dt\| ([\d.]+) '
                  r'rad/s\^2, \|F\| ([\d.]+) N, \|dF/dt\| ([\d.e]+) N/s, q2 >= ([\d.]+) rad, '
                  r'torques ([\d.]+) / ([\d.]+) N m', text)
    assert m, 'the faults section no longer quotes the Section IV maxima'
    quoted = [float(g) for g in m.groups()]
    actual = [qd, acc, force, rate, q2, *tau]
    for q, a in zip(quoted, actual):
        assert abs(q - a) <= 0.05 * abs(a) + 1e-9, (quoted, actual)

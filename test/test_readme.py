"""README.md's results block is what ``arc-force-control study`` prints for the current code."""

from pathlib import Path

from arc_force_control.cli import study_markdown

ROOT = Path(__file__).resolve().parents[1]


def test_readme_results_are_current(study):
    text = (ROOT / 'README.md').read_text()
    block = text.split('<!-- study:begin -->', 1)[1].split('<!-- study:end -->', 1)[0].strip()
    results, truth, bounds, _ = study
    expected, ok = study_markdown(results, truth, bounds, 10.0)
    assert ok
    assert block == expected.strip(), 'README.md is stale: run `make docs`'

"""ament_flake8 over the package, as ROS packages do (line length 99, from setup.cfg)."""

from pathlib import Path

from ament_flake8.main import main_with_errors
import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What is checked: the source, not run output that may lie under runs/.
PATHS = [ROOT / d for d in
         ('arc_force_control', 'test', 'benchmarks', 'docs', 'launch', 'setup.py')]


@pytest.mark.flake8
@pytest.mark.linter
def test_flake8():
    rc, errors = main_with_errors(argv=[str(p) for p in PATHS])
    assert rc == 0, 'Found %d code style errors / warnings:\n' % len(errors) + '\n'.join(errors)

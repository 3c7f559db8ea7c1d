"""
The README and the guide as a reader meets them.

A short front page, links and images that resolve, and a commands page that says what each
command's ``--help`` says.
"""

from pathlib import Path
import re

from arc_force_control.cli import build_parser
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md'))]
LINK = re.compile(r'!?\[[^\]]*\]\(([^)\s]+)\)')


def test_the_readme_is_a_front_page():
    lines = (ROOT / 'README.md').read_text().splitlines()
    assert len(lines) <= 250, len(lines)
    guide = [p.name for p in (ROOT / 'docs').glob('*.md')]
    text = '\n'.join(lines)
    for page in ('commands.md', 'nodes.md', 'real_arm.md', 'faults.md', 'recording.md',
                 'robustness.md', 'performance.md', 'design.md', 'architecture.md',
                 'plant_contract.md', 'install.md', 'results.md'):
        assert page in guide and f'](docs/{page})' in text, page


def slug(heading: str) -> str:
    """Return GitHub's anchor of a heading: lower case, punctuation dropped, hyphens."""
    text = re.sub(r'[^\w\- ]', '', heading.strip().lower())
    return text.replace(' ', '-')


def anchors(page: Path) -> set[str]:
    """Return the anchors of a page's headings (outside code blocks)."""
    text = re.sub(r'```.*?```', '', page.read_text(), flags=re.S)
    return {slug(m.group(1)) for m in re.finditer(r'^#+ (.*)$', text, flags=re.M)}


def links(page: Path) -> list[str]:
    """Return the page's relative link and image targets (outside code blocks)."""
    text = re.sub(r'```.*?```', '', page.read_text(), flags=re.S)
    return [t for t in LINK.findall(text) if not re.match(r'[a-z]+:', t)]


@pytest.mark.parametrize('page', PAGES, ids=lambda p: p.name)
def test_every_link_and_image_resolves(page):
    broken = []
    for target in links(page):
        path, _, anchor = target.partition('#')
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(target)
        elif anchor and dest.suffix == '.md' and anchor not in anchors(dest):
            broken.append(target)
    assert not broken, broken


def test_the_link_check_sees_a_broken_link_and_anchor(tmp_path):
    (tmp_path / 'a.md').write_text('# Title\n\n## A section\n\n[ok](#a-section) [x](b.md) '
                                   '![i](figures/none.png) [y](a.md#nowhere)\n')
    page = tmp_path / 'a.md'
    assert links(page) == ['#a-section', 'b.md', 'figures/none.png', 'a.md#nowhere']
    assert anchors(page) == {'title', 'a-section'}
    assert slug("The law's parameters") == 'the-laws-parameters'


def _subcommands() -> dict:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == '_SubParsersAction')
    return sub.choices


def _help_options(sub) -> set[str]:
    return {o for a in sub._actions for o in a.option_strings
            if o.startswith('--') and o != '--help'}


def documented_options(text: str, prefix: str) -> dict[str, set]:
    """Map each command of the table rows starting with ``prefix`` to the options they name."""
    rows = re.findall(rf'^\| `{re.escape(prefix)}(\S+)([^`]*)`', text, flags=re.M)
    found: dict[str, set] = {}
    for name, usage in rows:
        found.setdefault(name, set()).update(re.findall(r'--[a-z][\w-]*', usage))
    return found


def differences(documented: dict, helped: dict) -> dict:
    """Return, per command, what --help has and the page not, and what the page has only."""
    out = {}
    for name in set(documented) | set(helped):
        doc, hlp = documented.get(name), helped.get(name)
        if doc != hlp:
            out[name] = (sorted((hlp or set()) - (doc or set())),
                         sorted((doc or set()) - (hlp or set())))
    return out


COMMANDS = (ROOT / 'docs' / 'commands.md').read_text()


def test_the_commands_page_says_what_each_subcommand_s_help_says():
    """Each subcommand's rows on docs/commands.md name exactly the options its --help has."""
    helped = {name: _help_options(sub) for name, sub in _subcommands().items()}
    assert len(helped) >= 10
    assert differences(documented_options(COMMANDS, 'arc-force-control '), helped) == {}


def test_the_commands_page_says_what_each_benchmark_s_help_says():
    import subprocess
    import sys
    documented = documented_options(COMMANDS, 'python benchmarks/')
    assert set(documented) >= {'bench_core.py', 'bench_ros.py', 'bench_arm.py'}
    helped = {}
    for script in documented:
        out = subprocess.run([sys.executable, str(ROOT / 'benchmarks' / script), '--help'],
                             capture_output=True, text=True, timeout=60, cwd=ROOT)
        assert out.returncode == 0, out.stderr
        helped[script] = set(re.findall(r'(?<![\w-])--[a-z][\w-]*', out.stdout)) - {'--help'}
    assert differences(documented, helped) == {}


def test_the_comparison_sees_a_missing_and_an_extra_option():
    page = '| `arc-force-control run [--duration S] [--bogus]` | ... |\n'
    found = documented_options(page, 'arc-force-control ')
    assert found == {'run': {'--duration', '--bogus'}}
    assert differences(found, {'run': {'--duration', '--record'}, 'study': {'--out'}}) == {
        'run': (['--record'], ['--bogus']), 'study': (['--out'], [])}


def test_the_readme_s_example_of_the_last_line_is_what_reproduce_prints(capsys):
    """The line reproduce ends with, for the study's claims, figures and six bags."""
    import time
    from arc_force_control.analysis.claims import EXPECTED_CLAIMS
    from arc_force_control.cli import _report_verdict
    from test_plots import NAMES

    class Claim:
        confirmed = True
    report = {'claims': [Claim()] * EXPECTED_CLAIMS, 'report': 'the tables',
              'summary': 'the tables', 'figures': sorted(NAMES)}
    assert _report_verdict(report, Path('runs/reproduce'), 6, time.perf_counter()) == 0
    printed = capsys.readouterr().err.strip().splitlines()[-1]
    line = printed.split('] ', 1)[1]
    text = (ROOT / 'README.md').read_text()
    assert f'`{line}`' in text.replace('\n', ' '), line


def test_the_commands_page_has_every_make_target_and_no_other():
    """Each target the Makefile documents (``name: ... ## what``) has its row, and only those."""
    makefile = (ROOT / 'Makefile').read_text()
    targets = set(re.findall(r'^([\w-]+):[^\n]*##', makefile, flags=re.M))
    assert {'reproduce', 'test', 'bench', 'docs'} <= targets
    rows = set(re.findall(r'^\| `make ([\w-]+)', COMMANDS, flags=re.M))
    assert rows == targets, rows ^ targets

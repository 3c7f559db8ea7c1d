"""Copy the generated markdown (docs/study.md, demos.md, tuning.md, sweep*.md) into README.md."""

from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
#: README block name -> the file ``make docs`` writes it from (and the section of it, if one)
FAILURES = "## Failures of the feasible cases, inside and outside the law's assumptions"
BLOCKS = {'study': ('docs/study.md', None), 'demos': ('docs/demos.md', None),
          'tuning': ('docs/tuning.md', '## Summary'),
          'sweep': ('docs/sweep.md', FAILURES),
          'sweep_inside': ('docs/sweep_inside.md', FAILURES),
          'sweep_delays': ('docs/sweep_inside.md', '## Inside the assumptions, per sensor delay'),
          'sweep_conditions': ('docs/sweep.md', '## Failures by condition'),
          'sweep_paired': ('docs/sweep.md', '## Each law against arc, point by point'),
          'sweep_exact': ('docs/sweep_exact_gains.md', FAILURES),
          'sweep_inside_paired': ('docs/sweep_inside.md',
                                  '## Each law against arc, point by point'),
          'certificate_power': ('docs/sweep.md', "## The online check's power"),
          'arm_claims': ('docs/arm_study.md', '### Claims'),
          'bench_ros': ('docs/performance_ros.md', None)}


def block_text(source: str, section: str | None) -> str:
    """Return the generated text of a block: the file, or one of its sections."""
    body = (ROOT / source).read_text()
    if section is not None:
        body = body.split(section + '\n', 1)[1].split('\n## ', 1)[0]
    return body.strip()


def main() -> int:
    """Replace the text between each block's markers; fail loudly if they are missing."""
    readme = ROOT / 'README.md'
    text = readme.read_text()
    for name, (source, section) in BLOCKS.items():
        begin, end = f'<!-- {name}:begin -->', f'<!-- {name}:end -->'
        if begin not in text or end not in text:
            print(f'README.md has no {begin} ... {end} block', file=sys.stderr)
            return 1
        body = block_text(source, section)
        head, rest = text.split(begin, 1)
        _, tail = rest.split(end, 1)
        text = f'{head}{begin}\n{body}\n{end}{tail}'
        print(f'README.md {name} block updated from {source}')
    readme.write_text(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())

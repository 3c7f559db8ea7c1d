"""Copy the generated markdown (docs/study.md, docs/demos.md) into README.md's blocks."""

from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
#: README block name -> the file ``make docs`` writes it from
BLOCKS = {'study': 'docs/study.md', 'demos': 'docs/demos.md'}


def main() -> int:
    """Replace the text between each block's markers; fail loudly if they are missing."""
    readme = ROOT / 'README.md'
    text = readme.read_text()
    for name, source in BLOCKS.items():
        begin, end = f'<!-- {name}:begin -->', f'<!-- {name}:end -->'
        if begin not in text or end not in text:
            print(f'README.md has no {begin} ... {end} block', file=sys.stderr)
            return 1
        body = (ROOT / source).read_text().strip()
        head, rest = text.split(begin, 1)
        _, tail = rest.split(end, 1)
        text = f'{head}{begin}\n{body}\n{end}{tail}'
        print(f'README.md {name} block updated from {source}')
    readme.write_text(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())

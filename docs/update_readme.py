"""Copy docs/study.md (written by ``arc-force-control study``) into README.md's results block."""

from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
BEGIN, END = '<!-- study:begin -->', '<!-- study:end -->'


def main() -> int:
    """Replace the text between the README's study markers; fail loudly if they are missing."""
    readme = ROOT / 'README.md'
    text = readme.read_text()
    study = (ROOT / 'docs' / 'study.md').read_text().strip()
    if BEGIN not in text or END not in text:
        print(f'README.md has no {BEGIN} ... {END} block', file=sys.stderr)
        return 1
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    readme.write_text(f'{head}{BEGIN}\n{study}\n{END}{tail}')
    print('README.md results block updated from docs/study.md')
    return 0


if __name__ == '__main__':
    sys.exit(main())

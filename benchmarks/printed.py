"""
What a benchmark prints, also written as a Markdown page (its ``--markdown FILE``).

The page says when, on how many cores and with which command the figures were measured, and
holds the printed lines as they were: ``make bench`` writes ``docs/bench/*.md`` this way and
``docs/update_blocks.py`` copies them into the performance guide, so no figure there is
typed by hand.
"""

import contextlib
import os
from pathlib import Path
import platform
import sys
import time


class _Tee:
    """A stream that writes to the terminal and keeps a copy."""

    def __init__(self, stream) -> None:
        self.stream, self.kept = stream, []

    def write(self, text: str) -> int:
        self.kept.append(text)
        return self.stream.write(text)

    def flush(self) -> None:
        self.stream.flush()


@contextlib.contextmanager
def printed_as_markdown(path: str | None):
    """Within the block, keep what is printed; write it to ``path`` (if given) at the end."""
    if path is None:
        yield
        return
    tee, saved = _Tee(sys.stdout), sys.stdout
    sys.stdout = tee
    try:
        yield
    finally:
        sys.stdout = saved
    command = ' '.join(['python', f'benchmarks/{Path(sys.argv[0]).name}', *sys.argv[1:]])
    body = ''.join(tee.kept).rstrip()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(f'Measured {time.strftime("%Y-%m-%d %H:%M")}, {os.cpu_count()} cores, '
                          f'Python {platform.python_version()}: `{command}`\n\n```\n{body}\n'
                          '```\n')
    print(f'written: {path}')
